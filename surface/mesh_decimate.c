/* Decimation by quadric edge collapse (Garland & Heckbert, "Surface simplification using quadric
 * error metrics", SIGGRAPH 1997): collapse the cheapest edge into the point that minimises the
 * summed squared distance to the planes of the faces it replaces. A collapse is refused when it
 * breaks the link condition (would make the surface non-manifold), flips a face, makes a face
 * worse than min(0.2, worst q around) in quality, or makes a new face cross another face
 * (checked on a uniform grid of the faces). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_topology.h"
#include "vp_surface.h"

typedef struct {
    int32_t *f;
    int32_t n, cap;
} flist;

/* Heap entry: 24 bytes, no collapse point (recomputed at pop from the same quadrics and ends, which
 * the stamps guarantee unchanged); the heap is 4-ary. Both because popping this heap of several
 * million lazily invalidated entries was a third of the decimation time, in cache misses. */
typedef struct {
    double cost;
    int32_t u, v;
    uint32_t su, sv;
} cand;

typedef struct {
    cand *a;
    size_t n, cap;
} heap;

typedef struct {
    vp_mesh *m;
    flist *vf;
    double *Q; /* 10 per node */
    uint32_t *stamp;
    uint8_t *dead_v, *dead_f;
    heap H;
    /* face grid: cell hash -> list of faces (stale entries are filtered on use) */
    double lo[3], h;
    uint64_t *ckey;
    flist *cell;
    size_t ccap, cells_used;
} dctx;

static int heap_push(heap *H, const cand *c)
{
    if (H->n == H->cap) {
        size_t cap = H->cap ? 2 * H->cap : 4096;
        cand *a = realloc(H->a, sizeof(cand) * cap);
        if (!a) return -1;
        H->a = a, H->cap = cap;
    }
    size_t i = H->n++;
    while (i > 0) {
        size_t p = (i - 1) / 4;
        if (H->a[p].cost <= c->cost) break;
        H->a[i] = H->a[p], i = p;
    }
    H->a[i] = *c;
    return 0;
}

static cand heap_pop(heap *H)
{
    cand top = H->a[0], last = H->a[--H->n];
    size_t i = 0;
    for (;;) {
        size_t c0 = 4 * i + 1, s = i;
        double cs = last.cost;
        for (size_t c = c0; c < c0 + 4 && c < H->n; c++)
            if (H->a[c].cost < cs) s = c, cs = H->a[c].cost;
        if (s == i) break;
        H->a[i] = H->a[s], i = s;
    }
    if (H->n) H->a[i] = last;
    return top;
}

/* fmin/fmax are library calls (NaN rules) and were 7 % of the time in the box tests below */
static inline double mn(double a, double b) { return a < b ? a : b; }
static inline double mx(double a, double b) { return a > b ? a : b; }

static int fl_add(flist *l, int32_t f)
{
    if (l->n == l->cap) {
        int32_t cap = l->cap ? 2 * l->cap : 8;
        int32_t *n = realloc(l->f, sizeof(int32_t) * (size_t)cap);
        if (!n) return -1;
        l->f = n, l->cap = cap;
    }
    l->f[l->n++] = f;
    return 0;
}

static void fl_remove(flist *l, int32_t f)
{
    for (int32_t i = 0; i < l->n; i++)
        if (l->f[i] == f) {
            l->f[i] = l->f[--l->n];
            return;
        }
}

static void face_plane_quadric(const double *a, const double *b, const double *c, double *q)
{
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(l > 0)) return;
    double w = 0.5 * l; /* area weighted */
    for (int k = 0; k < 3; k++) n[k] /= l;
    double d = -(n[0] * a[0] + n[1] * a[1] + n[2] * a[2]);
    double p[4] = {n[0], n[1], n[2], d};
    int i = 0;
    for (int r = 0; r < 4; r++)
        for (int s = r; s < 4; s++) q[i++] += w * p[r] * p[s];
}

static double quad_eval(const double *q, const double *x)
{
    /* q: a11 a12 a13 a14 a22 a23 a24 a33 a34 a44 */
    return q[0] * x[0] * x[0] + 2 * q[1] * x[0] * x[1] + 2 * q[2] * x[0] * x[2] + 2 * q[3] * x[0] + q[4] * x[1] * x[1] +
           2 * q[5] * x[1] * x[2] + 2 * q[6] * x[1] + q[7] * x[2] * x[2] + 2 * q[8] * x[2] + q[9];
}

