/* PLY (Turk 1994): ASCII write; ASCII and binary little-endian read of "element vertex" with
 * x, y, z (any scalar type) and "element face" with a vertex_indices list (polygons fanned). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_build.h"

typedef enum { T_NONE, T_I8, T_U8, T_I16, T_U16, T_I32, T_U32, T_F32, T_F64 } ptype;

static ptype type_of(const char *s)
{
    static const struct {
        const char *n;
        ptype t;
    } tab[] = {{"char", T_I8},    {"int8", T_I8},     {"uchar", T_U8},   {"uint8", T_U8},    {"short", T_I16},
               {"int16", T_I16},  {"ushort", T_U16},  {"uint16", T_U16}, {"int", T_I32},     {"int32", T_I32},
               {"uint", T_U32},   {"uint32", T_U32},  {"float", T_F32},  {"float32", T_F32}, {"double", T_F64},
               {"float64", T_F64}};
    for (size_t i = 0; i < sizeof tab / sizeof tab[0]; i++)
        if (strcmp(s, tab[i].n) == 0) return tab[i].t;
    return T_NONE;
}

static size_t type_size(ptype t)
{
    static const size_t sz[] = {0, 1, 1, 2, 2, 4, 4, 4, 8};
    return sz[t];
}

static double get_bin(const unsigned char *p, ptype t)
{
    switch (t) {
    case T_I8: return (double)*(const int8_t *)p;
    case T_U8: return (double)*p;
    case T_I16: { int16_t v; memcpy(&v, p, 2); return v; }
    case T_U16: { uint16_t v; memcpy(&v, p, 2); return v; }
    case T_I32: { int32_t v; memcpy(&v, p, 4); return v; }
    case T_U32: { uint32_t v; memcpy(&v, p, 4); return v; }
    case T_F32: { float v; memcpy(&v, p, 4); return v; }
    case T_F64: { double v; memcpy(&v, p, 8); return v; }
    default: return 0;
    }
}

#define MAXPROP 32

typedef struct {
    long count;
    int nprop;
    ptype type[MAXPROP];
    ptype list_count[MAXPROP]; /* T_NONE for a scalar property */
    char name[MAXPROP][32];
} element;

