/* STL: binary (80-byte header, count, 50-byte records) and ASCII (one named solid per mesh).
 * A file is binary when its size is exactly 84 + 50 n; one that claims more triangles than it
 * holds is reported as truncated. */
#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_build.h"
#include "vp_mesh_io.h"
#include "vp_vec3.h"

static vp_status read_binary(const char *path, const unsigned char *b, size_t len, vp_mesh_build *mb)
{
    if (len < 84) return vp_error_set(VP_ERR_FORMAT, "%s: truncated STL (%zu bytes, header needs 84)", path, len);
    uint32_t n;
    memcpy(&n, b + 80, 4);
    if ((uint64_t)len < 84 + 50 * (uint64_t)n)
        return vp_error_set(VP_ERR_FORMAT, "%s: truncated STL: header says %u triangles, file holds %zu", path, n,
                            (len - 84) / 50);
    if (n > 400000000u) return vp_error_set(VP_ERR_FORMAT, "%s: implausible STL triangle count %u", path, n);
    for (uint32_t f = 0; f < n; f++) {
        const unsigned char *r = b + 84 + 50 * (size_t)f + 12;
        for (int v = 0; v < 3; v++) {
            float x[3];
            memcpy(x, r + 12 * v, 12);
            double xd[3] = {x[0], x[1], x[2]};
            vp_status s = vp_mb_node_of(mb, xd, path, "facet", (long)f + 1);
            if (s) return s;
        }
        vp_status s = vp_mb_face(mb, 3 * (int32_t)f, 3 * (int32_t)f + 1, 3 * (int32_t)f + 2, 0);
        if (s) return s;
    }
    return VP_OK;
}

static const char *skip_ws(const char *p)
{
    while (*p && isspace((unsigned char)*p)) p++;
    return p;
}

static int word_is(const char *p, const char *w)
{
    size_t n = strlen(w);
    return strncmp(p, w, n) == 0 && (p[n] == '\0' || isspace((unsigned char)p[n]));
}

static vp_status read_ascii(const char *path, const char *p, vp_mesh_build *mb, char *name)
{
    int solid = 0, nv = 0;
    long facets = 0;
    for (;;) {
        p = skip_ws(p);
        if (!*p) break;
        if (word_is(p, "solid")) {
            solid++;
            if (solid == 1) {
                const char *q = skip_ws(p + 5);
                int k = 0;
                while (q[k] && q[k] != '\n' && q[k] != '\r' && k < 63) name[k] = q[k], k++;
                name[k] = '\0';
            }
        } else if (word_is(p, "vertex")) {
            char *e;
            double x[3];
            const char *q = p + 6;
            for (int a = 0; a < 3; a++) {
                x[a] = strtod(q, &e);
                if (e == q) return vp_error_set(VP_ERR_FORMAT, "%s: bad vertex line in ASCII STL", path);
                q = e;
            }
            if (nv == 3) return vp_error_set(VP_ERR_FORMAT, "%s: facet %ld has more than 3 vertices", path, facets + 1);
            vp_status s = vp_mb_node_of(mb, x, path, "facet", facets + 1);
            if (s) return s;
            nv++;
        } else if (word_is(p, "endloop")) {
            if (nv != 3) return vp_error_set(VP_ERR_FORMAT, "%s: facet %ld has %d vertices", path, facets + 1, nv);
            int32_t b0 = mb->m.np - 3;
            vp_status s = vp_mb_face(mb, b0, b0 + 1, b0 + 2, (uint16_t)solid);
            if (s) return s;
            nv = 0;
            facets++;
        }
        while (*p && *p != '\n') p++;
    }
    if (solid == 0) return vp_error_set(VP_ERR_FORMAT, "%s: not an STL file", path);
    if (nv != 0) return vp_error_set(VP_ERR_FORMAT, "%s: truncated ASCII STL (facet not closed)", path);
    if (solid == 1) mb->any_tissue = 0;
    return VP_OK;
}