static void best_point(const dctx *D, int32_t u, int32_t v, double *x, double *cost)
{
    double q[10];
    for (int i = 0; i < 10; i++) q[i] = D->Q[10 * (size_t)u + i] + D->Q[10 * (size_t)v + i];
    const double *pu = D->m->P + 3 * (size_t)u, *pv = D->m->P + 3 * (size_t)v;
    double A[3][3] = {{q[0], q[1], q[2]}, {q[1], q[4], q[5]}, {q[2], q[5], q[7]}}, b[3] = {-q[3], -q[6], -q[8]};
    double det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) - A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                 A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
    double tr = A[0][0] + A[1][1] + A[2][2];
    double cands[4][3];
    int nc = 0;
    if (fabs(det) > 1e-9 * tr * tr * tr && tr > 0) {
        double y[3];
        for (int c = 0; c < 3; c++) {
            double M[3][3];
            memcpy(M, A, sizeof M);
            for (int r = 0; r < 3; r++) M[r][c] = b[r];
            y[c] = (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                    M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0])) /
                   det;
        }
        /* keep the optimum near the edge (far optima come from nearly flat quadrics) */
        double e2 = 0, d2 = 0;
        for (int k = 0; k < 3; k++) {
            double mid = 0.5 * (pu[k] + pv[k]);
            e2 += (pu[k] - pv[k]) * (pu[k] - pv[k]);
            d2 += (y[k] - mid) * (y[k] - mid);
        }
        if (d2 <= e2) memcpy(cands[nc++], y, sizeof y);
    }
    for (int k = 0; k < 3; k++) cands[nc][k] = 0.5 * (pu[k] + pv[k]);
    nc++;
    memcpy(cands[nc++], pu, sizeof(double) * 3);
    memcpy(cands[nc++], pv, sizeof(double) * 3);
    double best = INFINITY;
    for (int i = 0; i < nc; i++) {
        double c = quad_eval(q, cands[i]);
        if (c < best) best = c, memcpy(x, cands[i], sizeof(double) * 3);
    }
    *cost = best < 0 ? 0 : best;
}

static int push_edge(dctx *D, int32_t u, int32_t v)
{
    cand c;
    double x[3];
    c.u = u, c.v = v, c.su = D->stamp[u], c.sv = D->stamp[v];
    best_point(D, u, v, x, &c.cost);
    return heap_push(&D->H, &c);
}

static void normal_of(const double *a, const double *b, const double *c, double *n)
{
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    n[0] = u[1] * v[2] - u[2] * v[1], n[1] = u[2] * v[0] - u[0] * v[2], n[2] = u[0] * v[1] - u[1] * v[0];
}

/* ---- face grid ---- */
static uint64_t cell_key(int64_t x, int64_t y, int64_t z)
{
    return ((uint64_t)(x & 0x1fffff) << 42) | ((uint64_t)(y & 0x1fffff) << 21) | (uint64_t)(z & 0x1fffff);
}

static flist *cell_get(dctx *D, uint64_t key, int create)
{
    size_t i = (key * 0x9e3779b97f4a7c15ull) >> 17 & (D->ccap - 1);
    while (D->ckey[i] != UINT64_MAX) {
        if (D->ckey[i] == key) return &D->cell[i];
        i = (i + 1) & (D->ccap - 1);
    }
    if (!create) return NULL;
    D->ckey[i] = key;
    return &D->cell[i];
}

static void face_cells(const dctx *D, const double *const V[3], int64_t c0[3], int64_t c1[3])
{
    for (int a = 0; a < 3; a++) {
        double lo = mn(V[0][a], mn(V[1][a], V[2][a])), hi = mx(V[0][a], mx(V[1][a], V[2][a]));
        c0[a] = (int64_t)floor((lo - D->lo[a]) / D->h);
        c1[a] = (int64_t)floor((hi - D->lo[a]) / D->h);
    }
}

