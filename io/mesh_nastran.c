/* NASTRAN bulk data: GRID and CTRIA3 (and CQUAD4, split in two, on reading) in small (8
 * columns), large (16 columns, "*" continuation) or free (comma) field format. PID is the
 * tissue id. A file with BEGIN BULK must end with ENDDATA, which is how truncation shows. */
#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "mesh_build.h"
#include "vp_mesh_io.h"

#define NF 24

typedef struct {
    char f[NF][24];
    int n;
} card;

static void trim_copy(char *dst, const char *src, size_t len)
{
    while (len && isspace((unsigned char)*src)) src++, len--;
    while (len && isspace((unsigned char)src[len - 1])) len--;
    if (len > 23) len = 23;
    memcpy(dst, src, len);
    dst[len] = '\0';
}

/* Appends fields of one physical line (after the name field for continuation lines). */
static void split_fixed(card *c, const char *line, size_t len, int width, int first)
{
    size_t pos = first ? 8 : 8; /* both the name and a continuation marker take 8 columns */
    if (first) {
        trim_copy(c->f[c->n++], line, len < 8 ? len : 8);
    }
    for (int k = 0; k < (width == 8 ? 8 : 4) && pos < len && c->n < NF; k++, pos += (size_t)width) {
        size_t w = len - pos < (size_t)width ? len - pos : (size_t)width;
        trim_copy(c->f[c->n++], line + pos, w);
    }
}

static void split_free(card *c, const char *line, size_t len)
{
    size_t a = 0;
    while (a <= len && c->n < NF) {
        size_t b = a;
        while (b < len && line[b] != ',') b++;
        trim_copy(c->f[c->n++], line + a, b - a);
        a = b + 1;
    }
}

/* NASTRAN reals may omit the E: "1.5-3" is 1.5e-3. */
static int nas_real(const char *s, double *out)
{
    char b[48];
    int k = 0;
    for (int i = 0; s[i] && k < 44; i++) {
        char ch = s[i];
        if (ch == 'D' || ch == 'd') ch = 'e';
        if ((ch == '+' || ch == '-') && i > 0 && k > 0 && b[k - 1] != 'e' && b[k - 1] != 'E') b[k++] = 'e';
        b[k++] = ch;
    }
    b[k] = '\0';
    if (!k) return 0;
    char *e;
    *out = strtod(b, &e);
    return *e == '\0';
}

static int nas_int(const char *s, long *out)
{
    char *e;
    if (!*s) return 0;
    *out = strtol(s, &e, 10);
    return *e == '\0';
}

typedef struct {
    long id;
    int32_t idx;
} idmap;

static int cmp_id(const void *a, const void *b)
{
    long x = ((const idmap *)a)->id, y = ((const idmap *)b)->id;
    return x < y ? -1 : x > y;
}

static int32_t find_node(const idmap *map, int32_t n, long id)
{
    idmap key = {id, 0};
    const idmap *r = bsearch(&key, map, (size_t)n, sizeof *map, cmp_id);
    return r ? r->idx : -1;
}