vp_status vp_mesh_read_stl(const char *path, vp_mesh *m)
{
    char *buf;
    size_t len;
    vp_status s = vp_read_file(path, &buf, &len);
    if (s) return s;
    vp_mesh_build mb;
    vp_mb_init(&mb);
    char name[64] = "";
    int ascii = len >= 5 && strncmp(skip_ws(buf), "solid", 5) == 0;
    if (ascii && len >= 84) {
        uint32_t n;
        memcpy(&n, buf + 80, 4);
        if ((uint64_t)len == 84 + 50 * (uint64_t)n) ascii = 0; /* binary whose header starts with "solid" */
    }
    if (ascii && memchr(buf, '\0', len)) ascii = 0;
    s = ascii ? read_ascii(path, buf, &mb, name) : read_binary(path, (unsigned char *)buf, len, &mb);
    free(buf);
    if (s) {
        vp_mb_free(&mb);
        return s;
    }
    vp_mb_finish(&mb, m);
    snprintf(m->name, sizeof m->name, "%s", name);
    return vp_mesh_weld_exact(m);
}

static void normal(const double *a, const double *b, const double *c, float n[3])
{
    double w[3];
    vp_v3_normal(a, b, c, w);
    double l = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    for (int k = 0; k < 3; k++) n[k] = l > 0 ? (float)(w[k] / l) : 0.f;
}

vp_status vp_mesh_put_stl(FILE *fp, const vp_mesh *ms, int n, int ascii)
{
    if (!ascii) {
        char hdr[80];
        memset(hdr, 0, sizeof hdr);
        snprintf(hdr, sizeof hdr, "voxphantom binary STL %.50s", n == 1 ? ms[0].name : "");
        uint64_t total = 0;
        for (int i = 0; i < n; i++) total += (uint64_t)ms[i].nt;
        if (total > 0xffffffffu) return vp_error_set(VP_ERR_ARG, "STL: too many triangles");
        uint32_t nt = (uint32_t)total;
        fwrite(hdr, 1, 80, fp);
        fwrite(&nt, 4, 1, fp);
        for (int i = 0; i < n; i++)
            for (int32_t f = 0; f < ms[i].nt; f++) {
                unsigned char rec[50];
                const int32_t *t = ms[i].t + 3 * (size_t)f;
                float v[12];
                normal(ms[i].P + 3 * (size_t)t[0], ms[i].P + 3 * (size_t)t[1], ms[i].P + 3 * (size_t)t[2], v);
                for (int k = 0; k < 3; k++)
                    for (int a = 0; a < 3; a++) v[3 + 3 * k + a] = (float)ms[i].P[3 * (size_t)t[k] + a];
                memcpy(rec, v, 48);
                rec[48] = rec[49] = 0;
                fwrite(rec, 1, 50, fp);
            }
        return VP_OK;
    }
    for (int i = 0; i < n; i++) {
        const char *name = ms[i].name[0] ? ms[i].name : "mesh";
        fprintf(fp, "solid %s\n", name);
        for (int32_t f = 0; f < ms[i].nt; f++) {
            const int32_t *t = ms[i].t + 3 * (size_t)f;
            float nn[3];
            normal(ms[i].P + 3 * (size_t)t[0], ms[i].P + 3 * (size_t)t[1], ms[i].P + 3 * (size_t)t[2], nn);
            fprintf(fp, "  facet normal %e %e %e\n    outer loop\n", nn[0], nn[1], nn[2]);
            for (int k = 0; k < 3; k++) {
                const double *p = ms[i].P + 3 * (size_t)t[k];
                fprintf(fp, "      vertex %.9g %.9g %.9g\n", (float)p[0], (float)p[1], (float)p[2]);
            }
            fprintf(fp, "    endloop\n  endfacet\n");
        }
        fprintf(fp, "endsolid %s\n", name);
    }
    return VP_OK;
}
