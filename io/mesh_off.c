/* OFF (Object File Format): "OFF", counts, vertices, then "k i j l ..." faces (fanned). Also
 * the FreeSurfer ASCII surface (.asc): a comment line, "nverts nfaces", "x y z 0" rows and
 * "i j k 0" rows with 0-based indices. Both are plain number streams, read the same way. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_build.h"

typedef struct {
    const char *p;
    const char *path;
} numstream;

static int next_num(numstream *ns, double *x)
{
    for (;;) {
        while (*ns->p == ' ' || *ns->p == '\t' || *ns->p == '\n' || *ns->p == '\r') ns->p++;
        if (*ns->p == '#') {
            while (*ns->p && *ns->p != '\n') ns->p++;
            continue;
        }
        break;
    }
    char *e;
    *x = strtod(ns->p, &e);
    if (e == ns->p) return 0;
    ns->p = e;
    return 1;
}

static vp_status read_counts(numstream *ns, long *nv, long *nf)
{
    double a, b;
    /* whole numbers up to 1e9 (compared before the casts: NaN passes no test) */
    if (!next_num(ns, &a) || !next_num(ns, &b) || !(a >= 0 && a <= 1e9 && a == floor(a)) ||
        !(b >= 0 && b <= 1e9 && b == floor(b)))
        return vp_error_set(VP_ERR_FORMAT, "%s: missing or bad vertex/face counts", ns->path);
    *nv = (long)a, *nf = (long)b;
    return VP_OK;
}

static vp_status read_stream(const char *path, const char *text, int asc, vp_mesh *m)
{
    numstream ns = {text, path};
    long nv = 0, nf = 0;
    vp_status s = read_counts(&ns, &nv, &nf);
    if (s) return s;
    if (!asc) {
        double ne;
        if (!next_num(&ns, &ne)) return vp_error_set(VP_ERR_FORMAT, "%s: missing edge count", path);
    }
    vp_mesh_build mb;
    vp_mb_init(&mb);
    for (long v = 0; v < nv && !s; v++) {
        double x[4];
        int ok = next_num(&ns, &x[0]) && next_num(&ns, &x[1]) && next_num(&ns, &x[2]);
        if (ok && asc) ok = next_num(&ns, &x[3]);
        if (!ok) s = vp_error_set(VP_ERR_FORMAT, "%s: truncated: vertex %ld of %ld missing or malformed", path, v + 1, nv);
        else s = vp_mb_node_of(&mb, x, path, "vertex", v + 1);
    }
    for (long f = 0; f < nf && !s; f++) {
        double k = 3, v;
        int32_t idx[64];
        if (!asc && (!next_num(&ns, &k) || !(k >= 3 && k <= 64 && k == floor(k)))) {
            s = vp_error_set(VP_ERR_FORMAT, "%s: truncated or bad face %ld of %ld", path, f + 1, nf);
            break;
        }
        int ok = 1;
        for (int j = 0; j < (int)k && ok && !s; j++) {
            ok = next_num(&ns, &v);
            if (ok && !vp_mb_index(v, nv, &idx[j]))
                s = vp_error_set(VP_ERR_FORMAT, "%s: face %ld refers to vertex %g, but the vertices are 0..%ld", path,
                                 f + 1, v, nv - 1);
        }
        if (s) break;
        double dummy;
        if (ok && asc) ok = next_num(&ns, &dummy);
        if (!ok) {
            s = vp_error_set(VP_ERR_FORMAT, "%s: truncated: face %ld of %ld missing or malformed", path, f + 1, nf);
            break;
        }
        if (!asc) /* OFF may carry colours after the indices */
            while (*ns.p && *ns.p != '\n') ns.p++;
        for (int j = 1; j + 1 < (int)k && !s; j++) s = vp_mb_face(&mb, idx[0], idx[j], idx[j + 1], 0);
    }
    if (s) {
        vp_mb_free(&mb);
        return s;
    }
    vp_mb_finish(&mb, m);
    return VP_OK;
}

vp_status vp_mesh_read_off(const char *path, vp_mesh *m)
{
    char *buf;
    size_t len;
    vp_status s = vp_read_file(path, &buf, &len);
    if (s) return s;
    const char *p = buf;
    while (*p == ' ' || *p == '\n' || *p == '\r' || *p == '\t') p++;
    if (strncmp(p, "OFF", 3) != 0) s = vp_error_set(VP_ERR_FORMAT, "%s: not an OFF file (no OFF header)", path);
    else s = read_stream(path, p + 3, 0, m);
    free(buf);
    return s;
}

vp_status vp_mesh_read_asc(const char *path, vp_mesh *m)
{
    char *buf;
    size_t len;
    vp_status s = vp_read_file(path, &buf, &len);
    if (s) return s;
    const char *p = buf;
    if (*p == '#') { /* FreeSurfer's first line is a comment */
        while (*p && *p != '\n') p++;
    }
    s = read_stream(path, p, 1, m);
    free(buf);
    return s;
}

vp_status vp_mesh_put_off(FILE *fp, const vp_mesh *ms, int n)
{
    long nv = 0, nf = 0;
    for (int i = 0; i < n; i++) nv += ms[i].np, nf += ms[i].nt;
    fprintf(fp, "OFF\n%ld %ld 0\n", nv, nf);
    vp_mesh_put_ascii_nodes(fp, ms, n);
    long base = 0;
    for (int i = 0; i < n; i++) {
        for (int32_t f = 0; f < ms[i].nt; f++) {
            const int32_t *t = ms[i].t + 3 * (size_t)f;
            fprintf(fp, "3 %ld %ld %ld\n", base + t[0], base + t[1], base + t[2]);
        }
        base += ms[i].np;
    }
    return VP_OK;
}