vp_status vp_mesh_read_nastran(const char *path, vp_mesh *m)
{
    char *buf;
    size_t len;
    vp_status s = vp_read_file(path, &buf, &len);
    if (s) return s;
    vp_mesh_build mb;
    vp_mb_init(&mb);
    idmap *map = NULL;
    int32_t nmap = 0, capmap = 0;
    long *elems = NULL; /* g1 g2 g3 pid per triangle (grid ids, resolved at the end) */
    size_t nel = 0, capel = 0;
    int begin = 0, end = 0, lineno = 0;
    char *p = buf;
    while (*p && !s) {
        char *line = p;
        char *nl = strchr(p, '\n');
        size_t l = nl ? (size_t)(nl - p) : strlen(p);
        p = nl ? nl + 1 : p + l;
        lineno++;
        while (l && (line[l - 1] == '\r')) l--;
        if (!l || line[0] == '$') continue;
        card c;
        memset(&c, 0, sizeof c);
        int is_free = memchr(line, ',', l) != NULL;
        if (is_free) split_free(&c, line, l);
        else {
            char name[9];
            trim_copy(name, line, l < 8 ? l : 8);
            int large = name[0] && name[strlen(name) - 1] == '*';
            split_fixed(&c, line, l, large ? 16 : 8, 1);
            if (large) { /* continuation lines start with '*' */
                while (*p == '*' && c.n < NF) {
                    char *l2 = p, *n2 = strchr(p, '\n');
                    size_t ll = n2 ? (size_t)(n2 - p) : strlen(p);
                    p = n2 ? n2 + 1 : p + ll;
                    lineno++;
                    while (ll && l2[ll - 1] == '\r') ll--;
                    split_fixed(&c, l2, ll, 16, 0);
                }
            }
        }
        char *nm = c.f[0];
        size_t nl2 = strlen(nm);
        if (nl2 && nm[nl2 - 1] == '*') nm[nl2 - 1] = '\0';
        if (strncasecmp(line, "BEGIN BULK", 10) == 0 || strcasecmp(nm, "BEGIN BULK") == 0) {
            begin = 1;
            continue;
        }
        if (strcasecmp(nm, "ENDDATA") == 0) {
            end = 1;
            break;
        }
        if (strcasecmp(nm, "GRID") == 0) {
            long id;
            double x[3];
            if (c.n < 6 || !nas_int(c.f[1], &id) || !nas_real(c.f[3], &x[0]) || !nas_real(c.f[4], &x[1]) ||
                !nas_real(c.f[5], &x[2])) {
                s = vp_error_set(VP_ERR_FORMAT, "%s:%d: incomplete or malformed GRID card", path, lineno);
                break;
            }
            if (nmap == capmap) {
                capmap = capmap ? 2 * capmap : 1024;
                idmap *nmp = realloc(map, sizeof *map * (size_t)capmap);
                if (!nmp) {
                    s = vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
                    break;
                }
                map = nmp;
            }
            map[nmap].id = id, map[nmap].idx = mb.m.np;
            nmap++;
            if (!isfinite(x[0]) || !isfinite(x[1]) || !isfinite(x[2]))
                s = vp_error_set(VP_ERR_NUMERIC, "%s:%d: GRID %ld has a non-finite coordinate (NaN or Inf)", path, lineno,
                                 id);
            else s = vp_mb_node(&mb, x[0], x[1], x[2]);
        } else if (strcasecmp(nm, "CTRIA3") == 0 || strcasecmp(nm, "CQUAD4") == 0) {
            int quad = strcasecmp(nm, "CQUAD4") == 0;
            long v[6];
            int need = quad ? 7 : 6;
            int ok = c.n >= need;
            for (int k = 1; ok && k < need; k++) ok = nas_int(c.f[k], &v[k - 1]);
            if (!ok) {
                s = vp_error_set(VP_ERR_FORMAT, "%s:%d: incomplete or malformed %s card", path, lineno, nm);
                break;
            }
            if (v[1] < 0 || v[1] > 65535) { /* the PID becomes a tissue id */
                s = vp_error_set(VP_ERR_FORMAT, "%s:%d: %s %ld has PID %ld; tissue ids are 0..65535", path, lineno, nm,
                                 v[0], v[1]);
                break;
            }
            for (int tri = 0; tri < (quad ? 2 : 1); tri++) {
                if (nel + 4 > capel) {
                    capel = capel ? 2 * capel : 4096;
                    long *ne = realloc(elems, sizeof(long) * capel);
                    if (!ne) {
                        s = vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
                        break;
                    }
                    elems = ne;
                }
                long *e = elems + nel;
                e[0] = v[2], e[1] = tri ? v[4] : v[3], e[2] = tri ? v[5] : v[4], e[3] = v[1];
                if (tri) e[0] = v[2], e[1] = v[4], e[2] = v[5];
                nel += 4;
            }
        }
    }
    if (!s && begin && !end) s = vp_error_set(VP_ERR_FORMAT, "%s: no ENDDATA card: the file is truncated", path);
    if (!s && nel == 0) s = vp_error_set(VP_ERR_FORMAT, "%s: no CTRIA3 elements found", path);
    if (!s && nmap == 0) s = vp_error_set(VP_ERR_FORMAT, "%s: no GRID cards found", path);
    if (!s) {
        qsort(map, (size_t)nmap, sizeof *map, cmp_id);
        for (int32_t i = 1; i < nmap && !s; i++)
            if (map[i].id == map[i - 1].id) s = vp_error_set(VP_ERR_FORMAT, "%s: GRID %ld is defined twice", path, map[i].id);
        for (size_t e = 0; e < nel && !s; e += 4) {
            int32_t g[3];
            for (int k = 0; k < 3 && !s; k++) {
                g[k] = find_node(map, nmap, elems[e + k]);
                if (g[k] < 0)
                    s = vp_error_set(VP_ERR_FORMAT, "%s: element %zu refers to GRID %ld, which is not defined", path,
                                     e / 4 + 1, elems[e + k]);
            }
            if (!s) s = vp_mb_face(&mb, g[0], g[1], g[2], (uint16_t)elems[e + 3]);
        }
    }
    free(map), free(elems), free(buf);
    if (s) {
        vp_mb_free(&mb);
        return s;
    }
    vp_mb_finish(&mb, m);
    return VP_OK;
}