static int grid_add(dctx *D, int32_t f)
{
    const int32_t *t = D->m->t + 3 * (size_t)f;
    const double *V[3] = {D->m->P + 3 * (size_t)t[0], D->m->P + 3 * (size_t)t[1], D->m->P + 3 * (size_t)t[2]};
    int64_t c0[3], c1[3];
    face_cells(D, V, c0, c1);
    for (int64_t z = c0[2]; z <= c1[2]; z++)
        for (int64_t y = c0[1]; y <= c1[1]; y++)
            for (int64_t x = c0[0]; x <= c1[0]; x++) {
                if (2 * (D->cells_used + 1) > D->ccap) return -1;
                flist *l = cell_get(D, cell_key(x, y, z), 1);
                if (!l->cap) D->cells_used++;
                int present = 0; /* drop dead entries while looking for f */
                for (int32_t i = 0; i < l->n;) {
                    if (D->dead_f[l->f[i]]) l->f[i] = l->f[--l->n];
                    else present |= l->f[i++] == f;
                }
                if (!present && fl_add(l, f)) return -1;
            }
    return 0;
}

/* Takes face f out of the cells of its current box: done before its nodes move, so that the cell
 * lists hold no stale faces for crosses_any to scan (they used to stay until the next rebuild). */
static void grid_remove(dctx *D, int32_t f)
{
    const int32_t *t = D->m->t + 3 * (size_t)f;
    const double *V[3] = {D->m->P + 3 * (size_t)t[0], D->m->P + 3 * (size_t)t[1], D->m->P + 3 * (size_t)t[2]};
    int64_t c0[3], c1[3];
    face_cells(D, V, c0, c1);
    for (int64_t z = c0[2]; z <= c1[2]; z++)
        for (int64_t y = c0[1]; y <= c1[1]; y++)
            for (int64_t x = c0[0]; x <= c1[0]; x++) {
                flist *l = cell_get(D, cell_key(x, y, z), 0);
                if (l) fl_remove(l, f);
            }
}

/* Re-buckets the live faces with cell size h (faces grow as the mesh coarsens). */
static int grid_rebuild(dctx *D, double h)
{
    for (size_t i = 0; i < D->ccap; i++) D->cell[i].n = 0;
    memset(D->ckey, 0xff, sizeof(uint64_t) * D->ccap);
    for (size_t i = 0; i < D->ccap; i++) free(D->cell[i].f), D->cell[i].f = NULL, D->cell[i].cap = 0;
    D->cells_used = 0;
    D->h = h;
    for (int32_t f = 0; f < D->m->nt; f++)
        if (!D->dead_f[f] && grid_add(D, f)) return -1;
    return 0;
}

/* Some node of W strictly above and some strictly below the plane n.x = d. */
static int straddles(const double *n, double d, const double *const W[3])
{
    double e = 1e-12 * (fabs(d) + sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) *
                                      (fabs(W[0][0]) + fabs(W[0][1]) + fabs(W[0][2]) + 1));
    int pos = 0, neg = 0;
    for (int k = 0; k < 3; k++) {
        double s = n[0] * W[k][0] + n[1] * W[k][1] + n[2] * W[k][2] - d;
        pos |= s > e, neg |= s < -e;
    }
    return pos && neg;
}

static int straddles_face(const double *const A[3], const double *const W[3])
{
    double n[3];
    normal_of(A[0], A[1], A[2], n);
    return straddles(n, n[0] * A[0][0] + n[1] * A[0][1] + n[2] * A[0][2], W);
}

/* Does the triangle V (a new face around the kept node u) cross a live face not touching u or v? */
static int crosses_any(dctx *D, const double *const V[3], int32_t u, int32_t v)
{
    int64_t c0[3], c1[3];
    face_cells(D, V, c0, c1);
    double blo[3], bhi[3], pn[3], pd;
    for (int a = 0; a < 3; a++) blo[a] = mn(V[0][a], mn(V[1][a], V[2][a])), bhi[a] = mx(V[0][a], mx(V[1][a], V[2][a]));
    normal_of(V[0], V[1], V[2], pn);
    pd = pn[0] * V[0][0] + pn[1] * V[0][1] + pn[2] * V[0][2];
    for (int64_t z = c0[2]; z <= c1[2]; z++)
        for (int64_t y = c0[1]; y <= c1[1]; y++)
            for (int64_t x = c0[0]; x <= c1[0]; x++) {
                flist *l = cell_get(D, cell_key(x, y, z), 0);
                if (!l) continue;
                for (int32_t i = 0; i < l->n; i++) {
                    int32_t g = l->f[i];
                    if (D->dead_f[g]) continue;
                    const int32_t *tg = D->m->t + 3 * (size_t)g;
                    if (tg[0] == u || tg[1] == u || tg[2] == u || tg[0] == v || tg[1] == v || tg[2] == v) continue;
                    const double *W[3] = {D->m->P + 3 * (size_t)tg[0], D->m->P + 3 * (size_t)tg[1],
                                          D->m->P + 3 * (size_t)tg[2]};
                    int apart = 0; /* bounding boxes, then the sides of V's plane */
                    for (int a = 0; a < 3 && !apart; a++)
                        apart = mx(W[0][a], mx(W[1][a], W[2][a])) < blo[a] ||
                                mn(W[0][a], mn(W[1][a], W[2][a])) > bhi[a];
                    if (apart) continue;
                    /* a crossing needs nodes strictly on both sides of each face's plane */
                    if (!straddles(pn, pd, W) || !straddles_face(W, V)) continue;
                    if (vp_tris_cross(V, W)) return 1;
                }
            }
    return 0;
}

