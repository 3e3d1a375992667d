/* Mesh I/O dispatch by extension, validation of what was read, exact welding of STL soups and
 * the growable mesh the readers fill. */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "mesh_build.h"
#include "vp_atomic.h"
#include "vp_mesh_io.h"

void vp_mb_init(vp_mesh_build *b) { memset(b, 0, sizeof *b); }

vp_status vp_mb_node(vp_mesh_build *b, double x, double y, double z)
{
    if (b->m.np == b->cap_p) {
        int32_t c = b->cap_p ? b->cap_p * 2 : 1024;
        double *p = realloc(b->m.P, sizeof(double) * 3 * (size_t)c);
        if (!p || c < 0) return vp_error_set(VP_ERR_MEM, "mesh: out of memory");
        b->m.P = p, b->cap_p = c;
    }
    double *p = b->m.P + 3 * (size_t)b->m.np++;
    p[0] = x, p[1] = y, p[2] = z;
    return VP_OK;
}

vp_status vp_mb_node_of(vp_mesh_build *b, const double x[3], const char *path, const char *kind, long n)
{
    if (!isfinite(x[0]) || !isfinite(x[1]) || !isfinite(x[2]))
        return vp_error_set(VP_ERR_NUMERIC, "%s: %s %ld has a non-finite coordinate (NaN or Inf)", path, kind, n);
    return vp_mb_node(b, x[0], x[1], x[2]);
}

int vp_mb_index(double v, long n, int32_t *out)
{
    /* compared as doubles first: a cast of NaN or 1e30 to an integer is undefined */
    if (!(v >= 0 && v < (double)n && v < 2147483647.0 && v == floor(v))) return 0;
    *out = (int32_t)v;
    return 1;
}

vp_status vp_mb_face(vp_mesh_build *b, int32_t a, int32_t c, int32_t d, uint16_t tissue)
{
    if (b->m.nt == b->cap_t) {
        int32_t cap = b->cap_t ? b->cap_t * 2 : 1024;
        int32_t *t = realloc(b->m.t, sizeof(int32_t) * 3 * (size_t)cap);
        if (t) b->m.t = t;
        uint16_t *ti = realloc(b->m.tissue, sizeof(uint16_t) * (size_t)cap);
        if (ti) b->m.tissue = ti;
        if (!t || !ti || cap < 0) return vp_error_set(VP_ERR_MEM, "mesh: out of memory");
        b->cap_t = cap;
    }
    int32_t *t = b->m.t + 3 * (size_t)b->m.nt;
    t[0] = a, t[1] = c, t[2] = d;
    b->m.tissue[b->m.nt++] = tissue;
    if (tissue) b->any_tissue = 1;
    return VP_OK;
}

void vp_mb_finish(vp_mesh_build *b, vp_mesh *m)
{
    *m = b->m;
    if (!b->any_tissue) free(m->tissue), m->tissue = NULL;
    vp_mb_init(b);
}

void vp_mb_free(vp_mesh_build *b)
{
    vp_mesh_free(&b->m);
    vp_mb_init(b);
}

vp_status vp_read_file(const char *path, char **buf, size_t *len)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) return vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    size_t cap = 1 << 16, n = 0;
    char *b = malloc(cap + 1);
    for (;;) {
        if (!b) break;
        size_t r = fread(b + n, 1, cap - n, fp);
        n += r;
        if (n < cap) break;
        char *nb = realloc(b, 2 * cap + 1);
        if (!nb) free(b);
        b = nb, cap *= 2;
    }
    int err = ferror(fp);
    fclose(fp);
    if (!b) return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    if (err) {
        free(b);
        return vp_error_set(VP_ERR_IO, "%s: read error (is it a directory?)", path);
    }
    b[n] = '\0';
    *buf = b, *len = n;
    return VP_OK;
}

void vp_path_stem(const char *path, char *out)
{
    const char *s = strrchr(path, '/');
    s = s ? s + 1 : path;
    snprintf(out, 64, "%s", s);
    char *dot = strchr(out, '.');
    if (dot && dot != out) *dot = '\0';
}

