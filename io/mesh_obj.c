/* Wavefront OBJ: "v x y z" and "f a b c ..." (1-based or negative indices, "a/b/c" forms;
 * polygons fanned into triangles). Each "o"/"g" group after the first becomes a new tissue id. */
#include <ctype.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_build.h"

vp_status vp_mesh_read_obj(const char *path, vp_mesh *m)
{
    char *buf;
    size_t len;
    vp_status s = vp_read_file(path, &buf, &len);
    if (s) return s;
    vp_mesh_build mb;
    vp_mb_init(&mb);
    int group = 0, lineno = 0, groups_with_faces = 0, last_face_group = -1;
    char name[64] = "";
    for (char *p = buf; *p && !s;) {
        char *nl = strchr(p, '\n');
        if (nl) *nl = '\0';
        lineno++;
        while (*p == ' ' || *p == '\t') p++;
        if (p[0] == 'v' && (p[1] == ' ' || p[1] == '\t')) {
            char *e, *q = p + 2;
            double x[3];
            for (int a = 0; a < 3 && !s; a++) {
                x[a] = strtod(q, &e);
                if (e == q) s = vp_error_set(VP_ERR_FORMAT, "%s:%d: malformed vertex", path, lineno);
                q = e;
            }
            if (!s) s = vp_mb_node_of(&mb, x, path, "vertex on line", lineno);
        } else if ((p[0] == 'o' || p[0] == 'g') && (p[1] == ' ' || p[1] == '\t')) {
            if (last_face_group == group) group++;
            if (!name[0]) snprintf(name, sizeof name, "%s", p + 2);
        } else if (p[0] == 'f' && (p[1] == ' ' || p[1] == '\t')) {
            int32_t idx[64];
            int k = 0;
            char *q = p + 2;
            while (*q) {
                while (*q == ' ' || *q == '\t' || *q == '\r') q++;
                if (!*q) break;
                char *e;
                long v = strtol(q, &e, 10);
                if (e == q) {
                    s = vp_error_set(VP_ERR_FORMAT, "%s:%d: malformed face", path, lineno);
                    break;
                }
                /* 1-based, or negative: relative to the vertices read so far; beyond int32 the
                 * cast would wrap onto a valid-looking index */
                if (k == 64 || v == 0 || v > INT32_MAX || (v < 0 && v < -(long)mb.m.np)) {
                    s = k == 64 ? vp_error_set(VP_ERR_FORMAT, "%s:%d: face with more than 64 vertices", path, lineno)
                                : vp_error_set(VP_ERR_FORMAT, "%s:%d: face refers to vertex %ld, but %d are defined so far",
                                               path, lineno, v, (int)mb.m.np);
                    break;
                }
                idx[k++] = (int32_t)(v < 0 ? mb.m.np + v : v - 1);
                q = e;
                while (*q && !isspace((unsigned char)*q)) q++;
            }
            if (!s && k < 3) s = vp_error_set(VP_ERR_FORMAT, "%s:%d: face with fewer than 3 vertices", path, lineno);
            for (int j = 1; !s && j + 1 < k; j++) s = vp_mb_face(&mb, idx[0], idx[j], idx[j + 1], (uint16_t)(group + 1));
            if (last_face_group != group) groups_with_faces++;
            last_face_group = group;
        }
        p = nl ? nl + 1 : p + strlen(p);
    }
    free(buf);
    if (s) {
        vp_mb_free(&mb);
        return s;
    }
    if (groups_with_faces <= 1) mb.any_tissue = 0;
    vp_mb_finish(&mb, m);
    size_t n = strlen(name);
    while (n && isspace((unsigned char)name[n - 1])) name[--n] = '\0';
    snprintf(m->name, sizeof m->name, "%s", name);
    return VP_OK;
}

vp_status vp_mesh_put_obj(FILE *fp, const vp_mesh *ms, int n)
{
    fprintf(fp, "# written by voxphantom; coordinates in mm (RAS+)\n");
    long base = 1;
    for (int i = 0; i < n; i++) {
        fprintf(fp, "o %s\n", ms[i].name[0] ? ms[i].name : "mesh");
        for (int32_t v = 0; v < ms[i].np; v++)
            fprintf(fp, "v %.17g %.17g %.17g\n", ms[i].P[3 * (size_t)v], ms[i].P[3 * (size_t)v + 1],
                    ms[i].P[3 * (size_t)v + 2]);
        for (int32_t f = 0; f < ms[i].nt; f++) {
            const int32_t *t = ms[i].t + 3 * (size_t)f;
            fprintf(fp, "f %ld %ld %ld\n", base + t[0], base + t[1], base + t[2]);
        }
        base += ms[i].np;
    }
    return VP_OK;
}