/* Node set around n (excluding n), into out; returns the count (max cap). */
static int ring(const dctx *D, int32_t n, int32_t *out, int cap)
{
    int k = 0;
    const flist *l = &D->vf[n];
    for (int32_t i = 0; i < l->n; i++) {
        const int32_t *t = D->m->t + 3 * (size_t)l->f[i];
        for (int j = 0; j < 3; j++) {
            int32_t w = t[j];
            if (w == n) continue;
            int seen = 0;
            for (int q = 0; q < k; q++) seen |= out[q] == w;
            if (!seen && k < cap) out[k++] = w;
        }
    }
    return k;
}

#define RING_MAX 256
#ifndef VP_DECIMATE_QFLOOR
#define VP_DECIMATE_QFLOOR 0.2
#endif

/* All the tests a collapse of (u, v) into x must pass. */
static int collapse_ok(dctx *D, int32_t u, int32_t v, const double *x)
{
    int32_t ru[RING_MAX], rv[RING_MAX];
    int nu = ring(D, u, ru, RING_MAX), nv = ring(D, v, rv, RING_MAX);
    if (nu >= RING_MAX || nv >= RING_MAX) return 0;
    /* link condition: the common neighbours are exactly the two opposite nodes */
    int common = 0;
    int32_t opp[2] = {-1, -1};
    for (int i = 0; i < nu; i++)
        for (int j = 0; j < nv; j++)
            if (ru[i] == rv[j]) {
                if (common < 2) opp[common] = ru[i];
                common++;
            }
    if (common != 2) return 0;
    int shared = 0;
    for (int32_t i = 0; i < D->vf[u].n; i++) {
        const int32_t *t = D->m->t + 3 * (size_t)D->vf[u].f[i];
        if (t[0] == v || t[1] == v || t[2] == v) shared++;
    }
    if (shared != 2) return 0;
    /* the opposite nodes keep at least three faces */
    for (int k = 0; k < 2; k++)
        if (D->vf[opp[k]].n <= 3) return 0;
    if (nu + nv - 4 < 3) return 0;
    /* faces that stay: no flip, quality kept, no new crossing */
    double qworst = 1;
    for (int pass = 0; pass < 3; pass++) { /* worst quality; flips and quality; crossings */
        int32_t nodes[2] = {u, v};
        for (int w = 0; w < 2; w++) {
            const flist *l = &D->vf[nodes[w]];
            for (int32_t i = 0; i < l->n; i++) {
                const int32_t *t = D->m->t + 3 * (size_t)l->f[i];
                int has_u = t[0] == u || t[1] == u || t[2] == u, has_v = t[0] == v || t[1] == v || t[2] == v;
                const double *V[3], *W[3];
                for (int j = 0; j < 3; j++) {
                    V[j] = D->m->P + 3 * (size_t)t[j];
                    W[j] = (t[j] == u || t[j] == v) ? x : V[j];
                }
                if (pass == 0) {
                    double q = vp_tri_quality(V[0], V[1], V[2]);
                    if (q < qworst) qworst = q;
                    continue;
                }
                if (has_u && has_v) continue; /* removed */
                double n0[3], n1[3];
                normal_of(V[0], V[1], V[2], n0);
                normal_of(W[0], W[1], W[2], n1);
                double l0 = sqrt(n0[0] * n0[0] + n0[1] * n0[1] + n0[2] * n0[2]),
                       l1 = sqrt(n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2]);
                if (!(l1 > 0) || n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2] < 0.3 * l0 * l1) return 0;
                if (vp_tri_quality(W[0], W[1], W[2]) < fmin(VP_DECIMATE_QFLOOR, qworst)) return 0;
                if (pass == 2 && crosses_any(D, W, u, v)) return 0;
            }
        }
    }
    return 1;
}