static const struct {
    const char *ext;
    vp_mesh_format f;
} exts[] = {{"stl", VP_MESH_FMT_STL}, {"nas", VP_MESH_FMT_NASTRAN}, {"bdf", VP_MESH_FMT_NASTRAN},
            {"obj", VP_MESH_FMT_OBJ}, {"ply", VP_MESH_FMT_PLY},     {"off", VP_MESH_FMT_OFF},
            {"asc", VP_MESH_FMT_ASC}};

vp_mesh_format vp_mesh_format_from_name(const char *name)
{
    for (size_t i = 0; i < sizeof exts / sizeof exts[0]; i++)
        if (strcasecmp(name, exts[i].ext) == 0) return exts[i].f;
    if (strcasecmp(name, "nastran") == 0) return VP_MESH_FMT_NASTRAN;
    return VP_MESH_FMT_UNKNOWN;
}

vp_mesh_format vp_mesh_format_from_path(const char *path)
{
    const char *dot = strrchr(path, '.');
    const char *slash = strrchr(path, '/');
    if (!dot || (slash && dot < slash)) return VP_MESH_FMT_UNKNOWN;
    return vp_mesh_format_from_name(dot + 1);
}

const char *vp_mesh_format_ext(vp_mesh_format f)
{
    for (size_t i = 0; i < sizeof exts / sizeof exts[0]; i++)
        if (exts[i].f == f) return exts[i].ext;
    return "";
}

vp_mesh_write_opts vp_mesh_write_defaults(void)
{
    vp_mesh_write_opts o = {0, VP_NAS_SMALL, 3};
    return o;
}

vp_status vp_mesh_validate(const vp_mesh *m, const char *what)
{
    if (m->nt <= 0 || m->np <= 0) return vp_error_set(VP_ERR_FORMAT, "%s: mesh has no triangles", what);
    for (int32_t i = 0; i < 3 * m->np; i++)
        if (!isfinite(m->P[i]))
            return vp_error_set(VP_ERR_NUMERIC, "%s: node %d has a non-finite coordinate (NaN or Inf)", what,
                                (int)(i / 3 + 1));
    for (int32_t i = 0; i < 3 * m->nt; i++)
        if (m->t[i] < 0 || m->t[i] >= m->np)
            return vp_error_set(VP_ERR_FORMAT, "%s: triangle %d refers to node %d, but there are %d nodes", what,
                                (int)(i / 3 + 1), (int)m->t[i] + 1, (int)m->np);
    return VP_OK;
}

/* Hash of three doubles' bits. */
static uint64_t hash3(const double *p)
{
    uint64_t h = 1469598103934665603ull;
    for (int a = 0; a < 3; a++) {
        double v = p[a] == 0 ? 0.0 : p[a]; /* -0 == +0 */
        uint64_t u;
        memcpy(&u, &v, 8);
        h ^= u + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
        h *= 1099511628211ull;
    }
    /* splitmix64 finaliser: float-derived doubles have all-zero low mantissa bits */
    h ^= h >> 30, h *= 0xbf58476d1ce4e5b9ull;
    h ^= h >> 27, h *= 0x94d049bb133111ebull;
    return h ^ (h >> 31);
}

vp_status vp_mesh_weld_exact(vp_mesh *m)
{
    size_t cap = 16;
    while (cap < 2 * (size_t)m->np) cap <<= 1;
    int32_t *slot = malloc(sizeof(int32_t) * cap), *map = malloc(sizeof(int32_t) * (size_t)(m->np + 1));
    if (!slot || !map) {
        free(slot), free(map);
        return vp_error_set(VP_ERR_MEM, "mesh: out of memory while welding");
    }
    memset(slot, 0xff, sizeof(int32_t) * cap);
    int32_t n = 0;
    for (int32_t i = 0; i < m->np; i++) {
        const double *p = m->P + 3 * (size_t)i;
        size_t h = hash3(p) & (cap - 1);
        for (;;) {
            int32_t s = slot[h];
            if (s < 0) {
                slot[h] = n;
                memmove(m->P + 3 * (size_t)n, p, sizeof(double) * 3);
                map[i] = n++;
                break;
            }
            const double *q = m->P + 3 * (size_t)s;
            if (q[0] == p[0] && q[1] == p[1] && q[2] == p[2]) {
                map[i] = s;
                break;
            }
            h = (h + 1) & (cap - 1);
        }
    }
    for (int32_t i = 0; i < 3 * m->nt; i++) m->t[i] = map[m->t[i]];
    m->np = n;
    free(slot), free(map);
    return VP_OK;
}