vp_status vp_mesh_read_ply(const char *path, vp_mesh *m)
{
    char *buf;
    size_t len;
    vp_status s = vp_read_file(path, &buf, &len);
    if (s) return s;
    if (strncmp(buf, "ply", 3) != 0) {
        free(buf);
        return vp_error_set(VP_ERR_FORMAT, "%s: not a PLY file", path);
    }
    char *hend = strstr(buf, "end_header");
    if (!hend) {
        free(buf);
        return vp_error_set(VP_ERR_FORMAT, "%s: PLY header has no end_header", path);
    }
    char *body = strchr(hend, '\n');
    body = body ? body + 1 : buf + len;
    element el[2];
    memset(el, 0, sizeof el);
    int cur = -1, binary = 0;
    for (char *p = buf; p < hend && !s;) {
        char *nl = strchr(p, '\n');
        if (!nl) break;
        *nl = '\0';
        char a[32] = "", b[32] = "", c[32] = "", d[32] = "", e[32] = "";
        int k = sscanf(p, "%31s %31s %31s %31s %31s", a, b, c, d, e);
        if (k >= 2 && strcmp(a, "format") == 0) {
            if (strcmp(b, "binary_little_endian") == 0) binary = 1;
            else if (strcmp(b, "ascii") != 0)
                s = vp_error_set(VP_ERR_FORMAT, "%s: PLY format %s is not supported", path, b);
        } else if (k >= 3 && strcmp(a, "element") == 0) {
            cur = strcmp(b, "vertex") == 0 ? 0 : strcmp(b, "face") == 0 ? 1 : -2;
            if (cur >= 0) el[cur].count = atol(c);
            else s = vp_error_set(VP_ERR_FORMAT, "%s: PLY element %s is not supported", path, b);
        } else if (k >= 3 && strcmp(a, "property") == 0 && cur >= 0) {
            element *E = &el[cur];
            if (E->nprop == MAXPROP) {
                s = vp_error_set(VP_ERR_FORMAT, "%s: more than %d PLY properties in one element", path, MAXPROP);
                break;
            }
            int i = E->nprop++, list = strcmp(b, "list") == 0;
            if (list && k >= 5) {
                E->list_count[i] = type_of(c), E->type[i] = type_of(d);
                snprintf(E->name[i], 32, "%s", e);
            } else {
                E->list_count[i] = T_NONE, E->type[i] = list ? T_NONE : type_of(b);
                snprintf(E->name[i], 32, "%s", c);
            }
            if (E->type[i] == T_NONE || (list && E->list_count[i] == T_NONE))
                s = vp_error_set(VP_ERR_FORMAT, "%s: unknown PLY property type in '%s %s %s'", path, a, b, c);
        }
        p = nl + 1;
    }
    vp_mesh_build mb;
    vp_mb_init(&mb);
    const unsigned char *q = (const unsigned char *)body, *qend = (const unsigned char *)buf + len;
    char *tp = body;
    for (int E = 0; E < 2 && !s; E++) {
        /* every row takes at least one byte of the file: a count beyond its size is corrupt, and
         * rows without properties would otherwise be counted out one by one */
        if (el[E].count < 0 || (el[E].count > 0 && (el[E].nprop == 0 || (size_t)el[E].count > len)))
            s = vp_error_set(VP_ERR_FORMAT, "%s: PLY element %s says %ld rows%s, more than a file of %zu bytes holds", path,
                             E ? "face" : "vertex", el[E].count, el[E].nprop ? "" : " of no properties", len);
        for (long r = 0; r < el[E].count && !s; r++) {
            double xyz[3] = {0, 0, 0};
            for (int i = 0; i < el[E].nprop && !s; i++) {
                int nitems = 1;
                double vals[64];
                if (el[E].list_count[i] != T_NONE) {
                    double cnt;
                    if (binary) {
                        if (q + type_size(el[E].list_count[i]) > qend) goto trunc;
                        cnt = get_bin(q, el[E].list_count[i]), q += type_size(el[E].list_count[i]);
                    } else {
                        char *e2;
                        cnt = strtod(tp, &e2);
                        if (e2 == tp) goto trunc;
                        tp = e2;
                    }
                    if (!(cnt >= 0 && cnt <= 64 && cnt == floor(cnt))) {
                        s = vp_error_set(VP_ERR_FORMAT, "%s: PLY list of %g items (%s %ld)", path, cnt,
                                         E ? "face" : "vertex", r + 1);
                        break;
                    }
                    nitems = (int)cnt;
                }
                for (int j = 0; j < nitems; j++) {
                    if (binary) {
                        if (q + type_size(el[E].type[i]) > qend) goto trunc;
                        vals[j] = get_bin(q, el[E].type[i]), q += type_size(el[E].type[i]);
                    } else {
                        char *e2;
                        vals[j] = strtod(tp, &e2);
                        if (e2 == tp) goto trunc;
                        tp = e2;
                    }
                }
                if (E == 0 && el[E].list_count[i] == T_NONE) {
                    const char *nm = el[E].name[i];
                    if (!strcmp(nm, "x")) xyz[0] = vals[0];
                    else if (!strcmp(nm, "y")) xyz[1] = vals[0];
                    else if (!strcmp(nm, "z")) xyz[2] = vals[0];
                } else if (E == 1 && el[E].list_count[i] != T_NONE &&
                           (!strcmp(el[E].name[i], "vertex_indices") || !strcmp(el[E].name[i], "vertex_index"))) {
                    int32_t idx[64];
                    for (int j = 0; j < nitems && !s; j++)
                        if (!vp_mb_index(vals[j], el[0].count, &idx[j]))
                            s = vp_error_set(VP_ERR_FORMAT, "%s: face %ld refers to vertex %g, but the vertices are 0..%ld",
                                             path, r + 1, vals[j], el[0].count - 1);
                    for (int j = 1; j + 1 < nitems && !s; j++) s = vp_mb_face(&mb, idx[0], idx[j], idx[j + 1], 0);
                }
            }
            if (!s && E == 0) s = vp_mb_node_of(&mb, xyz, path, "vertex", r + 1);
        }
    }
    goto done;
trunc:
    s = vp_error_set(VP_ERR_FORMAT, "%s: truncated PLY data", path);
done:
    free(buf);
    if (s) {
        vp_mb_free(&mb);
        return s;
    }
    vp_mb_finish(&mb, m);
    return VP_OK;
}

vp_status vp_mesh_put_ply(FILE *fp, const vp_mesh *ms, int n)
{
    long nv = 0, nf = 0;
    for (int i = 0; i < n; i++) nv += ms[i].np, nf += ms[i].nt;
    fprintf(fp, "ply\nformat ascii 1.0\ncomment written by voxphantom, mm RAS+\nelement vertex %ld\n"
                "property double x\nproperty double y\nproperty double z\nelement face %ld\n"
                "property list uchar int vertex_indices\nproperty ushort tissue\nend_header\n",
            nv, nf);
    vp_mesh_put_ascii_nodes(fp, ms, n);
    long base = 0;
    for (int i = 0; i < n; i++) {
        for (int32_t f = 0; f < ms[i].nt; f++) {
            const int32_t *t = ms[i].t + 3 * (size_t)f;
            fprintf(fp, "3 %ld %ld %ld %d\n", base + t[0], base + t[1], base + t[2],
                    ms[i].tissue ? ms[i].tissue[f] : i + 1);
        }
        base += ms[i].np;
    }
    return VP_OK;
}