static int do_collapse(dctx *D, int32_t u, int32_t v, const double *x)
{
    flist *lu = &D->vf[u], *lv = &D->vf[v];
    for (int32_t i = 0; i < lu->n; i++) grid_remove(D, lu->f[i]);
    for (int32_t i = 0; i < lv->n; i++) grid_remove(D, lv->f[i]);
    for (int32_t i = 0; i < lv->n; i++) {
        int32_t f = lv->f[i];
        int32_t *t = D->m->t + 3 * (size_t)f;
        if (t[0] == u || t[1] == u || t[2] == u) { /* the two faces on the edge die */
            D->dead_f[f] = 1;
            for (int j = 0; j < 3; j++)
                if (t[j] != v) fl_remove(&D->vf[t[j]], f);
            continue;
        }
        for (int j = 0; j < 3; j++)
            if (t[j] == v) t[j] = u;
        if (fl_add(lu, f)) return -1;
    }
    lv->n = 0;
    D->dead_v[v] = 1;
    memcpy(D->m->P + 3 * (size_t)u, x, sizeof(double) * 3);
    for (int i = 0; i < 10; i++) D->Q[10 * (size_t)u + i] += D->Q[10 * (size_t)v + i];
    D->stamp[u]++, D->stamp[v]++;
    for (int32_t i = 0; i < lu->n; i++)
        if (grid_add(D, lu->f[i])) return -1;
    /* only the edges at u changed cost (the others keep their quadrics and ends) */
    int32_t r[RING_MAX];
    int n = ring(D, u, r, RING_MAX);
    for (int i = 0; i < n; i++)
        if (push_edge(D, u, r[i])) return -1;
    return 0;
}

static double min_quality(const vp_mesh *m)
{
    double q = 1;
    for (int32_t f = 0; f < m->nt; f++) {
        const int32_t *t = m->t + 3 * (size_t)f;
        double x = vp_tri_quality(m->P + 3 * (size_t)t[0], m->P + 3 * (size_t)t[1], m->P + 3 * (size_t)t[2]);
        if (x < q) q = x;
    }
    return q;
}