/* A coordinate in `width` columns with `dec` decimals; 0 when it does not fit. */
static int fmt_real(char *out, double x, int width, int dec)
{
    int n = snprintf(out, 40, "%.*f", dec, x);
    if (n > width) return 0;
    return 1;
}

vp_status vp_mesh_put_nastran(FILE *fp, const vp_mesh *ms, int n, int field, int decimals, const char *path)
{
    if (decimals < 0 || decimals > 12) return vp_error_set(VP_ERR_ARG, "%s: NASTRAN precision %d out of 0..12", path, decimals);
    fprintf(fp, "$ NASTRAN bulk data written by voxphantom: GRID coordinates in mm, one PID per tissue\n");
    for (int i = 0; i < n; i++)
        fprintf(fp, "$ PID %d = %s\n", ms[i].tissue ? ms[i].tissue[0] : i + 1, ms[i].name[0] ? ms[i].name : "mesh");
    fprintf(fp, "BEGIN BULK\n");
    long base = 0;
    int width = field == VP_NAS_LARGE ? 16 : 8;
    for (int i = 0; i < n; i++) {
        for (int32_t v = 0; v < ms[i].np; v++) {
            const double *p = ms[i].P + 3 * (size_t)v;
            char x[3][48];
            for (int a = 0; a < 3; a++)
                if (!fmt_real(x[a], p[a] == 0 ? 0.0 : p[a], field == VP_NAS_FREE ? 40 : width, decimals))
                    return vp_error_set(VP_ERR_ARG,
                                        "%s: coordinate %.6g does not fit a %d-column NASTRAN field with %d decimals "
                                        "(use the large or free field format)",
                                        path, p[a], width, decimals);
            long id = base + v + 1;
            if (field == VP_NAS_FREE) fprintf(fp, "GRID,%ld,,%s,%s,%s\n", id, x[0], x[1], x[2]);
            else if (field == VP_NAS_LARGE)
                fprintf(fp, "GRID*   %16ld%16s%16s%16s\n*       %16s\n", id, "", x[0], x[1], x[2]);
            else {
                if (id > 99999999) return vp_error_set(VP_ERR_ARG, "%s: too many nodes for small field", path);
                fprintf(fp, "GRID    %8ld%8s%8s%8s%8s\n", id, "", x[0], x[1], x[2]);
            }
        }
        base += ms[i].np;
    }
    base = 0;
    long eid = 1;
    for (int i = 0; i < n; i++) {
        for (int32_t f = 0; f < ms[i].nt; f++, eid++) {
            const int32_t *t = ms[i].t + 3 * (size_t)f;
            int pid = ms[i].tissue ? ms[i].tissue[f] : i + 1;
            long g0 = base + t[0] + 1, g1 = base + t[1] + 1, g2 = base + t[2] + 1;
            if (field == VP_NAS_FREE) fprintf(fp, "CTRIA3,%ld,%d,%ld,%ld,%ld\n", eid, pid, g0, g1, g2);
            else if (field == VP_NAS_LARGE)
                fprintf(fp, "CTRIA3* %16ld%16d%16ld%16ld\n*       %16ld\n", eid, pid, g0, g1, g2);
            else fprintf(fp, "CTRIA3  %8ld%8d%8ld%8ld%8ld\n", eid, pid, g0, g1, g2);
        }
        base += ms[i].np;
    }
    fprintf(fp, "ENDDATA\n");
    return VP_OK;
}