vp_status vp_mesh_read(const char *path, vp_mesh *m)
{
    vp_mesh_init(m);
    vp_status s;
    switch (vp_mesh_format_from_path(path)) {
    case VP_MESH_FMT_STL: s = vp_mesh_read_stl(path, m); break;
    case VP_MESH_FMT_NASTRAN: s = vp_mesh_read_nastran(path, m); break;
    case VP_MESH_FMT_OBJ: s = vp_mesh_read_obj(path, m); break;
    case VP_MESH_FMT_PLY: s = vp_mesh_read_ply(path, m); break;
    case VP_MESH_FMT_OFF: s = vp_mesh_read_off(path, m); break;
    case VP_MESH_FMT_ASC: s = vp_mesh_read_asc(path, m); break;
    default:
        return vp_error_set(VP_ERR_ARG, "%s: unknown mesh format (expected .stl .nas .bdf .obj .ply .off .asc)", path);
    }
    if (!s) s = vp_mesh_validate(m, path);
    if (!s && !m->name[0]) vp_path_stem(path, m->name);
    if (s) vp_mesh_free(m);
    return s;
}

vp_status vp_mesh_write_many(const char *path, const vp_mesh *meshes, int n, const vp_mesh_write_opts *opts)
{
    vp_mesh_write_opts o = opts ? *opts : vp_mesh_write_defaults();
    vp_mesh_format f = vp_mesh_format_from_path(path);
    if (f == VP_MESH_FMT_UNKNOWN || f == VP_MESH_FMT_ASC)
        return vp_error_set(VP_ERR_ARG, "%s: cannot write this mesh format (use .stl .nas .obj .ply .off)", path);
    for (int i = 0; i < n; i++) {
        vp_status s = vp_mesh_validate(&meshes[i], path);
        if (s) return s;
    }
    vp_atomic a;
    vp_status s = vp_atomic_fopen(&a, path);
    if (s) return s;
    switch (f) {
    case VP_MESH_FMT_STL: s = vp_mesh_put_stl(a.fp, meshes, n, o.stl_ascii); break;
    case VP_MESH_FMT_NASTRAN: s = vp_mesh_put_nastran(a.fp, meshes, n, o.nas_field, o.nas_decimals, path); break;
    case VP_MESH_FMT_OBJ: s = vp_mesh_put_obj(a.fp, meshes, n); break;
    case VP_MESH_FMT_PLY: s = vp_mesh_put_ply(a.fp, meshes, n); break;
    default: s = vp_mesh_put_off(a.fp, meshes, n); break;
    }
    if (s) {
        vp_atomic_abort(&a);
        return s;
    }
    return vp_atomic_commit(&a);
}

vp_status vp_mesh_write(const char *path, const vp_mesh *m, const vp_mesh_write_opts *opts)
{
    return vp_mesh_write_many(path, m, 1, opts);
}

void vp_mesh_put_ascii_nodes(FILE *fp, const vp_mesh *ms, int n)
{
    for (int i = 0; i < n; i++)
        for (int32_t v = 0; v < ms[i].np; v++)
            fprintf(fp, "%.17g %.17g %.17g\n", ms[i].P[3 * (size_t)v], ms[i].P[3 * (size_t)v + 1],
                    ms[i].P[3 * (size_t)v + 2]);
}