static vp_status decimate_pass(vp_mesh *m, int32_t target_nt, vp_decimate_report *rep)
{
    vp_decimate_report r = {min_quality(m), 0, m->nt, m->nt};
    if (target_nt < 4) target_nt = 4;
    if (m->nt <= target_nt) {
        r.q_min_after = r.q_min_before;
        if (rep) *rep = r;
        return VP_OK;
    }
    int32_t np0 = m->np;
    dctx D;
    memset(&D, 0, sizeof D);
    D.m = m;
    D.vf = calloc((size_t)m->np, sizeof(flist));
    D.Q = calloc(10 * (size_t)m->np, sizeof(double));
    D.stamp = calloc((size_t)m->np, sizeof(uint32_t));
    D.dead_v = calloc((size_t)m->np, 1);
    D.dead_f = calloc((size_t)m->nt, 1);
    D.ccap = 1 << 16;
    while (D.ccap < 4 * (size_t)m->nt) D.ccap <<= 1;
    D.ckey = malloc(sizeof(uint64_t) * D.ccap);
    D.cell = calloc(D.ccap, sizeof(flist));
    vp_status s = VP_OK;
    if (!D.vf || !D.Q || !D.stamp || !D.dead_v || !D.dead_f || !D.ckey || !D.cell)
        s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    if (!s) {
        memset(D.ckey, 0xff, sizeof(uint64_t) * D.ccap);
        double lo[3] = {INFINITY, INFINITY, INFINITY}, elen = 0;
        for (int32_t v = 0; v < m->np; v++)
            for (int a = 0; a < 3; a++) lo[a] = fmin(lo[a], m->P[3 * (size_t)v + a]);
        for (int32_t f = 0; f < m->nt; f++) {
            const int32_t *t = m->t + 3 * (size_t)f;
            for (int k = 0; k < 3; k++) {
                const double *a = m->P + 3 * (size_t)t[k], *b = m->P + 3 * (size_t)t[(k + 1) % 3];
                elen += sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
            }
        }
        elen /= 3.0 * m->nt;
        memcpy(D.lo, lo, sizeof lo);
        D.h = 2 * elen; /* doubled each time the face count drops fourfold (grid_rebuild) */
    }
    for (int32_t f = 0; !s && f < m->nt; f++) {
        const int32_t *t = m->t + 3 * (size_t)f;
        for (int k = 0; k < 3; k++)
            if (fl_add(&D.vf[t[k]], f)) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
        if (!s && grid_add(&D, f)) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory (face grid)");
    }
    /* node quadrics: the sum over its faces' planes */
    if (!s) {
        memset(D.Q, 0, sizeof(double) * 10 * (size_t)m->np);
        for (int32_t f = 0; f < m->nt; f++) {
            const int32_t *t = m->t + 3 * (size_t)f;
            double q[10] = {0};
            face_plane_quadric(m->P + 3 * (size_t)t[0], m->P + 3 * (size_t)t[1], m->P + 3 * (size_t)t[2], q);
            for (int k = 0; k < 3; k++)
                for (int i = 0; i < 10; i++) D.Q[10 * (size_t)t[k] + i] += q[i];
        }
    }
    for (int32_t f = 0; !s && f < m->nt; f++) {
        const int32_t *t = m->t + 3 * (size_t)f;
        for (int k = 0; k < 3; k++)
            if (t[k] < t[(k + 1) % 3] && push_edge(&D, t[k], t[(k + 1) % 3]))
                s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    }
    int32_t alive = m->nt, next_rebuild = m->nt / 4;
    while (!s && alive > target_nt && D.H.n) {
        if (alive < next_rebuild) {
            if (grid_rebuild(&D, 2 * D.h)) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory (face grid)");
            next_rebuild = alive / 4;
        }
        cand c = heap_pop(&D.H);
        if (D.dead_v[c.u] || D.dead_v[c.v] || D.stamp[c.u] != c.su || D.stamp[c.v] != c.sv) continue;
        double x[3], cost;
        best_point(&D, c.u, c.v, x, &cost);
        if (!collapse_ok(&D, c.u, c.v, x)) continue;
        if (do_collapse(&D, c.u, c.v, x)) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
        alive -= 2;
    }
    if (!s) { /* compact */
        int32_t *map = malloc(sizeof(int32_t) * (size_t)m->np);
        if (!map) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
        else {
            int32_t nn = 0, nf = 0;
            for (int32_t v = 0; v < m->np; v++) {
                map[v] = -1;
                if (!D.dead_v[v] && D.vf[v].n > 0) {
                    memmove(m->P + 3 * (size_t)nn, m->P + 3 * (size_t)v, sizeof(double) * 3);
                    map[v] = nn++;
                }
            }
            for (int32_t f = 0; f < m->nt; f++) {
                if (D.dead_f[f]) continue;
                for (int k = 0; k < 3; k++) m->t[3 * (size_t)nf + k] = map[m->t[3 * (size_t)f + k]];
                if (m->tissue) m->tissue[nf] = m->tissue[f];
                nf++;
            }
            m->np = nn, m->nt = nf;
            free(map);
        }
    }
    free(D.Q), free(D.stamp), free(D.dead_v), free(D.dead_f), free(D.H.a), free(D.ckey);
    if (D.cell) {
        for (size_t i = 0; i < D.ccap; i++) free(D.cell[i].f);
        free(D.cell);
    }
    if (D.vf) {
        for (int32_t v = 0; v < np0; v++) free(D.vf[v].f);
        free(D.vf);
    }
    r.nt_after = m->nt;
    r.q_min_after = min_quality(m);
    if (rep) *rep = r;
    return s;
}

/* Passes that halve the face count down to four times the target, then to twice the target and
 * to the target: each pass starts from fresh quadrics and revives the collapses the previous one
 * refused, which lowers the largest deviation (1 mm head-phantom skull at 3000 faces: 3.4 mm in
 * one pass, about 2 mm in three; 1.6 mm after HC smoothing). */
vp_status vp_mesh_decimate(vp_mesh *m, int32_t target_nt, vp_decimate_report *rep)
{
    vp_decimate_report r = {0}, ri;
    vp_status s = VP_OK;
    int first = 1;
    for (int k = 2; k >= 0 && !s; k--) {
        int32_t t = target_nt << k;
        if (k > 0 && m->nt <= 2 * t) continue;
        s = decimate_pass(m, t, &ri);
        if (first) r.q_min_before = ri.q_min_before, r.nt_before = ri.nt_before, first = 0;
        r.q_min_after = ri.q_min_after, r.nt_after = ri.nt_after;
    }
    if (!s && rep) *rep = r;
    return s;
}
