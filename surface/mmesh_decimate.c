/* The one decimator: quadric edge collapse (Garland & Heckbert, "Surface simplification using
 * quadric error metrics", SIGGRAPH 1997) of a multi-material surface (vp_mmesh, every interface
 * once), so shared interfaces coarsen for both tissues at once. Junction curves stay curves: their
 * nodes carry edge-line quadrics (as G&H's boundary constraints) and collapse only along the curve,
 * corners never move. Each tissue's own sub-surface keeps the link condition (Dey, Edelsbrunner,
 * Guha & Nekhayev 1999), so it stays a closed 2-manifold; no flips, no quality collapse, and no new
 * crossing or near contact between any two faces (vp_tris_near; face grid over every interface at
 * once). An exact first stage (vp_mmesh_flatten) removes the nodes of flat regions and straight
 * creases without any of the geometric tests, which marching tetrahedra leave by the million. The
 * flat stage and the first quadric pass of a large mesh run on z-slabs in parallel
 * (decimate_blocks); the later passes take their collapses under a cost bound there too (pass_tau). */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cand_queue.h"
#include "mesh_topology.h"
#include "vp_log.h"
#include "vp_memory.h"
#include "vp_surface.h"

typedef struct {
    int32_t *f;
    int32_t n, cap;
} flist;

/* The faces in a face-grid cell, with their boxes when they entered the grid (rounded outwards), as
 * seven arrays in one block (min x, y, z, max x, y, z, then the face ids): the crossing queries test
 * a cell's boxes against the query box in a loop the compiler vectorises, and read nothing else of
 * the faces outside it (the scan of about 380 entries per query was 40 % of the query's time). */
typedef struct {
    uint64_t key; /* the cell's hash key, UINT64_MAX in an empty slot of the table */
    float *b;     /* b[a * cap + i]: coordinate a (0-2 min, 3-5 max) of entry i; the ids follow at b + 6 cap */
    int32_t n, cap;
} clist;

static inline int32_t *cl_face(const clist *l) { return (int32_t *)(l->b + 6 * (size_t)l->cap); }
/* A face's entry in a cell list: its id, or ~id (negative) when its box covers more cells than one
 * (cell_hits then needs to know in which of them a query meets it). */
static inline int32_t cl_entry_face(int32_t e) { return e < 0 ? ~e : e; }

/* A face of a collapse's star and the cells it was in before the collapse (do_collapse). */
typedef struct {
    int32_t f;
    int64_t c0[3], c1[3];
} moved_face;

typedef struct {
    vp_mesh *m;
    uint16_t *side;    /* 2 per face */
    uint8_t *kind;     /* VP_MM_* per node (fixed: every allowed collapse keeps the kinds) */
    flist *vf;
    double *Q; /* 10 per node */
    uint32_t *stamp;
    uint8_t *dead_v, *dead_f;
    /* per node: all its faces have one (ordered) side pair; kept by rewire, the only change to a
     * node's faces that adds any */
    uint8_t *uni;
    uint8_t *flat_skip; /* per node, in the flat sweeps: fails the plane test (flat_sweep) */
    vp_cand_queue H;
    size_t stale_est; /* queue entries made stale since the last purge, about (queue_purge) */
    /* per tissue id 0..max_id: faces with it on a side, and this pass's target (<= 0: none) */
    int max_id;
    int64_t *count;
    const int32_t *target;
    int open; /* tissues with a target still above it */
    /* face grid: cell hash -> list of the live faces whose boxes meet the cell */
    double lo[3], h, ih, elen; /* ih: 1 / h */
    clist *cell; /* open addressing, at most half full (grid_grow) */
    size_t ccap, cells_used;
    const struct block_lim *lim; /* NULL: the whole mesh */
    int32_t *pool;               /* the node lists' shared storage */
    moved_face *mv;              /* do_collapse's scratch */
    size_t mv_cap;
    int32_t np0, alive, next_rebuild;
    int flat;
} dctx;

/* A block of the mesh decimated on its own, beside the others (decimate_blocks): its first n_halo
 * faces are halo (not counted, never changed), lock marks the nodes that must neither move nor go,
 * a node that moves must stay strictly between z0 and z1, and no collapse costs more than tau. */
typedef struct block_lim {
    int32_t n_halo;
    const uint8_t *lock;
    double z0, z1, tau;
    const int *idle; /* threads of the slabs' loop with no slab left (NULL: none can help) */
} block_lim;

/* fmin/fmax are library calls (NaN rules) and were 7 % of the time in the box tests below */
static inline double mn(double a, double b) { return a < b ? a : b; }
static inline double mx(double a, double b) { return a > b ? a : b; }
static inline int has_node(const int32_t *t, int32_t n) { return t[0] == n || t[1] == n || t[2] == n; }
static inline int has_tissue(const uint16_t *s, int T) { return s[0] == T || s[1] == T; }
static inline const int32_t *tri(const dctx *D, int32_t f) { return D->m->t + 3 * (size_t)f; }
static inline double *pos(const dctx *D, int32_t n) { return D->m->P + 3 * (size_t)n; }

/* A negative cap marks a list in the shared pool of the node lists (one allocation instead of one
 * per node: 8 M mallocs were a fifth of the flat stage); it moves to its own block when it grows. */
static int fl_add(flist *l, int32_t f)
{
    if (l->n == l->cap || l->n == -l->cap) {
        int32_t cap = l->cap ? 2 * abs(l->cap) : 8;
        int32_t *n = l->cap < 0 ? malloc(sizeof(int32_t) * (size_t)cap) : realloc(l->f, sizeof(int32_t) * (size_t)cap);
        if (!n) return -1;
        if (l->cap < 0) memcpy(n, l->f, sizeof(int32_t) * (size_t)l->n);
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

/* ---- quadrics (q: a11 a12 a13 a14 a22 a23 a24 a33 a34 a44 of the symmetric 4x4 form) ---- */

static void quadric_add_outer(double *q, const double p[4], double w)
{
    int i = 0;
    for (int r = 0; r < 4; r++)
        for (int s = r; s < 4; s++) q[i++] += w * p[r] * p[s];
}

static void face_plane_quadric(const double *a, const double *b, const double *c, double *q)
{
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(l > 0)) return;
    for (int k = 0; k < 3; k++) n[k] /= l;
    double p[4] = {n[0], n[1], n[2], -(n[0] * a[0] + n[1] * a[1] + n[2] * a[2])};
    quadric_add_outer(q, p, 0.5 * l); /* area weighted */
}

/* Squared distance to the line through a and b, weighted by |ab|^2 (the scale of a face's area
 * weight): the sum of two plane quadrics through the line, orthogonal to each other. */
static void edge_line_quadric(const double *a, const double *b, double *q)
{
    double d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(l > 0)) return;
    for (int k = 0; k < 3; k++) d[k] /= l;
    int ax = fabs(d[0]) < fabs(d[1]) ? (fabs(d[0]) < fabs(d[2]) ? 0 : 2) : (fabs(d[1]) < fabs(d[2]) ? 1 : 2);
    double e[3] = {0, 0, 0}, n1[3], n2[3];
    e[ax] = 1;
    n1[0] = d[1] * e[2] - d[2] * e[1], n1[1] = d[2] * e[0] - d[0] * e[2], n1[2] = d[0] * e[1] - d[1] * e[0];
    double l1 = sqrt(n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2]);
    for (int k = 0; k < 3; k++) n1[k] /= l1;
    n2[0] = d[1] * n1[2] - d[2] * n1[1], n2[1] = d[2] * n1[0] - d[0] * n1[2], n2[2] = d[0] * n1[1] - d[1] * n1[0];
    double p1[4] = {n1[0], n1[1], n1[2], -(n1[0] * a[0] + n1[1] * a[1] + n1[2] * a[2])};
    double p2[4] = {n2[0], n2[1], n2[2], -(n2[0] * a[0] + n2[1] * a[1] + n2[2] * a[2])};
    quadric_add_outer(q, p1, l * l);
    quadric_add_outer(q, p2, l * l);
}

static double quad_eval(const double *q, const double *x)
{
    return q[0] * x[0] * x[0] + 2 * q[1] * x[0] * x[1] + 2 * q[2] * x[0] * x[2] + 2 * q[3] * x[0] + q[4] * x[1] * x[1] +
           2 * q[5] * x[1] * x[2] + 2 * q[6] * x[1] + q[7] * x[2] * x[2] + 2 * q[8] * x[2] + q[9];
}

/* Placement on the segment pu-pv (a junction edge: the point stays on the curve). */
static void best_on_segment(const double *q, const double *pu, const double *pv, double *x, double *cost)
{
    double d[3] = {pv[0] - pu[0], pv[1] - pu[1], pv[2] - pu[2]};
    double Ad[3] = {q[0] * d[0] + q[1] * d[1] + q[2] * d[2], q[1] * d[0] + q[4] * d[1] + q[5] * d[2],
                    q[2] * d[0] + q[5] * d[1] + q[7] * d[2]};
    double dAd = d[0] * Ad[0] + d[1] * Ad[1] + d[2] * Ad[2];
    double ts[4] = {0, 1, 0.5, 0.5};
    if (dAd > 0) {
        double t = -(Ad[0] * pu[0] + Ad[1] * pu[1] + Ad[2] * pu[2] + q[3] * d[0] + q[6] * d[1] + q[8] * d[2]) / dAd;
        ts[3] = t < 0 ? 0 : t > 1 ? 1 : t;
    }
    double best = INFINITY;
    for (int i = 0; i < 4; i++) {
        double y[3] = {pu[0] + ts[i] * d[0], pu[1] + ts[i] * d[1], pu[2] + ts[i] * d[2]};
        double c = quad_eval(q, y);
        if (c < best) best = c, memcpy(x, y, sizeof y);
    }
    *cost = best < 0 ? 0 : best;
}

/* Free placement: the quadric's optimum when it is well posed and near the edge, else the best of
 * the midpoint and the ends. */
static void best_free(const double *q, const double *pu, const double *pv, double *x, double *cost)
{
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

/* ---- junctions ---- */

#define EDGE_MAX 16

/* Faces on edge (u, v), into out (up to cap); returns the count. */
static int edge_faces(const dctx *D, int32_t u, int32_t v, int32_t *out, int cap)
{
    int k = 0;
    const flist *l = &D->vf[u];
    for (int32_t i = 0; i < l->n; i++)
        if (has_node(tri(D, l->f[i]), v)) {
            if (k < cap) out[k] = l->f[i];
            k++;
        }
    return k;
}

static int runs(const int32_t *t, int32_t a, int32_t b)
{
    return (t[0] == a && t[1] == b) || (t[1] == a && t[2] == b) || (t[2] == a && t[0] == b);
}

/* The header's rule (as vp_mmesh_edges): a regular edge has exactly two faces, with the same
 * ordered side pair, running it opposite ways. */
static int is_junction(const dctx *D, int32_t u, int32_t v)
{
    int32_t e[3];
    if (edge_faces(D, u, v, e, 3) != 2) return 1;
    const uint16_t *a = D->side + 2 * (size_t)e[0], *b = D->side + 2 * (size_t)e[1];
    return a[0] != b[0] || a[1] != b[1] || runs(tri(D, e[0]), u, v) == runs(tri(D, e[1]), u, v);
}

/* Node set around n (excluding n) over the faces with tissue T on a side (T's own surface), or
 * over all its faces when T < 0, into out; returns the count (max cap). */
static int ring_tissue(const dctx *D, int32_t n, int T, int32_t *out, int cap)
{
    int k = 0;
    const flist *l = &D->vf[n];
    for (int32_t i = 0; i < l->n; i++) {
        if (T >= 0 && !has_tissue(D->side + 2 * (size_t)l->f[i], T)) continue;
        const int32_t *t = tri(D, l->f[i]);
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

static int ring(const dctx *D, int32_t n, int32_t *out, int cap) { return ring_tissue(D, n, -1, out, cap); }

/* The node after n in face t (n one of its nodes). */
static inline int32_t follows(const int32_t *t, int32_t n) { return t[0] == n ? t[1] : t[1] == n ? t[2] : t[0]; }

/* The same node set, in another order, without the search for repeats when n is regular: each edge
 * at n then has two faces running it opposite ways, so each neighbour follows n in exactly one face
 * (topology_ok's rings, whose order does not matter; they were a seventh of the flat stage). */
static int ring_set(const dctx *D, int32_t n, int32_t *out, int cap)
{
    if (D->kind[n] != VP_MM_REGULAR) return ring(D, n, out, cap);
    const flist *l = &D->vf[n];
    if (l->n > cap) return cap;
    for (int32_t i = 0; i < l->n; i++) out[i] = follows(tri(D, l->f[i]), n);
    return l->n;
}

#define RING_MAX 256

/* How (a, b) may collapse under the junction rule; 0 when never. A regular node goes into its
 * neighbour (any kind) at that neighbour's place when the neighbour is on a junction; two curve
 * nodes of a junction edge meet on that edge; a curve node goes into a corner at the corner. */
static int plan(const dctx *D, int32_t a, int32_t b, int32_t *keep, int32_t *gone, double *x, double *cost)
{
    int ka = D->kind[a], kb = D->kind[b];
    double q[10];
    for (int i = 0; i < 10; i++) q[i] = D->Q[10 * (size_t)a + i] + D->Q[10 * (size_t)b + i];
    if (ka == VP_MM_REGULAR && kb == VP_MM_REGULAR) {
        *keep = a, *gone = b;
        best_free(q, pos(D, a), pos(D, b), x, cost);
        return 1;
    }
    if (ka != VP_MM_REGULAR && kb != VP_MM_REGULAR) {
        if ((ka == VP_MM_CORNER && kb == VP_MM_CORNER) || !is_junction(D, a, b)) return 0;
        if (ka == VP_MM_CURVE && kb == VP_MM_CURVE) {
            *keep = a, *gone = b;
            best_on_segment(q, pos(D, a), pos(D, b), x, cost);
            return 1;
        }
    }
    /* one end stays where it is: the junction node (regular + junction), or the corner */
    int a_stays = kb == VP_MM_REGULAR || (ka == VP_MM_CORNER);
    *keep = a_stays ? a : b, *gone = a_stays ? b : a;
    memcpy(x, pos(D, *keep), sizeof(double) * 3);
    double c = quad_eval(q, x);
    *cost = c < 0 ? 0 : c;
    return 1;
}

/* Collapse points are rounded to float32, what STL keeps, so that the tests below see the geometry
 * that is written (a double-only clearance of 1e-9 mm crossed once written, in the chain). */
static void to_float(double *x)
{
    for (int k = 0; k < 3; k++) x[k] = (double)(float)x[k];
}

/* The side pair of every face of u and of v when they all have the same one, else NULL. */
static const uint16_t *one_pair(const dctx *D, int32_t u, int32_t v)
{
    const uint16_t *su = D->side + 2 * (size_t)D->vf[u].f[0], *sv = D->side + 2 * (size_t)D->vf[v].f[0];
    return D->uni[u] && D->uni[v] && su[0] == sv[0] && su[1] == sv[1] ? su : NULL;
}

/* Removing faces e[0..ne) of node n is allowed by the targets: every tissue on their sides is
 * untargeted or above target, and at least one of them is targeted. (One face tells when all of
 * n's faces have one side pair.) */
static int targets_allow(const dctx *D, const int32_t *e, int ne, int32_t n)
{
    int any = 0;
    if (D->uni[n]) ne = 1;
    for (int i = 0; i < ne; i++)
        for (int s = 0; s < 2; s++) {
            int T = D->side[2 * (size_t)e[i] + s];
            if (T > D->max_id || D->target[T] <= 0) continue;
            if (D->count[T] <= D->target[T]) return 0;
            any = 1;
        }
    return any;
}

/* An edge the targets refuse now is refused for the rest of the pass (the counts only fall, and a
 * change of its faces pushes it again), so it does not go into the heap: in the later passes most
 * of the live candidates popped were such. */
static int push_edge(dctx *D, int32_t u, int32_t v)
{
    vp_cand c;
    double x[3];
    int32_t k, g, e[EDGE_MAX];
    int ne = edge_faces(D, u, v, e, EDGE_MAX);
    if (ne < 2 || ne > EDGE_MAX || !targets_allow(D, e, ne, u)) return 0;
    if (!plan(D, u, v, &k, &g, x, &c.cost)) return 0;
    c.u = u, c.v = v, c.su = D->stamp[u], c.sv = D->stamp[v];
    const double *a = pos(D, u), *b = pos(D, v);
    c.len2 = (float)((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
    c.pad = 0;
    return vp_cq_push(&D->H, &c);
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

/* The slot where the search for key starts (the cell's own slot, mostly: the table is at most half full). */
static inline size_t cell_slot_first(size_t cap, uint64_t key) { return (key * 0x9e3779b97f4a7c15ull) >> 17 & (cap - 1); }

static size_t cell_slot(const clist *cell, size_t cap, uint64_t key)
{
    size_t i = cell_slot_first(cap, key);
    while (cell[i].key != UINT64_MAX && cell[i].key != key) i = (i + 1) & (cap - 1);
    return i;
}

/* The cell of key, made when missing if create is set (then D is changed: never in a query). */
static clist *cell_get(const dctx *D, uint64_t key, int create)
{
    clist *l = &D->cell[cell_slot(D->cell, D->ccap, key)];
    if (l->key == UINT64_MAX) {
        if (!create) return NULL;
        l->key = key;
    }
    return l;
}

static clist *cells_new(size_t cap)
{
    clist *c = calloc(cap, sizeof(clist));
    for (size_t i = 0; c && i < cap; i++) c[i].key = UINT64_MAX;
    return c;
}

/* Doubles the cell table. It starts small: sized for the worst case (4 slots per face), the table of
 * a 1 mm slab was about 100 MB, mostly empty, and each lookup a cache and TLB miss. */
static int grid_grow(dctx *D)
{
    size_t cap = 2 * D->ccap;
    clist *c = cells_new(cap);
    if (!c) return -1;
    for (size_t i = 0; i < D->ccap; i++)
        if (D->cell[i].key != UINT64_MAX) c[cell_slot(c, cap, D->cell[i].key)] = D->cell[i];
    free(D->cell);
    D->cell = c, D->ccap = cap;
    return 0;
}

/* The cell along axis a of coordinate x: floor((x - lo) / h) with the reciprocal of h and the floor
 * in integers (a library call before; the coordinates are finite, the cells far within int64). Any
 * rounding of the product will do, the same for every face and query. */
static inline int64_t cell_of(const dctx *D, double x, int a)
{
    double t = (x - D->lo[a]) * D->ih;
    int64_t i = (int64_t)t;
    return i - (t < (double)i);
}

/* The box d (min x, y, z, max x, y, z) rounded outwards to float. */
static void box_to_float(const double *d, float *b)
{
    for (int a = 0; a < 3; a++) b[a] = vp_float_down(d[a]), b[3 + a] = vp_float_up(d[3 + a]);
}

/* Face f's box rounded outwards to float (b: min x, y, z, max x, y, z) and the cells it covers:
 * the cells follow the float box, so that a point of it lies in one of them (cell_hits). */
static void face_cells(const dctx *D, int32_t f, float b[6], int64_t c0[3], int64_t c1[3])
{
    const int32_t *t = tri(D, f);
    const double *V[3] = {pos(D, t[0]), pos(D, t[1]), pos(D, t[2])};
    double d[6];
    for (int a = 0; a < 3; a++) d[a] = mn(V[0][a], mn(V[1][a], V[2][a])), d[3 + a] = mx(V[0][a], mx(V[1][a], V[2][a]));
    box_to_float(d, b);
    for (int a = 0; a < 3; a++) c0[a] = cell_of(D, b[a], a), c1[a] = cell_of(D, b[3 + a], a);
}

/* Entry i of l replaced by the last one. */
static void cl_take(clist *l, int32_t i)
{
    int32_t last = --l->n, *lf = cl_face(l);
    for (int a = 0; a < 6; a++) l->b[(size_t)a * (size_t)l->cap + (size_t)i] = l->b[(size_t)a * (size_t)l->cap + (size_t)last];
    lf[i] = lf[last];
}

static int cl_grow(clist *l)
{
    int32_t cap = l->cap ? 2 * l->cap : 8;
    float *b = malloc(sizeof(float) * 7 * (size_t)cap);
    if (!b) return -1;
    for (int a = 0; a < 7 && l->b; a++) memcpy(b + (size_t)a * (size_t)cap, l->b + (size_t)a * (size_t)l->cap, sizeof(float) * (size_t)l->n);
    free(l->b);
    l->b = b, l->cap = cap;
    return 0;
}

/* Puts face f (box b, cells c0..c1) into its cells. */
static int grid_put(dctx *D, int32_t f, const float b[6], const int64_t c0[3], const int64_t c1[3])
{
    const int32_t entry = c0[0] == c1[0] && c0[1] == c1[1] && c0[2] == c1[2] ? f : ~f;
    for (int64_t z = c0[2]; z <= c1[2]; z++)
        for (int64_t y = c0[1]; y <= c1[1]; y++)
            for (int64_t x = c0[0]; x <= c1[0]; x++) {
                if (2 * (D->cells_used + 1) > D->ccap && grid_grow(D)) return -1;
                clist *l = cell_get(D, cell_key(x, y, z), 1);
                if (!l->cap) D->cells_used++;
                /* f is in no cell now (added once, or taken out by grid_edit before it changed), and
                 * no dead face is in any: its faces leave the grid when a collapse kills them */
                if (l->n == l->cap && cl_grow(l)) return -1;
                int32_t at = l->n++;
                cl_face(l)[at] = entry;
                for (int a = 0; a < 6; a++) l->b[(size_t)a * (size_t)l->cap + (size_t)at] = b[a];
            }
    return 0;
}

static int grid_add(dctx *D, int32_t f)
{
    int64_t c0[3], c1[3];
    float b[6];
    face_cells(D, f, b, c0, c1);
    return grid_put(D, f, b, c0, c1);
}

/* Face f's entries in the cells c0..c1 (those of its box when it entered them): taken out when b is
 * NULL, so that the cell lists hold no stale or dead faces for the crossing queries to scan, else given
 * the box b in place (a face that a collapse changed within the same cells, so its entry stays). */
static void grid_edit(dctx *D, int32_t f, const int64_t c0[3], const int64_t c1[3], const float *b)
{
    const int32_t entry = c0[0] == c1[0] && c0[1] == c1[1] && c0[2] == c1[2] ? f : ~f;
    for (int64_t z = c0[2]; z <= c1[2]; z++)
        for (int64_t y = c0[1]; y <= c1[1]; y++)
            for (int64_t x = c0[0]; x <= c1[0]; x++) {
                clist *l = cell_get(D, cell_key(x, y, z), 0);
                const int32_t *lf = l && l->b ? cl_face(l) : NULL;
                for (int32_t i = 0; lf && i < l->n; i++)
                    if (lf[i] == entry) {
                        if (!b) cl_take(l, i);
                        else
                            for (int a = 0; a < 6; a++) l->b[(size_t)a * (size_t)l->cap + (size_t)i] = b[a];
                        break;
                    }
            }
}

/* Re-buckets the live faces with cell size h (faces grow as the mesh coarsens). */
static int grid_rebuild(dctx *D, double h)
{
    for (size_t i = 0; i < D->ccap; i++)
        free(D->cell[i].b), D->cell[i] = (clist){UINT64_MAX, NULL, 0, 0};
    D->cells_used = 0;
    D->h = h, D->ih = 1 / h;
    for (int32_t f = 0; f < D->m->nt; f++)
        if (!D->dead_f[f] && grid_add(D, f)) return -1;
    return 0;
}

/* W may cross, lie in or come within the clearance of the plane n.x = d (ln: |n|): not all of its
 * nodes strictly on one side, farther than the clearance. */
static int may_touch_plane(const double *n, double d, double ln, const double *const W[3])
{
    double e = 1e-12 * (fabs(d) + ln * (fabs(W[0][0]) + fabs(W[0][1]) + fabs(W[0][2]) + 1)) + VP_CLEAR_GAP_MM * ln;
    int p = 0, ng = 0;
    for (int k = 0; k < 3; k++) {
        double s = n[0] * W[k][0] + n[1] * W[k][1] + n[2] * W[k][2] - d;
        p += s > e, ng += s < -e;
    }
    return p < 3 && ng < 3; /* not all on one side: crossing, coplanar (an overlap) or near */
}

enum { QUERY_MOVED = 96, QUERY_MOVED_PAD = QUERY_MOVED + 4, QUERY_CELLS = 128, QUERY_HITS = 512 };

/* Does box wb meet moved face k's float box (fs)? */
static inline int boxes_meet(const float *wb, const float (*fs)[QUERY_MOVED_PAD], int k)
{
    return !(wb[0] > fs[3][k] || wb[1] > fs[4][k] || wb[2] > fs[5][k] || wb[3] < fs[0][k] || wb[4] < fs[1][k] ||
             wb[5] < fs[2][k]);
}

/* A crossing query of the face grid: does a moved face of a collapse's new star cross or come near
 * (vp_tris_near) a live face not on u or v, or fold a tissue's surface across its link edge
 * (across_folds)? It goes in three steps, so that collapse_ok's other tests run while its cells
 * load: query_begin (the moved faces and the cells under them, whose slots in the cell table it
 * prefetches), query_lists (the cells' lists, the first line of whose entries it prefetches) and
 * query_cross. The moved faces: their boxes grown by the clearance (fs), normals as vp_tris_near_n
 * takes them (pn), the planes' offsets pn.x (pd) and the normals' lengths (pl), their nodes (fa),
 * their ids (ff) and their index in the star (idx). */
typedef struct {
    double pn[QUERY_MOVED][3], pd[QUERY_MOVED], pl[QUERY_MOVED];
    /* the boxes rounded outwards to float, by coordinate (fs[a][k]: coordinate a of face k's), and
     * past the last face boxes that meet nothing: the faces' boxes are tested against them four at a
     * time, and the query's cells are those under them */
    float fs[6][QUERY_MOVED_PAD];
    float qb[6]; /* the box of them all, rounded outwards to float */
    int32_t fa[QUERY_MOVED][3], ff[QUERY_MOVED]; /* nodes (v as u) and face ids */
    int idx[QUERY_MOVED], nm;
    /* the cells under the moved faces, each once (full: they outnumber the list, and query_cross
     * walks them again in batches) */
    uint64_t keys[QUERY_CELLS];
    int64_t cc[QUERY_CELLS][3];
    const clist *cl[QUERY_CELLS];
    int nk, full;
} query;

/* A face of the cells that a query tests: its id, its box, the first moved face whose box meets that
 * one (k0) and which of the first 64 moved faces' boxes meet it (bit k of meets). */
typedef struct {
    int32_t g;
    int k0;
    uint64_t meets;
    float wb[6];
} query_hit;

/* Which of the first 64 moved faces have boxes meeting wb (bit k), without a branch per face: the
 * same query run again took half as long, also when the cells' entries, faces and nodes had all
 * been read just before it, so what it learnt was its branches (the search loop's exits, as here
 * before, and the filters' outcomes). Four faces at a time (GCC's vector extension), against the
 * float boxes: rounded outwards, they meet at least every face the double ones would, and the
 * faces that only they meet are tested in full like any other and pass. */
typedef float vp_v4f __attribute__((vector_size(16)));
typedef int32_t vp_v4i __attribute__((vector_size(16)));
static uint64_t boxes_meeting(const query *q, const float *wb)
{
    int k1 = q->nm < 64 ? q->nm : 64;
    uint64_t m = 0;
    const vp_v4i bit = {1, 2, 4, 8};
    for (int k = 0; k < k1; k += 4) {
        vp_v4f b[6];
        for (int a = 0; a < 6; a++) memcpy(&b[a], &q->fs[a][k], sizeof b[a]);
        vp_v4i r = (wb[0] <= b[3]) & (wb[1] <= b[4]) & (wb[2] <= b[5]) & (wb[3] >= b[0]) & (wb[4] >= b[1]) &
                   (wb[5] >= b[2]);
        r &= bit;
        m |= (uint64_t)(uint32_t)(r[0] | r[1] | r[2] | r[3]) << k;
    }
    return m; /* (the boxes past the last face meet nothing) */
}

/* The faces of cell l (at cell coordinates c) that a query tests, appended to hit (room for 64 more):
 * the cell's boxes are first tested against the query box qb (which passes at least every face the
 * double test would), 64 at a time, then against the moved faces' own boxes, before anything of the
 * face is read (the same box in every cell, so the same answer). Each face once per query, without a
 * per-face stamp (whose read was a cache miss per face): in the cell of the low corner of its box's
 * overlap with the first moved face's box it meets. That corner lies in both boxes, hence in a cell
 * of the face (face_cells) and in one the query visits, and it is the same point in every cell. The
 * faces' triangles are prefetched for the next step. Returns the new count; from is where to start in
 * the cell, *next where to go on (l->n when done). */
static int cell_hits(const dctx *D, const query *q, const clist *l, const int64_t c[3], int32_t from, int32_t *next,
                     query_hit *hit, int nh)
{
    const size_t cap = (size_t)l->cap;
    const float *x0 = l->b, *y0 = l->b + cap, *z0 = l->b + 2 * cap, *x1 = l->b + 3 * cap, *y1 = l->b + 4 * cap,
                *z1 = l->b + 5 * cap, *qb = q->qb;
    const int32_t *lf = cl_face(l);
    int32_t n = l->n - from < 64 ? l->n - from : 64;
    uint8_t in[64];
    for (int32_t i = 0; i < n; i++) {
        int32_t j = from + i;
        in[i] = (x0[j] <= qb[3]) & (y0[j] <= qb[4]) & (z0[j] <= qb[5]) & (x1[j] >= qb[0]) & (y1[j] >= qb[1]) &
                (z1[j] >= qb[2]);
    }
    int32_t sel[64], ns = 0; /* the entries that pass, gathered without a branch on each */
    for (int32_t i = 0; i < n; i++) sel[ns] = from + i, ns += in[i];
    for (int32_t i = 0; i < ns; i++) {
        int32_t j = sel[i];
        const float wb[6] = {x0[j], y0[j], z0[j], x1[j], y1[j], z1[j]};
        uint64_t m = boxes_meeting(q, wb);
        int k0 = 64; /* past the first 64 (a star of more moved faces): one by one */
        if (m) k0 = __builtin_ctzll(m);
        else
            while (k0 < q->nm && !boxes_meet(wb, (const float(*)[QUERY_MOVED_PAD])q->fs, k0)) k0++;
        if (k0 >= q->nm) continue;
        int at = 1; /* (a face in one cell only: in this one) */
        for (int a = 0; a < 3 && lf[j] < 0; a++)
            at &= cell_of(D, wb[a] > q->fs[a][k0] ? wb[a] : q->fs[a][k0], a) == c[a];
        query_hit *h = &hit[nh]; /* written, and kept when at */
        h->g = cl_entry_face(lf[j]), h->k0 = k0, h->meets = m; /* (the grid holds no dead face: grid_add) */
        memcpy(h->wb, wb, sizeof wb);
        __builtin_prefetch(tri(D, h->g));
        nh += at;
    }
    *next = from + n;
    return nh;
}

/* Do faces f and g (sides sf, sg; unit normals nf, ng) fold a tissue's surface onto itself, the
 * dihedral angle of a tissue on both under 10 deg? Gmsh rejects such nearly overlapping facets, and
 * the crossing test does not see them (the two faces only touch). */
static int folds(const uint16_t *sf, const double *nf, const uint16_t *sg, const double *ng)
{
    for (int s = 0; s < 2; s++) {
        int T = sf[s];
        if (T == 0 || !has_tissue(sg, T)) continue;
        double o = (s == 0) == (sg[0] == T) ? 1 : -1; /* T's own orientation of both */
        if (o * (nf[0] * ng[0] + nf[1] * ng[1] + nf[2] * ng[2]) < -0.985) return 1;
    }
    return 0;
}

/* Does face g (normal nw, not unit), across the link edge of the query's moved face k, fold a
 * tissue's surface onto that face (folds)? Both normals are made unit as collapse_ok makes the
 * star's (a zero normal is left as it is). */
static int across_folds(const dctx *D, const query *q, int k, int32_t g, const double *nw)
{
    double un[3], ng[3], l = sqrt(nw[0] * nw[0] + nw[1] * nw[1] + nw[2] * nw[2]);
    for (int a = 0; a < 3; a++) {
        un[a] = q->pl[k] > 0 ? q->pn[k][a] / q->pl[k] : q->pn[k][a];
        ng[a] = l > 0 ? nw[a] / l : nw[a];
    }
    return folds(D->side + 2 * (size_t)q->ff[k], un, D->side + 2 * (size_t)g, ng);
}

/* Do faces hit[0..nh) cross or come near one of the query's moved faces S (vp_tris_near)? Those
 * on u or v are left out (the star's own), and the nodes of the others are prefetched before any
 * is tested (a loop that tested each face as it came loaded them one after the other). */
static int hits_cross(const dctx *D, const query *q, const double *const (*S)[3], query_hit *hit, int nh, int32_t u,
                      int32_t v)
{
    int nk = 0;
    for (int i = 0; i < nh; i++) { /* (kept without a branch on the outcome) */
        const int32_t *tg = tri(D, hit[i].g);
        for (int k = 0; k < 3; k++) __builtin_prefetch(pos(D, tg[k]));
        hit[nk] = hit[i];
        nk += !((tg[0] == u) | (tg[1] == u) | (tg[2] == u) | (tg[0] == v) | (tg[1] == v) | (tg[2] == v));
    }
    for (int i = 0; i < nk; i++) {
        const query_hit *h = &hit[i];
        const int32_t *tg = tri(D, h->g);
        const double *W[3] = {pos(D, tg[0]), pos(D, tg[1]), pos(D, tg[2])};
        double nw[3];
        int have_nw = 0;
        uint64_t m = h->meets;
        for (int k = h->k0; k < q->nm; k++) {
            if (k < 64) { /* the moved faces whose boxes meet the face's, from the bits */
                if (!m) { /* none left among the first 64: on to the others, one by one */
                    k = 63;
                    continue;
                }
                k = __builtin_ctzll(m), m &= m - 1;
            } else if (k > h->k0 && !boxes_meet(h->wb, (const float(*)[QUERY_MOVED_PAD])q->fs, k))
                continue;
            /* a crossing, a coplanar overlap or a near contact needs W not wholly on one side of the
             * new face's plane, beyond the clearance; a node of both lies in that plane, so the plane
             * test passes then and is left out */
            const int32_t *a = q->fa[k];
            int s0 = has_node(tg, a[0]), s1 = has_node(tg, a[1]), s2 = has_node(tg, a[2]);
            if (!(s0 | s1 | s2) && !may_touch_plane(q->pn[k], q->pd[k], q->pl[k], W)) continue;
            if (!have_nw) normal_of(W[0], W[1], W[2], nw), have_nw = 1;
            /* the face across the moved face's link edge (its two nodes other than u; the face has no
             * u): the fold test, here where the face is loaded already */
            if (s0 + s1 + s2 == 2 && across_folds(D, q, k, h->g, nw)) return 1;
            /* the shared nodes by number, without the search by coordinates: a collapse point on
             * another node then counts as the contact it is (distance 0) rather than as a shared node */
            int ia = s0 ? 0 : s1 ? 1 : 2, ib = tg[0] == a[ia] ? 0 : tg[1] == a[ia] ? 1 : 2;
            if (vp_tris_near_shared(S[q->idx[k]], W, q->pn[k], nw, s0 + s1 + s2, ia, ib, VP_CLEAR_GAP_MM, VP_CLEAR_SIN))
                return 1;
        }
    }
    return 0;
}

/* Do the faces of cells keys[0..nk) (at cell coordinates cc; their lists cl, or NULL to look them
 * up) cross or come near a moved face of the query? The work goes in stages over all the cells at
 * once, so that the loads of each stage (the faces, then their nodes) are under way together. */
static int cells_cross(const dctx *D, const query *q, const uint64_t *keys, const int64_t (*cc)[3],
                       const clist *const *cl, int nk, const double *const (*S)[3], int32_t u, int32_t v)
{
    const clist *own[QUERY_CELLS];
    if (!cl) {
        for (int i = 0; i < nk; i++) own[i] = cell_get(D, keys[i], 0);
        cl = own;
    }
    query_hit hit[QUERY_HITS + 64];
    int nh = 0;
    for (int i = 0; i < nk; i++)
        for (int32_t from = 0; cl[i] && from < cl[i]->n;) {
            nh = cell_hits(D, q, cl[i], cc[i], from, &from, hit, nh);
            if (nh > QUERY_HITS) {
                if (hits_cross(D, q, S, hit, nh, u, v)) return 1;
                nh = 0;
            }
        }
    return hits_cross(D, q, S, hit, nh, u, v);
}

/* Calls f(D, q, x, y, z, arg) for the cells under each moved face's own box (a cell under several
 * comes once for each; cell_list_add keeps one): the joint box of a star covers about three times
 * as many, mostly empty or holding faces far from every moved face, and a face whose box meets a
 * moved face's box is in one of them. Stops when f returns non-zero, and returns that. */
typedef int (*cell_fn)(const dctx *D, query *q, int64_t x, int64_t y, int64_t z, void *arg);
static int query_cells(const dctx *D, query *q, cell_fn f, void *arg)
{
    for (int k = 0; k < q->nm; k++) {
        int64_t c0[3], c1[3];
        for (int a = 0; a < 3; a++) c0[a] = cell_of(D, q->fs[a][k], a), c1[a] = cell_of(D, q->fs[3 + a][k], a);
        for (int64_t z = c0[2]; z <= c1[2]; z++)
            for (int64_t y = c0[1]; y <= c1[1]; y++)
                for (int64_t x = c0[0]; x <= c1[0]; x++) {
                    int r = f(D, q, x, y, z, arg);
                    if (r) return r;
                }
    }
    return 0;
}

/* Cell (x, y, z) into q's list unless there; 1 when the list is full. */
static int cell_list_add(query *q, int64_t x, int64_t y, int64_t z)
{
    uint64_t key = cell_key(x, y, z);
    for (int i = 0; i < q->nk; i++)
        if (q->keys[i] == key) return 0;
    if (q->nk == QUERY_CELLS) return 1;
    q->keys[q->nk] = key, q->cc[q->nk][0] = x, q->cc[q->nk][1] = y, q->cc[q->nk][2] = z;
    q->nk++;
    return 0;
}

static int cell_collect(const dctx *D, query *q, int64_t x, int64_t y, int64_t z, void *arg)
{
    (void)D, (void)arg;
    return cell_list_add(q, x, y, z);
}

/* The query of the new star S[0..ns) (nodes sa, v as u; normals sn of lengths sl; moved marks the
 * faces that move) and its cells; prefetches their slots in the cell table. */
static void query_begin(const dctx *D, query *q, const double *const (*S)[3], const int32_t *sf, const int32_t (*sa)[3],
                        const double (*sn)[3], const double *sl, const uint8_t *moved, int ns)
{
    double qd[6] = {INFINITY, INFINITY, INFINITY, -INFINITY, -INFINITY, -INFINITY};
    int nm = 0;
    for (int i = 0; i < ns && i < QUERY_MOVED; i++) {
        if (!moved[i]) continue;
        const double *const *V = S[i];
        for (int a = 0; a < 3; a++) { /* boxes grown by the clearance */
            double lo = mn(V[0][a], mn(V[1][a], V[2][a])) - VP_CLEAR_GAP_MM;
            double hi = mx(V[0][a], mx(V[1][a], V[2][a])) + VP_CLEAR_GAP_MM;
            qd[a] = mn(qd[a], lo), qd[3 + a] = mx(qd[3 + a], hi);
            q->fs[a][nm] = vp_float_down(lo), q->fs[3 + a][nm] = vp_float_up(hi);
        }
        memcpy(q->pn[nm], sn[i], sizeof q->pn[nm]);
        q->pd[nm] = q->pn[nm][0] * V[0][0] + q->pn[nm][1] * V[0][1] + q->pn[nm][2] * V[0][2];
        q->pl[nm] = sl[i];
        memcpy(q->fa[nm], sa[i], sizeof q->fa[nm]);
        q->ff[nm] = sf[i];
        q->idx[nm++] = i;
    }
    q->nm = nm, q->nk = 0;
    for (int k = nm; k < nm + 4 && k < QUERY_MOVED_PAD; k++) /* boxes that meet none */
        for (int a = 0; a < 3; a++) q->fs[a][k] = INFINITY, q->fs[3 + a][k] = -INFINITY;
    box_to_float(qd, q->qb);
    q->full = query_cells(D, q, cell_collect, NULL);
    for (int i = 0; i < q->nk && !q->full; i++) __builtin_prefetch(&D->cell[cell_slot_first(D->ccap, q->keys[i])]);
}

/* The lists of q's cells, their entries prefetched. */
static void query_lists(const dctx *D, query *q)
{
    for (int i = 0; i < q->nk && !q->full; i++) {
        q->cl[i] = cell_get(D, q->keys[i], 0);
        if (q->cl[i] && q->cl[i]->n) __builtin_prefetch(q->cl[i]->b);
    }
}

/* For a query with more cells than its list holds: each full list tested and emptied, so a cell may
 * come again, which changes no answer. */
typedef struct {
    const double *const (*S)[3];
    int32_t u, v;
} batch_arg;

static int cell_batch(const dctx *D, query *q, int64_t x, int64_t y, int64_t z, void *arg)
{
    const batch_arg *b = arg;
    if (!cell_list_add(q, x, y, z)) return 0;
    if (cells_cross(D, q, q->keys, (const int64_t(*)[3])q->cc, NULL, q->nk, b->S, b->u, b->v)) return 1;
    q->nk = 0;
    return cell_list_add(q, x, y, z);
}

static int query_cross(const dctx *D, query *q, const double *const (*S)[3], int32_t u, int32_t v)
{
    if (!q->nm) return 0;
    if (!q->full) return cells_cross(D, q, q->keys, (const int64_t(*)[3])q->cc, q->cl, q->nk, S, u, v);
    batch_arg b = {S, u, v};
    q->nk = 0;
    return query_cells(D, q, cell_batch, &b) ||
           cells_cross(D, q, q->keys, (const int64_t(*)[3])q->cc, NULL, q->nk, S, u, v);
}

#ifndef VP_DECIMATE_QFLOOR
#define VP_DECIMATE_QFLOOR 0.2
#endif

static int in_list(const int32_t *a, int n, int32_t x)
{
    for (int i = 0; i < n; i++)
        if (a[i] == x) return 1;
    return 0;
}

/* The link condition of tissue T's own surface for the edge (u, v) whose faces are e[0..ne):
 * exactly two of them are T's, their opposite nodes are the only common neighbours of u and v in
 * T's surface and keep more than three of T's faces, and T's part there is more than a tetrahedron.
 * ru, rv: u's and v's rings over all their faces when T is on every one of them (then T's rings
 * are those, in the same order), else NULL. */
static int tissue_link_ok(const dctx *D, int32_t u, int32_t v, const int32_t *e, int ne, int T, const int32_t *ru_all,
                          int nu_all, const int32_t *rv_all, int nv_all)
{
    int32_t opp[2];
    int k = 0;
    for (int i = 0; i < ne; i++) {
        if (!has_tissue(D->side + 2 * (size_t)e[i], T)) continue;
        if (k == 2) return 0;
        const int32_t *t = tri(D, e[i]);
        for (int j = 0; j < 3; j++)
            if (t[j] != u && t[j] != v) opp[k] = t[j];
        k++;
    }
    if (k != 2 || opp[0] == opp[1]) return 0;
    int32_t ru_t[RING_MAX], rv_t[RING_MAX];
    const int32_t *ru = ru_all, *rv = rv_all;
    int nu = nu_all, nv = nv_all;
    if (!ru) ru = ru_t, nu = ring_tissue(D, u, T, ru_t, RING_MAX), rv = rv_t, nv = ring_tissue(D, v, T, rv_t, RING_MAX);
    if (nu >= RING_MAX || nv >= RING_MAX || nu + nv - 4 < 3) return 0;
    /* T's common neighbours: with the whole rings (T on every face, so on all ne = k = 2 faces of the
     * edge) they are those of the whole complex, which topology_ok found to be the two opposite
     * nodes */
    int common = 0;
    for (int i = 0; i < nu && !ru_all; i++)
        if (in_list(rv, nv, ru[i])) {
            if (ru[i] != opp[0] && ru[i] != opp[1]) return 0;
            common++;
        }
    if (!ru_all && common != 2) return 0;
    for (int o = 0; o < 2; o++) {
        /* all its faces when they have one side pair: T is on one of them, the edge's face there (the
         * count's loads of the faces' sides were a third of topology_ok's time) */
        const flist *l = &D->vf[opp[o]];
        int32_t c = l->n;
        if (!D->uni[opp[o]]) {
            c = 0;
            for (int32_t i = 0; i < l->n; i++) c += has_tissue(D->side + 2 * (size_t)l->f[i], T);
        }
        if (c <= 3) return 0;
    }
    /* no component shrinks to a tetrahedron (u's new ring of three spanning one of T's faces): the
     * quadric places the last collapses of tiny, nearly flat components badly enough to turn them
     * inside out (random-label volumes did) */
    if (nu + nv - 4 == 3) {
        int32_t w[3], k3 = 0;
        for (int i = 0; i < nu; i++)
            if (ru[i] != v && k3 < 3) w[k3++] = ru[i];
        for (int i = 0; i < nv; i++)
            if (rv[i] != u && !in_list(ru, nu, rv[i]) && k3 < 3) w[k3++] = rv[i];
        const flist *l = &D->vf[w[0]];
        for (int32_t i = 0; k3 == 3 && i < l->n; i++) {
            const int32_t *t = tri(D, l->f[i]);
            if (has_tissue(D->side + 2 * (size_t)l->f[i], T) && has_node(t, w[1]) && has_node(t, w[2])) return 0;
        }
    }
    return 1;
}

/* The topological tests of collapsing v into u (faces e[0..ne) on the edge). */
static int topology_ok(const dctx *D, int32_t u, int32_t v, const int32_t *e, int ne)
{
    int32_t ru[RING_MAX], rv[RING_MAX];
    int nu = ring_set(D, u, ru, RING_MAX), nv = ring_set(D, v, rv, RING_MAX);
    if (nu >= RING_MAX || nv >= RING_MAX) return 0;
    /* link condition of the whole complex: every common neighbour is opposite the edge ... */
    for (int i = 0; i < nu; i++) {
        if (!in_list(rv, nv, ru[i])) continue;
        int opp = 0;
        for (int j = 0; j < ne && !opp; j++) opp = has_node(tri(D, e[j]), ru[i]);
        if (!opp) return 0;
    }
    /* ... and no face of v becomes a face of u already there (two faces on the same nodes) */
    const flist *lu = &D->vf[u], *lv = &D->vf[v];
    for (int32_t i = 0; i < lv->n; i++) {
        const int32_t *t = tri(D, lv->f[i]);
        if (has_node(t, u)) continue;
        int32_t a = t[0] == v ? t[1] : t[0], b = t[2] == v ? t[1] : t[2];
        for (int32_t j = 0; j < lu->n; j++) {
            const int32_t *s = tri(D, lu->f[j]);
            if (has_node(s, a) && has_node(s, b)) return 0;
        }
    }
    /* each tissue met by both ends keeps its own surface a 2-manifold; a tissue on every face of u
     * and v (both ends inside one sheet, the usual case) has the rings computed above as its own */
    const uint16_t *pu = one_pair(D, u, v);
    if (pu) {
        /* one side pair on all their faces: its tissues are on all of them (without the loads of
         * their sides below) */
        for (int k = 0; k < 2; k++)
            if (pu[k] != 0 && (k == 0 || pu[1] != pu[0]) && !tissue_link_ok(D, u, v, e, ne, pu[k], ru, nu, rv, nv))
                return 0;
        return 1;
    }
    int tis[64], on_u[64], nts = 0;
    for (int32_t i = 0; i < lu->n; i++)
        for (int s = 0; s < 2; s++) {
            int T = D->side[2 * (size_t)lu->f[i] + s], at = -1;
            if (s == 1 && T == D->side[2 * (size_t)lu->f[i]]) continue; /* counted once per face */
            for (int j = 0; j < nts && at < 0; j++) at = tis[j] == T ? j : -1;
            if (at < 0 && nts < 64) at = nts, tis[nts] = T, on_u[nts++] = 0;
            if (at >= 0) on_u[at]++;
        }
    for (int j = 0; j < nts; j++) {
        if (tis[j] == 0) continue; /* the outside is not a surface of its own */
        int32_t on_v = 0;
        for (int32_t i = 0; i < lv->n; i++) on_v += has_tissue(D->side + 2 * (size_t)lv->f[i], tis[j]);
        if (!on_v) continue;
        int all = on_u[j] == lu->n && on_v == lv->n;
        if (!tissue_link_ok(D, u, v, e, ne, tis[j], all ? ru : NULL, nu, all ? rv : NULL, nv)) return 0;
    }
    return 1;
}

/* Does the new star (ns faces: ids f, nodes a with v as u, unit normals un) fold a tissue's surface
 * across an edge of a moved face at u? The neighbours there are the star's faces on the same link
 * node. (Across the link edge they are the faces outside the star on both its nodes, which the
 * grid query meets and tests: across_folds. A face of the star there would be a duplicate, which
 * topology_ok refused.) The dihedral test is symmetric, so a pair of the star is tested once. one:
 * the side pair of every face of the star when they all have the same, else NULL (each its own). */
static int star_folds(const dctx *D, int32_t u, const int32_t *f, const int32_t (*a)[3], const double (*un)[3],
                      const uint8_t *moved, int ns, const uint16_t *one)
{
    for (int i = 0; i < ns; i++) {
        const uint16_t *si = one ? one : D->side + 2 * (size_t)f[i];
        for (int j = i + 1; j < ns; j++) {
            if (!moved[i] && !moved[j]) continue;
            int link = 0; /* a node other than u in both */
            for (int p = 0; p < 3 && !link; p++)
                link = a[i][p] != u && (a[j][0] == a[i][p] || a[j][1] == a[i][p] || a[j][2] == a[i][p]);
            if (link && folds(si, un[i], one ? one : D->side + 2 * (size_t)f[j], un[j])) return 1;
        }
    }
    return 0;
}

static double fan_quality(const dctx *D, int32_t n)
{
    double q = 1;
    const flist *l = &D->vf[n];
    for (int32_t i = 0; i < l->n; i++) {
        const int32_t *t = tri(D, l->f[i]);
        q = mn(q, vp_tri_quality_inl(pos(D, t[0]), pos(D, t[1]), pos(D, t[2])));
    }
    return q;
}

/* Do faces i and j of a new star (nodes sa, v renamed u) cross or come near (vp_tris_near)? The
 * shared nodes by number, u at least, not by a search of the coordinates. */
static int star_pair_near(const double *const (*S)[3], const int32_t (*sa)[3], const double (*sn)[3], int i, int j)
{
    int shared = 0, ia = 0, ib = 0;
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++)
            if (sa[i][a] == sa[j][b]) shared++, ia = a, ib = b;
    return vp_tris_near_shared(S[i], S[j], sn[i], sn[j], shared, ia, ib, VP_CLEAR_GAP_MM, VP_CLEAR_SIN);
}

/* All the tests a collapse of v into u at x must pass, past the targets (e[0..ne): the faces on
 * the edge). The flip and quality tests come before the topological ones: they refuse about 40 %
 * of the candidates in the quadric passes, the topological ones under 1 %, and cost less. */
static int collapse_ok(const dctx *D, int32_t u, int32_t v, const double *x, const int32_t *e, int ne)
{
    /* faces that stay: no flip, quality kept, no new crossing (u's own faces do not move when x is u) */
    const double *pu = pos(D, u);
    int u_moves = x[0] != pu[0] || x[1] != pu[1] || x[2] != pu[2];
    if (u_moves && D->lim && !(x[2] > D->lim->z0 && x[2] < D->lim->z1)) return 0;
    /* the new star, each face's normal and its length computed once for all the tests below */
    enum { STAR_MAX = 96 };
    const double *S[STAR_MAX][3];
    double sn[STAR_MAX][3], sl[STAR_MAX], un[STAR_MAX][3]; /* normals, their lengths, unit normals */
    int32_t sf[STAR_MAX], sa[STAR_MAX][3];                  /* ids and nodes (v as u) */
    uint8_t moved[STAR_MAX];
    int ns = 0;
    double qworst = -1; /* worst quality of the faces of u and v now, computed when needed */
    for (int w = 0; w < 2; w++) {
        const flist *l = &D->vf[w ? v : u];
        for (int32_t i = 0; i < l->n; i++) {
            const int32_t *t = tri(D, l->f[i]);
            int hu = has_node(t, u), hv = has_node(t, v);
            if (hu && hv) continue; /* removed */
            if (ns == STAR_MAX) return 0;
            const double *V[3], **W = S[ns];
            for (int j = 0; j < 3; j++) {
                V[j] = pos(D, t[j]);
                W[j] = (t[j] == u || t[j] == v) ? x : V[j];
                sa[ns][j] = t[j] == v ? u : t[j];
            }
            double *n1 = sn[ns];
            normal_of(W[0], W[1], W[2], n1);
            double l1 = sl[ns] = sqrt(n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2]);
            sf[ns] = l->f[i];
            moved[ns++] = hv || u_moves;
            if (hu && !u_moves) continue; /* unchanged */
            /* a face that changes: no flip, quality kept */
            double n0[3];
            normal_of(V[0], V[1], V[2], n0);
            double l0 = sqrt(n0[0] * n0[0] + n0[1] * n0[1] + n0[2] * n0[2]);
            if (!(l1 > 0) || n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2] < 0.3 * l0 * l1) return 0;
            double qn = vp_tri_quality_inl(W[0], W[1], W[2]);
            if (qn < VP_DECIMATE_QFLOOR) { /* below the floor only when the star is already worse */
                if (qworst < 0) qworst = mn(fan_quality(D, u), fan_quality(D, v));
                if (qn < qworst) return 0;
            }
        }
    }
    query q; /* its cells load while the other tests run */
    query_begin(D, &q, (const double *const(*)[3])S, sf, (const int32_t(*)[3])sa, (const double(*)[3])sn, sl, moved, ns);
    if (!topology_ok(D, u, v, e, ne)) return 0;
    query_lists(D, &q);
    /* no new crossing or near contact: within the new star (its faces all meet at x, which the face
     * grid test skips, so one sheet of a junction pushed through another there is caught only
     * here), then with the faces around it */
    for (int i = 0; i < ns; i++) /* (a zero normal is left as it is) */
        for (int k = 0; k < 3; k++) un[i][k] = sl[i] > 0 ? sn[i][k] / sl[i] : sn[i][k];
    if (star_folds(D, u, sf, (const int32_t(*)[3])sa, (const double(*)[3])un, moved, ns, one_pair(D, u, v))) return 0;
    for (int i = 0; i < ns; i++)
        for (int j = i + 1; j < ns; j++)
            if ((moved[i] || moved[j]) &&
                star_pair_near((const double *const(*)[3])S, (const int32_t(*)[3])sa, (const double(*)[3])sn, i, j))
                return 0;
    return !query_cross(D, &q, (const double *const(*)[3])S, u, v);
}

static void count_remove(dctx *D, int32_t f)
{
    for (int s = 0; s < 2; s++) {
        int T = D->side[2 * (size_t)f + s];
        if (T > D->max_id) continue;
        D->count[T]--;
        if (D->target[T] > 0 && D->count[T] == D->target[T]) D->open--;
    }
}

/* The faces of v go to u, the faces on the edge die. */
static int rewire(dctx *D, int32_t u, int32_t v)
{
    flist *lu = &D->vf[u], *lv = &D->vf[v];
    /* u keeps its faces but the edge's, and takes v's: one side pair if u's and v's were the same */
    D->uni[u] = one_pair(D, u, v) != NULL;
    for (int32_t i = 0; i < lv->n; i++) {
        int32_t f = lv->f[i];
        int32_t *t = D->m->t + 3 * (size_t)f;
        if (has_node(t, u)) { /* the faces on the edge die */
            D->dead_f[f] = 1;
            count_remove(D, f);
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
    return 0;
}

static int do_collapse(dctx *D, int32_t u, int32_t v, const double *x)
{
    flist *lu = &D->vf[u], *lv = &D->vf[v];
    D->stale_est += (size_t)(lu->n + lv->n); /* the entries of the edges at u and v (about one per face) */
    /* the cells of the faces of u and v before the move (each once: v's faces on the edge are u's) */
    size_t need = (size_t)(lu->n + lv->n), nm = 0;
    if (need > D->mv_cap) {
        moved_face *mv = realloc(D->mv, sizeof *mv * need);
        if (!mv) return -1;
        D->mv = mv, D->mv_cap = need;
    }
    float b[6];
    for (int w = 0; w < 2; w++) {
        const flist *l = w ? lv : lu;
        for (int32_t i = 0; i < l->n; i++) {
            if (w && has_node(tri(D, l->f[i]), u)) continue;
            moved_face *o = &D->mv[nm++];
            o->f = l->f[i];
            face_cells(D, o->f, b, o->c0, o->c1);
        }
    }
    if (rewire(D, u, v)) return -1;
    memcpy(pos(D, u), x, sizeof(double) * 3);
    for (int i = 0; i < 10; i++) D->Q[10 * (size_t)u + i] += D->Q[10 * (size_t)v + i];
    D->stamp[u]++, D->stamp[v]++;
    /* a face that stays in the same cells gets its new box in place (nine in ten of them at
     * 1 mm): one cell lookup and no list shuffling instead of a removal and an append */
    for (size_t i = 0; i < nm; i++) {
        const moved_face *o = &D->mv[i];
        if (D->dead_f[o->f]) {
            grid_edit(D, o->f, o->c0, o->c1, NULL);
            continue;
        }
        int64_t c0[3], c1[3];
        face_cells(D, o->f, b, c0, c1);
        int same = 1;
        for (int a = 0; a < 3; a++) same &= c0[a] == o->c0[a] && c1[a] == o->c1[a];
        grid_edit(D, o->f, o->c0, o->c1, same ? b : NULL);
        if (!same && grid_put(D, o->f, b, c0, c1)) return -1;
    }
    /* only the edges at u changed cost (the others keep their quadrics and ends) */
    int32_t r[RING_MAX];
    int n = ring(D, u, r, RING_MAX);
    for (int i = 0; i < n; i++) /* the neighbours' quadrics, for plan: a cache miss each, now together */
        __builtin_prefetch(D->Q + 10 * (size_t)r[i]), __builtin_prefetch(D->Q + 10 * (size_t)r[i] + 8);
    for (int i = 0; i < n; i++)
        if (push_edge(D, u, r[i])) return -1;
    return 0;
}

static double plane_dist(const double *n, const double *o, const double *w)
{
    return fabs(n[0] * (w[0] - o[0]) + n[1] * (w[1] - o[1]) + n[2] * (w[2] - o[2]));
}

/* The flat sweep's candidates for removing v (its ring r[0..k), the np planes pl of its faces, the
 * plane grp[i] of its face i): the neighbours u into which the targets let v go and every face of v
 * re-attached to u stays positively oriented in its plane, the best worst quality first (stable:
 * the earlier of equals first), into cq, cu and ce (the two faces on the edge); returns their
 * number. With cut_on, a neighbour whose worst quality so far falls below the first one kept is
 * passed over unfinished (*cut set): it would rank below that one whatever it ends at. About half
 * the quality calls were such. qv: v's fan quality, or -1 until needed. */
static int flat_candidates(const dctx *D, int32_t v, const int32_t *r, int k, const double (*pl)[3], int np,
                           const uint8_t *grp, double tol, int cut_on, int *cut, double *qv, double *cq, int32_t *cu,
                           int32_t (*ce)[2])
{
    const flist *lv = &D->vf[v];
    const double *pv = pos(D, v);
    int nc = 0;
    for (int c = 0; c < k; c++) {
        int32_t u = r[c], e[EDGE_MAX];
        const double *pu = pos(D, u);
        if (np == 2 && (plane_dist(pl[0], pv, pu) > tol || plane_dist(pl[1], pv, pu) > tol)) continue;
        /* from v's faces, in the cache already (u's were a fifth of the sweep's own time, in misses);
         * the order of e does not matter to the tests below */
        if (edge_faces(D, v, u, e, EDGE_MAX) != 2 || !targets_allow(D, e, 2, v)) continue;
        /* the orientations first: a third of the neighbours fail them (1 mm head), and a quarter of
         * the quality calls were spent on those before they did */
        int ok = 1, over = 0;
        for (int32_t i = 0; i < lv->n && ok; i++) {
            const int32_t *t = tri(D, lv->f[i]);
            if (has_node(t, u)) continue;
            const double *W[3];
            for (int j = 0; j < 3; j++) W[j] = t[j] == v ? pu : pos(D, t[j]);
            double nf[3];
            normal_of(W[0], W[1], W[2], nf);
            const double *n = pl[grp[i]];
            ok = n[0] * nf[0] + n[1] * nf[1] + n[2] * nf[2] > 0;
        }
        if (!ok) continue;
        double qmin = 1;
        for (int32_t i = 0; i < lv->n && !over; i++) {
            const int32_t *t = tri(D, lv->f[i]);
            if (has_node(t, u)) continue;
            const double *W[3];
            for (int j = 0; j < 3; j++) W[j] = t[j] == v ? pu : pos(D, t[j]);
            qmin = mn(qmin, vp_tri_quality_inl(W[0], W[1], W[2])), over = cut_on && nc && qmin < cq[0];
        }
        if (over) {
            *cut = 1;
            continue;
        }
        /* the fans' qualities only matter below the floor (they were 70 % of the sweep's quality calls) */
        if (qmin < VP_DECIMATE_QFLOOR) {
            if (*qv < 0) *qv = fan_quality(D, v);
            if (qmin < mn(*qv, fan_quality(D, u))) continue;
        }
        int at = nc++;
        for (; at > 0 && cq[at - 1] < qmin; at--) {
            cq[at] = cq[at - 1], cu[at] = cu[at - 1];
            ce[at][0] = ce[at - 1][0], ce[at][1] = ce[at - 1][1];
        }
        cq[at] = qmin, cu[at] = u, ce[at][0] = e[0], ce[at][1] = e[1];
    }
    return nc;
}

/* Do v's faces lie in one plane, or in two (v then on their crease)? pl: the planes' unit normals
 * (*np of them), grp[i]: the plane of v's face i. Reads v's faces and their nodes' positions only. */
static int flat_planes(const dctx *D, int32_t v, double tol, double (*pl)[3], uint8_t *grp, int *np)
{
    const flist *lv = &D->vf[v];
    const double *pv = pos(D, v);
    *np = 0;
    for (int32_t i = 0; i < lv->n; i++) {
        const int32_t *t = tri(D, lv->f[i]);
        double nf[3];
        normal_of(pos(D, t[0]), pos(D, t[1]), pos(D, t[2]), nf);
        double l = sqrt(nf[0] * nf[0] + nf[1] * nf[1] + nf[2] * nf[2]);
        if (!(l > 0)) return 0;
        int g = -1;
        for (int q = 0; q < *np && g < 0; q++) {
            int in = pl[q][0] * nf[0] + pl[q][1] * nf[1] + pl[q][2] * nf[2] > 0;
            for (int j = 0; j < 3 && in; j++) in = plane_dist(pl[q], pv, pos(D, t[j])) <= tol;
            if (in) g = q;
        }
        if (g < 0 && *np < 2) {
            g = (*np)++;
            for (int k = 0; k < 3; k++) pl[g][k] = nf[k] / l;
            for (int j = 0; j < 3; j++)
                if (plane_dist(pl[g], pv, pos(D, t[j])) > tol) return 0;
        }
        if (g < 0) return 0;
        grp[i] = (uint8_t)g;
    }
    return 1;
}

/* May node v go in a flat sweep at all (a regular node of 3 to 64 faces)? */
static int flat_node(const dctx *D, int32_t v)
{
    return !D->dead_v[v] && D->kind[v] == VP_MM_REGULAR && D->vf[v].n >= 3 && D->vf[v].n <= 64;
}

/* Half-edge collapses inside flat regions and along straight creases: a regular node whose faces lie
 * in one plane, or in two planes (then it is on their crease line), goes into the neighbour that
 * leaves the best worst quality, when that neighbour is in every one of those planes and every
 * re-attached face stays positively oriented in its plane. The new faces then tile the same planar
 * polygons as the old ones (a crease node lies on the straight segment between its two crease
 * neighbours), so they cannot cross anything the old ones did not (no face-grid test) and their
 * quadric error is zero (no heap). Marching tetrahedra cut every flat voxel face into ~8 triangles
 * and every voxel edge into straight creases, so this cheap sweep removes most faces before the
 * quadric passes. Returns the number of collapses.
 * A node's answer to the plane test (flat_node and flat_planes) holds until a collapse changes its
 * faces: node positions never change in this stage, so the nodes of the faces of the node that goes
 * are all a collapse can change that answer of (those faces are the ones that change, and the node
 * kept and the two opposite the edge are among their nodes). So a node that fails it is marked
 * (flat_skip) and passed over, in this sweep and the pass's later ones, until a collapse unmarks it.
 * On the whole mesh (one thread would do it all), the first sweep's marks are made by all threads
 * at once: most nodes there fail it (1 mm head: after the slabs 10 % pass it, and in the
 * decimation's first sweep 0.1 %, which then takes 0.05 s instead of 0.20). */
static int64_t flat_sweep(dctx *D, double tol)
{
    int64_t done = 0;
    const int32_t np0 = D->m->np;
    uint8_t *sk = D->flat_skip;
    if (!sk) { /* the pass's first sweep */
        /* (a slab's marks start clear: its thread tests the nodes as it goes) */
        sk = D->flat_skip = D->lim ? vp_calloc_huge((size_t)np0 + 1, 1) : vp_malloc_huge((size_t)np0 + 1);
        if (!sk) return -1;
        if (!D->lim) {
#pragma omp parallel for schedule(dynamic, 4096)
            for (int32_t v = 0; v < np0; v++) {
                double pl[2][3];
                uint8_t grp[64];
                int np;
                sk[v] = !(flat_node(D, v) && flat_planes(D, v, tol, pl, grp, &np));
            }
        }
    }
    for (int32_t v = 0; v < np0 && D->open > 0; v++) {
        if (sk[v]) continue;
        double pl[2][3];
        uint8_t grp[64];
        int np;
        if (!flat_node(D, v) || !flat_planes(D, v, tol, pl, grp, &np)) {
            sk[v] = 1;
            continue;
        }
        int32_t r[RING_MAX], best = -1;
        int k = ring(D, v, r, RING_MAX);
        if (k >= RING_MAX) continue;
        double qv = -1, cq[RING_MAX]; /* qv: v's fan quality, computed when needed */
        int32_t cu[RING_MAX], ce[RING_MAX][2];
        int cut = 0, nc = flat_candidates(D, v, r, k, (const double(*)[3])pl, np, grp, tol, 1, &cut, &qv, cq, cu, ce);
        /* the best quality whose collapse keeps the topology: the topological tests (the costly part)
         * then run once or twice per node instead of once per improving neighbour */
        if (nc && topology_ok(D, cu[0], v, ce[0], 2)) best = cu[0];
        else if (nc) {
            /* the neighbours passed over ranked below the first, but maybe above the next ones */
            if (cut) nc = flat_candidates(D, v, r, k, (const double(*)[3])pl, np, grp, tol, 0, &cut, &qv, cq, cu, ce);
            for (int c = 1; c < nc && best < 0; c++)
                if (topology_ok(D, cu[c], v, ce[c], 2)) best = cu[c];
        }
        if (best < 0) continue;
        /* the nodes whose faces change: those of v's faces (the two that go included), before */
        for (int32_t i = 0; i < D->vf[v].n; i++)
            for (int j = 0; j < 3; j++) sk[tri(D, D->vf[v].f[i])[j]] = 0;
        if (rewire(D, best, v)) return -1;
        done++;
    }
    return done;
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

static void count_tissues(const vp_mmesh *mm, int32_t from, int max_id, int64_t *count)
{
    memset(count, 0, sizeof(int64_t) * (size_t)(max_id + 1));
    for (int32_t f = from; f < mm->m.nt; f++)
        for (int s = 0; s < 2; s++)
            if (mm->side[2 * (size_t)f + s] <= max_id) count[mm->side[2 * (size_t)f + s]]++;
}

/* Drops dead nodes and faces, keeping the order of the rest (side and m.tissue follow). */
static vp_status compact(dctx *D)
{
    vp_mesh *m = D->m;
    int32_t *map = vp_malloc_huge(sizeof(int32_t) * ((size_t)m->np + 1));
    if (!map) return vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    int32_t nn = 0, nf = 0;
    for (int32_t v = 0; v < m->np; v++) {
        map[v] = -1;
        if (!D->dead_v[v] && D->vf[v].n > 0) {
            memmove(m->P + 3 * (size_t)nn, m->P + 3 * (size_t)v, sizeof(double) * 3);
            D->kind[nn] = D->kind[v];
            map[v] = nn++;
        }
    }
    for (int32_t f = 0; f < m->nt; f++) {
        if (D->dead_f[f]) continue;
        for (int k = 0; k < 3; k++) m->t[3 * (size_t)nf + k] = map[m->t[3 * (size_t)f + k]];
        D->side[2 * (size_t)nf] = D->side[2 * (size_t)f], D->side[2 * (size_t)nf + 1] = D->side[2 * (size_t)f + 1];
        if (m->tissue) m->tissue[nf] = m->tissue[f];
        nf++;
    }
    m->np = nn, m->nt = nf;
    free(map);
    return VP_OK;
}

/* A pass down to the targets tg[] from fresh quadrics, or, when flat, the flat sweeps alone, in three
 * steps (pass_begin, pass_run, pass_end; decimate_pass), so that slabs can choose their cost bound
 * from all their candidates between the first two. kind: the nodes' kinds (vp_mmesh_node_kinds),
 * taken over by pass_begin and handed back by pass_end for the mesh as the pass leaves it (the
 * kinds of the nodes that stay do not change; computing them again was a third of a flat slab's
 * time), or NULL to compute them here. With nothing to do, pass_begin leaves D->open at 0 and
 * takes nothing. */
static vp_status pass_begin(dctx *D, vp_mmesh *mm, const int32_t *tg, int max_id, int64_t *count, int flat,
                            const block_lim *lim, uint8_t **kind)
{
    vp_mesh *m = &mm->m;
    memset(D, 0, sizeof *D);
    vp_cq_init(&D->H);
    D->m = m, D->side = mm->side, D->max_id = max_id, D->count = count, D->target = tg, D->lim = lim;
    D->np0 = m->np, D->flat = flat;
    count_tissues(mm, lim ? lim->n_halo : 0, max_id, count);
    for (int T = 0; T <= max_id; T++) D->open += tg[T] > 0 && count[T] > tg[T];
    if (!D->open) return VP_OK;
    D->vf = vp_calloc_huge((size_t)m->np, sizeof(flist));
    if (!flat) D->Q = vp_calloc_huge(10 * (size_t)m->np, sizeof(double));
    D->stamp = vp_calloc_huge((size_t)m->np, sizeof(uint32_t));
    D->dead_v = vp_calloc_huge((size_t)m->np, 1);
    D->uni = vp_malloc_huge((size_t)m->np + 1);
    int kinds_given = kind && *kind;
    D->kind = kinds_given ? *kind : vp_calloc_huge((size_t)m->np, 1);
    if (kind) *kind = NULL;
    D->dead_f = vp_calloc_huge((size_t)m->nt, 1);
    D->ccap = 1 << 12;
    while (!flat && D->ccap < (size_t)m->nt / 8) D->ccap <<= 1;
    D->cell = cells_new(D->ccap);
    vp_status s = VP_OK;
    if (!D->vf || (!flat && !D->Q) || !D->stamp || !D->dead_v || !D->uni || !D->kind || !D->dead_f || !D->cell)
        s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    double elen = 0;
    if (!s) {
        double lo[3] = {INFINITY, INFINITY, INFINITY};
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
        memcpy(D->lo, lo, sizeof lo);
        /* cells of 4 mean edge lengths, doubled each time the face count drops fourfold
         * (grid_rebuild): against 2, fewer cells and hash lookups per query for a few more box
         * tests; 1 mm bench decimation 22.7-24.4 s against 25.1-26.1 (6: 25.3, 8: 28.4) */
        D->h = 4 * elen, D->ih = 1 / D->h;
    }
    if (!s) { /* node lists in one pool, each with room for a few faces more than it has */
        enum { SLACK = 4 };
        for (size_t i = 0; i < 3 * (size_t)m->nt; i++) D->vf[m->t[i]].cap--;
        size_t total = 0;
        for (int32_t v = 0; v < m->np; v++) D->vf[v].cap -= SLACK, total += (size_t)-D->vf[v].cap;
        D->pool = vp_malloc_huge(sizeof(int32_t) * (total ? total : 1));
        if (!D->pool) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
        for (int32_t v = 0, off = 0; !s && v < m->np; off += -D->vf[v].cap, v++) D->vf[v].f = D->pool + off;
    }
    for (int32_t f = 0; !s && f < m->nt; f++) {
        const int32_t *t = m->t + 3 * (size_t)f;
        for (int k = 0; k < 3; k++) D->vf[t[k]].f[D->vf[t[k]].n++] = f;
    }
    if (!s) {
#pragma omp parallel for schedule(static) if (!lim)
        for (int32_t v = 0; v < m->np; v++) {
            const flist *l = &D->vf[v];
            int same = 1;
            for (int32_t i = 1; i < l->n && same; i++) {
                const uint16_t *a = D->side + 2 * (size_t)l->f[0], *b = D->side + 2 * (size_t)l->f[i];
                same = a[0] == b[0] && a[1] == b[1];
            }
            D->uni[v] = (uint8_t)same;
        }
    }
    if (!s && !kinds_given) s = vp_mmesh_node_kinds(mm, D->kind);
    for (int32_t v = 0; !s && lim && lim->lock && v < m->np; v++)
        if (lim->lock[v]) D->kind[v] = VP_MM_CORNER; /* corners neither move nor go (a slab's kinds of its locked nodes are dropped) */
    D->elen = elen;
    for (int32_t f = 0; !s && !flat && f < m->nt; f++)
        if (grid_add(D, f)) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory (face grid)");
    if (!s && !flat) {
        /* node quadrics: the planes of its faces, and for junction nodes the lines of their junction edges */
        for (int32_t f = 0; f < m->nt; f++) {
            const int32_t *t = m->t + 3 * (size_t)f;
            double q[10] = {0};
            face_plane_quadric(pos(D, t[0]), pos(D, t[1]), pos(D, t[2]), q);
            for (int k = 0; k < 3; k++)
                for (int i = 0; i < 10; i++) D->Q[10 * (size_t)t[k] + i] += q[i];
        }
        for (int32_t n = 0; n < m->np; n++) {
            if (D->kind[n] == VP_MM_REGULAR) continue;
            int32_t r[RING_MAX];
            int k = ring(D, n, r, RING_MAX);
            for (int i = 0; i < k; i++)
                if (n < r[i] && D->kind[r[i]] != VP_MM_REGULAR && is_junction(D, n, r[i])) {
                    double q[10] = {0};
                    edge_line_quadric(pos(D, n), pos(D, r[i]), q);
                    for (int j = 0; j < 10; j++) D->Q[10 * (size_t)n + j] += q[j], D->Q[10 * (size_t)r[i] + j] += q[j];
                }
        }
    }
    for (int32_t f = 0; !s && !flat && f < m->nt; f++) {
        const int32_t *t = m->t + 3 * (size_t)f;
        for (int k = 0; k < 3; k++)
            if (t[k] < t[(k + 1) % 3] && push_edge(D, t[k], t[(k + 1) % 3]))
                s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    }
    D->alive = m->nt, D->next_rebuild = m->nt / 4;
    return s;
}

/* ---- the quadric pass: candidates in heap order ---- */
/* A node that dies in a quadric pass takes a new stamp (do_collapse), so the stamps alone tell a
 * stale candidate (reading dead_v too was two more cache misses per pop). */
static int stale(const dctx *D, const vp_cand *c) { return D->stamp[c->u] != c->su || D->stamp[c->v] != c->sv; }

static int live(const void *D, const vp_cand *c) { return !stale(D, c); }

/* Drops the stale entries once they are about half the queue. A pass pops nearly every entry in
 * the end, and at 1 mm 80 % of the pops were stale, each a sift through the heap; a purge reads each
 * entry once, in order. The pops' order does not change (cand_queue.h). */
static void queue_purge(dctx *D)
{
    if (D->stale_est <= vp_cq_size(&D->H) / 2) return;
    D->stale_est = 0;
    vp_cq_filter(&D->H, live, D);
}

/* The queue's first entry ready at D->H.a[0]: 1, or 0 when the queue is empty, or -1 when out of memory. */
static int queue_ready(dctx *D) { return vp_cq_ready(&D->H, live, D); }

/* Pops the queue's next candidate and prefetches the stamps and node lists of the one after it,
 * which the staleness test and the edge's faces read first: the pops of a pass jump about the mesh
 * (cost order), so these were cache misses, paid one after the other. */
static vp_cand queue_pop(dctx *D)
{
    vp_cand c = vp_cq_pop(&D->H);
    if (D->H.n) {
        const vp_cand *t = &D->H.a[0];
        __builtin_prefetch(&D->stamp[t->u]), __builtin_prefetch(&D->stamp[t->v]);
        __builtin_prefetch(&D->vf[t->u]), __builtin_prefetch(&D->vf[t->v]);
    }
    return c;
}

/* The number of faces on the live candidate c's edge, into e, when the targets allow their removal
 * (a tissue may have reached its target since the edge was pushed), else 0. A candidate refused
 * here stays refused: its edge keeps its faces while its ends keep their stamps, and the counts
 * only fall. */
static int usable(const dctx *D, const vp_cand *c, int32_t *e)
{
    if (stale(D, c)) return 0;
    for (int k = 0; k < 2 && D->Q; k++) { /* for plan, while the edge's faces load */
        const double *q = D->Q + 10 * (size_t)(k ? c->v : c->u);
        __builtin_prefetch(q), __builtin_prefetch(q + 8);
    }
    int ne = edge_faces(D, c->u, c->v, e, EDGE_MAX);
    return ne >= 2 && ne <= EDGE_MAX && targets_allow(D, e, ne, c->u) ? ne : 0;
}

/* May the usable candidate c collapse (faces e[0..ne) on its edge)? Then v goes into u at x. Reads
 * the mesh only: the batches of pass_run_batched call it from several threads. */
static int evaluate(const dctx *D, const vp_cand *c, const int32_t *e, int ne, int32_t *u, int32_t *v, double *x)
{
    double cost;
    if (!plan(D, c->u, c->v, u, v, x, &cost)) return 0;
    to_float(x);
    return collapse_ok(D, *u, *v, x, e, ne);
}

/* Box b grown to take point c. */
static void box_add(const double *c, double *b)
{
    for (int a = 0; a < 3; a++) b[a] = mn(b[a], c[a]), b[3 + a] = mx(b[3 + a], c[a]);
}

/* The box b of the nodes of the faces of nodes r[0..n), and of x when given. */
static void faces_box(const dctx *D, const int32_t *r, int n, const double *x, double *b)
{
    for (int a = 0; a < 3; a++) b[a] = x ? x[a] : INFINITY, b[3 + a] = x ? x[a] : -INFINITY;
    for (int k = 0; k < n; k++) {
        const int32_t w = r[k];
        const flist *l = &D->vf[w];
        if (D->kind[w] == VP_MM_REGULAR && l->n) {
            /* w and its neighbours: each follows w in exactly one of its faces (ring_set), so one node
             * per face instead of three */
            box_add(pos(D, w), b);
            for (int32_t i = 0; i < l->n; i++) box_add(pos(D, follows(tri(D, l->f[i]), w)), b);
            continue;
        }
        for (int32_t i = 0; i < l->n; i++) {
            const int32_t *t = tri(D, l->f[i]);
            for (int j = 0; j < 3; j++) box_add(pos(D, t[j]), b);
        }
    }
}

/* The box of the nodes of u's and v's faces (a collapse's star), and of x when given. */
static void star_box(const dctx *D, int32_t u, int32_t v, const double *x, double *b)
{
    const int32_t r[2] = {u, v};
    faces_box(D, r, 2, x, b);
}

/* The box of every node whose data evaluate(u, v) reads: the nodes of the faces of u, v and of
 * their faces' nodes (the 2-ring), and x when given. The faces of each node of u's and v's rings,
 * each node once: u and v are in each other's ring, and the two nodes opposite the edge in both. */
static void ring2_box(const dctx *D, int32_t u, int32_t v, const double *x, double *b)
{
    int32_t r[2 * RING_MAX + 2], rv[RING_MAX];
    int n = ring(D, u, r, RING_MAX), nu = n, nv = ring(D, v, rv, RING_MAX);
    for (int i = 0; i < nv; i++)
        if (!in_list(r, nu, rv[i])) r[n++] = rv[i];
    if (!in_list(r, n, u)) r[n++] = u; /* (a ring cut at RING_MAX may lack them) */
    if (!in_list(r, n, v)) r[n++] = v;
    faces_box(D, r, n, x, b);
}

static int boxes_overlap(const double *a, const double *b)
{
    return !(a[0] > b[3] || a[1] > b[4] || a[2] > b[5] || a[3] < b[0] || a[4] < b[1] || a[5] < b[2]);
}

/* A list of boxes (what the collapses of a batch changed). */
typedef struct {
    double (*b)[6];
    size_t n, cap;
} boxes;

/* Collapses v into u at x (ne faces on the edge); with cb, first notes in it the box of everything
 * the collapse changes: the nodes of u's and v's faces (their lists, positions, quadrics and stamps)
 * and so the faces it takes out of the grid or puts back. */
static vp_status collapse(dctx *D, int32_t u, int32_t v, const double *x, int ne, boxes *cb)
{
    if (cb) {
        if (cb->n == cb->cap) {
            size_t cap = cb->cap ? 2 * cb->cap : 256;
            double(*b)[6] = realloc(cb->b, sizeof(double[6]) * cap);
            if (!b) return vp_error_set(VP_ERR_MEM, "decimate: out of memory");
            cb->b = b, cb->cap = cap;
        }
        star_box(D, u, v, x, cb->b[cb->n++]);
    }
    if (do_collapse(D, u, v, x)) return vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    D->alive -= ne;
    return VP_OK;
}

/* Re-buckets the face grid when the faces have grown (a query's answer does not depend on it). */
static vp_status grid_keep(dctx *D)
{
    if (D->alive >= D->next_rebuild) return VP_OK;
    D->next_rebuild = D->alive / 4;
    return grid_rebuild(D, 2 * D->h) ? vp_error_set(VP_ERR_MEM, "decimate: out of memory (face grid)") : VP_OK;
}

/* A candidate of a batch: its edge's faces, and what evaluate answered at the batch's start. */
typedef struct {
    vp_cand c;
    int32_t e[EDGE_MAX], u, v;
    int ne, ok;
    double x[3];
    double rb[6]; /* its 2-ring's box grown by the clearance: meets the box of every collapse that
                   * changes what evaluate read (pass_run_batched) */
} spec;

/* A quadric pass with the same collapses in the same order as the serial loop in pass_run, but
 * with the tests run in parallel (the whole-mesh passes, and a slab's once a thread is idle): the
 * next BATCH usable candidates in heap order are evaluated at once on the mesh as it is, then
 * taken in order. A candidate's answer still holds when no collapse taken since touched what its
 * evaluation read: the nodes of its 2-ring (u's and v's faces and their nodes' faces: ring2_box)
 * and the faces in its face-grid query (within the clearance of the star): a collapse changes
 * only the nodes of its own star and faces within its star's box (collapse). Otherwise it is
 * evaluated again. Candidates pushed by a collapse that come before the batch's next one (the
 * order is total: vp_cand_before) are taken first, one by one, as the serial loop would take them.
 * The other refusals (usable) are final, so the candidates a batch passes over would have been
 * passed over. */
static int g_batch = 64;
void vp_mmesh_decimate_set_batch(int n) { g_batch = n < 1 ? 1 : n > 1024 ? 1024 : n; }

/* What a batch knows of candidate b before any of the batch's collapses: evaluate's answer and
 * the box of what it read. */
static void spec_eval(const dctx *D, spec *b)
{
    b->ok = evaluate(D, &b->c, b->e, b->ne, &b->u, &b->v, b->x);
    ring2_box(D, b->c.u, b->c.v, b->ok ? b->x : NULL, b->rb);
    /* past the 2-ring, the clearance of the grid query and a margin for its float boxes */
    for (int a = 0; a < 3; a++) {
        double m = VP_CLEAR_GAP_MM + 1e-5 * (1 + mx(fabs(b->rb[a]), fabs(b->rb[3 + a])));
        b->rb[a] -= m, b->rb[3 + a] += m;
    }
}

/* The next usable candidates, at most n under the cost bound tau, popped into B; the tests of each
 * start as a task once it is popped, so that another thread runs them while this one pops (they
 * read the mesh, which popping leaves as it is: a batch's popping was a sixth of a whole-mesh
 * pass, on one thread while the others waited). Returns their number; *r: queue_ready's last. */
static int batch_pop(dctx *D, spec *B, int n, double tau, int *r)
{
    int k = 0;
    *r = 1;
    while (k < n && (*r = queue_ready(D)) > 0 && D->H.a[0].cost <= tau) {
        spec *b = &B[k];
        b->c = queue_pop(D);
        if (!(b->ne = usable(D, &b->c, b->e))) continue;
        k++;
#pragma omp task firstprivate(b)
        spec_eval(D, b);
    }
    return k;
}

/* The rest of a pass in batches, up to the cost bound tau. The batch's tests are tasks (batch_pop):
 * in a parallel region of their own (a whole-mesh pass), or, when the pass is a slab's inside the
 * slabs' parallel loop, run by the threads with no slab left while they wait at its end. */
static vp_status pass_run_batched(dctx *D, double tau, int as_tasks)
{
    const int BATCH = g_batch;
    spec *B = malloc(sizeof(spec) * (size_t)BATCH);
    boxes cb = {NULL, 0, 0};
    vp_status s = B ? VP_OK : vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    while (!s && D->open > 0) {
        if ((s = grid_keep(D))) break;
        queue_purge(D);
        int k = 0, r = 1;
        if (as_tasks) {
            k = batch_pop(D, B, BATCH, tau, &r);
#pragma omp taskwait
        } else {
#pragma omp parallel
#pragma omp single
            k = batch_pop(D, B, BATCH, tau, &r); /* (the tasks end at the region's barrier) */
        }
        if (r < 0) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
        if (s || !k) break;
        cb.n = 0;
        for (int i = 0; i < k && !s && D->open > 0; i++) {
            spec *b = &B[i];
            if (!stale(D, &b->c)) {
                int hit = 0, ok;
                for (size_t j = 0; j < cb.n && !hit; j++) hit = boxes_overlap(cb.b[j], b->rb);
                if (hit) ok = (b->ne = usable(D, &b->c, b->e)) && evaluate(D, &b->c, b->e, b->ne, &b->u, &b->v, b->x);
                else ok = b->ok && targets_allow(D, b->e, b->ne, b->c.u);
                if (ok) s = collapse(D, b->u, b->v, b->x, b->ne, &cb);
            }
            /* (what comes before the next candidate costs no more than it, so no more than tau) */
            while (!s && i + 1 < k && D->open > 0) {
                if ((r = queue_ready(D)) < 0) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
                if (r <= 0 || !vp_cand_before(&D->H.a[0], &B[i + 1].c)) break;
                vp_cand c = queue_pop(D);
                int32_t e[EDGE_MAX], u, v;
                double x[3];
                int ne = usable(D, &c, e);
                if (ne && evaluate(D, &c, e, ne, &u, &v, x)) s = collapse(D, u, v, x, ne, &cb);
            }
        }
    }
    free(B), free(cb.b);
    return s;
}

static vp_status pass_run(dctx *D)
{
    vp_status s = VP_OK;
    if (D->flat) { /* sweeps until one removes less than 1 % of the faces */
        int64_t nf = D->m->nt, k;
        do {
            double t0 = vp_time_now();
            k = flat_sweep(D, 1e-9 * D->elen);
            if (k < 0) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
            vp_log_debug("decimate: flat sweep: %lld of %lld faces removed (%.2f s)", 2 * (long long)k, (long long)nf,
                         vp_time_now() - t0);
            nf -= 2 * k;
        } while (!s && k > 0 && 2 * k > nf / 100 && D->open > 0);
        return s;
    }
    if (!D->lim) return pass_run_batched(D, INFINITY, 0);
    /* a slab: one collapse at a time (a batch's speculative tests are extra work) while every
     * thread has a slab of its own, then in batches whose tests the idle threads help with; both
     * take the same collapses in the same order */
    const double tau = D->lim->tau;
    while (!s && D->open > 0) {
        if (D->lim->idle && __atomic_load_n(D->lim->idle, __ATOMIC_RELAXED) > 0) return pass_run_batched(D, tau, 1);
        if ((s = grid_keep(D))) break;
        queue_purge(D);
        int r = queue_ready(D);
        if (r < 0) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
        if (r <= 0 || D->H.a[0].cost > tau) break;
        vp_cand c = queue_pop(D);
        int32_t e[EDGE_MAX], u, v;
        double x[3];
        int ne = usable(D, &c, e);
        if (ne && evaluate(D, &c, e, ne, &u, &v, x)) s = collapse(D, u, v, x, ne, NULL);
    }
    return s;
}

/* Compacts the mesh (when s is VP_OK), hands the kinds back and frees the pass's state. */
static vp_status pass_end(dctx *D, vp_status s, uint8_t **kind)
{
    if (!D->open && !D->vf && !D->kind) return s; /* pass_begin had nothing to do */
    if (!s) s = compact(D);
    if (!s && kind) *kind = D->kind, D->kind = NULL;
    free(D->Q), free(D->stamp), free(D->dead_v), free(D->uni), free(D->flat_skip), free(D->kind), free(D->dead_f);
    vp_cq_free(&D->H);
    if (D->cell) {
        for (size_t i = 0; i < D->ccap; i++) free(D->cell[i].b);
        free(D->cell);
    }
    if (D->vf) {
        for (int32_t v = 0; v < D->np0; v++)
            if (D->vf[v].cap > 0) free(D->vf[v].f);
        free(D->vf);
    }
    free(D->pool), free(D->mv);
    memset(D, 0, sizeof *D);
    return s;
}

static vp_status decimate_pass(vp_mmesh *mm, const int32_t *tg, int max_id, int64_t *count, int flat,
                               const block_lim *lim, uint8_t **kind)
{
    dctx D;
    vp_status s = pass_begin(&D, mm, tg, max_id, count, flat, lim, kind);
    if (!s && D.open) s = pass_run(&D);
    return pass_end(&D, s, kind);
}

/* ---- blocks: the same pass on z-slabs at once ----
 * The faces wholly strictly inside slab j are its own; a face across a slab bound (a straddler)
 * belongs to no slab and is halo in each slab it reaches, with its nodes locked. A slab's changes
 * then stay strictly inside it: a collapse removes a free node (no straddler on it), so the new
 * faces join nodes of its own faces, and a node that moves stays strictly inside. So no slab
 * changes a face another one sees, and the faces a slab's changes can meet are its own and its
 * halo, all in its face grid; its free nodes keep all their faces, so the topological tests see
 * what the whole mesh would. A node strictly inside a slab has all its faces there (own or halo).
 * The slabs are fixed in number, not in threads, so the result does not depend on the machine; the
 * whole-mesh pass after them then works on the seams. Four slabs: with eight, the 1 mm skull's
 * Hausdorff distance after HC went to 3.3 mm (a ridge lying along a slab bound); with four it is
 * 1.67 mm raw and 1.43 mm after HC (1.81 and 1.67 with no slabs). */
#define BLOCKS 4
#define BLOCK_MIN_FACES 300000
static int32_t g_block_min = BLOCK_MIN_FACES;
void vp_mmesh_decimate_set_slab_min(int32_t n) { g_block_min = n < 0 ? 0 : n; }
/* Cost-bounded slab steps (pass_tau) from this many faces, so that surface_decimate's skull takes
 * them too; the bound's factor: surface_decimate's skull raw / after HC at 2, 3 and 4 was 1.78 /
 * 1.44, 1.90 / 1.74 and 1.68 / 1.65 mm (1.67 / 1.43 without), with 8 2.38 / 2.20 (the bound then
 * reaches the largest cost, and the shares alone decide). */
#define BLOCK_MIN_TAU 10000
#define PASS_TAU_F 2

typedef struct {
    vp_mmesh mm;
    int32_t n_halo, n_lock; /* halo faces and locked nodes first */
    int32_t *node;          /* global node of each locked node */
    uint8_t *kind;          /* each node's kind, from the whole mesh's */
} block_mesh;

/* Bounds z[0..BLOCKS] of the slabs at the quantiles of the face centroids' z (z[0], z[BLOCKS]
 * infinite), at 0.37 of a histogram bin, off the round values where lattice nodes lie (a node on a
 * bound is only locked, never wrong). */
static void block_bounds(const vp_mesh *m, double *zb)
{
    enum { NBIN = 8192 };
    double lo = INFINITY, hi = -INFINITY;
    for (int32_t v = 0; v < m->np; v++) lo = mn(lo, m->P[3 * (size_t)v + 2]), hi = mx(hi, m->P[3 * (size_t)v + 2]);
    int64_t *hist = calloc(NBIN, sizeof(int64_t));
    double w = (hi - lo) / NBIN;
    zb[0] = -INFINITY, zb[BLOCKS] = INFINITY;
    for (int j = 1; j < BLOCKS; j++) zb[j] = lo + (hi - lo) * j / BLOCKS + 0.37 * w;
    if (!hist || !(w > 0)) {
        free(hist);
        return;
    }
    for (int32_t f = 0; f < m->nt; f++) {
        const int32_t *t = m->t + 3 * (size_t)f;
        double z = (m->P[3 * (size_t)t[0] + 2] + m->P[3 * (size_t)t[1] + 2] + m->P[3 * (size_t)t[2] + 2]) / 3;
        int b = (int)((z - lo) / w);
        hist[b < 0 ? 0 : b >= NBIN ? NBIN - 1 : b]++;
    }
    int64_t acc = 0;
    for (int b = 0, j = 1; b < NBIN && j < BLOCKS; b++) {
        acc += hist[b];
        while (j < BLOCKS && acc * BLOCKS >= (int64_t)j * m->nt) zb[j++] = lo + (b + 1.37) * w;
    }
    free(hist);
}

/* The slab that owns face t (all its nodes strictly inside it), or -1 for a straddler. */
static int owner(const int8_t *slab, const int32_t *t)
{
    return slab[t[0]] == slab[t[1]] && slab[t[1]] == slab[t[2]] ? slab[t[0]] : -1;
}

/* Slab j's mesh: halo faces, then its own faces, in mesh order; locked nodes (those of the halo),
 * then the others, in mesh order. fown: each face's owner (-1: a straddler); map: a node -> -1
 * array (left so). The faces other slabs own are passed over on their owner byte alone: each slab
 * walks the whole face list five times. */
static vp_status block_build(const vp_mmesh *mm, const uint8_t *kind, const int8_t *fown, const double *zb, int j,
                             int32_t *map, block_mesh *b)
{
    const vp_mesh *m = &mm->m;
    memset(b, 0, sizeof *b);
    vp_mmesh_init(&b->mm);
    int32_t nh = 0, no = 0, nl = 0, nn = 0;
    for (int pass = 0; pass < 2; pass++) {
        int32_t fh = 0, fo = nh, vl = 0, vo = nl;
        for (int32_t f = 0; f < m->nt; f++) {
            int o = fown[f], own = o == j, halo = 0;
            if (o >= 0 && !own) continue;
            const int32_t *t = m->t + 3 * (size_t)f;
            if (o < 0) {
                double z0 = mn(m->P[3 * (size_t)t[0] + 2], mn(m->P[3 * (size_t)t[1] + 2], m->P[3 * (size_t)t[2] + 2]));
                double z1 = mx(m->P[3 * (size_t)t[0] + 2], mx(m->P[3 * (size_t)t[1] + 2], m->P[3 * (size_t)t[2] + 2]));
                halo = z1 >= zb[j] && z0 <= zb[j + 1];
            }
            if (!own && !halo) continue;
            if (!pass) {
                nh += halo, no += own;
                if (halo)
                    for (int k = 0; k < 3; k++)
                        if (map[t[k]] != -2) map[t[k]] = -2, nl++; /* -2: a locked node, counted */
                continue;
            }
            int32_t g = halo ? fh++ : fo++;
            for (int k = 0; k < 3; k++) {
                if (map[t[k]] == -2) b->node[vl] = t[k], map[t[k]] = vl++;
                else if (map[t[k]] == -1) map[t[k]] = vo++;
                b->mm.m.t[3 * (size_t)g + k] = map[t[k]];
            }
            b->mm.side[2 * (size_t)g] = mm->side[2 * (size_t)f], b->mm.side[2 * (size_t)g + 1] = mm->side[2 * (size_t)f + 1];
            if (m->tissue) b->mm.m.tissue[g] = m->tissue[f];
        }
        if (!pass) {
            /* the free nodes: those of own faces not yet counted */
            for (int32_t f = 0; f < m->nt; f++) {
                if (fown[f] != j) continue;
                const int32_t *t = m->t + 3 * (size_t)f;
                for (int k = 0; k < 3; k++)
                    if (map[t[k]] == -1) map[t[k]] = -3, nn++;
            }
            for (int32_t f = 0; f < m->nt; f++) { /* back to -1 for the numbering pass (-2 kept) */
                if (fown[f] != j) continue;
                const int32_t *t = m->t + 3 * (size_t)f;
                for (int k = 0; k < 3; k++)
                    if (map[t[k]] == -3) map[t[k]] = -1;
            }
            vp_status s = vp_mesh_alloc(&b->mm.m, nl + nn, nh + no, m->tissue != NULL);
            b->mm.side = vp_malloc_huge(sizeof(uint16_t) * 2 * ((size_t)(nh + no) + 1));
            b->node = vp_malloc_huge(sizeof(int32_t) * ((size_t)nl + 1));
            b->kind = vp_malloc_huge((size_t)(nl + nn) + 1);
            if (s || !b->mm.side || !b->node || !b->kind) {
                vp_mmesh_free(&b->mm), free(b->node), free(b->kind), b->node = NULL, b->kind = NULL;
                for (int32_t f = 0; f < m->nt; f++)
                    for (int k = 0; k < 3; k++) map[m->t[3 * (size_t)f + k]] = -1;
                return vp_error_set(VP_ERR_MEM, "decimate: out of memory");
            }
            continue;
        }
        /* positions and kinds, then map back to -1 (the nodes of own faces and straddlers) */
        for (int32_t f = 0; f < m->nt; f++) {
            if (fown[f] >= 0 && fown[f] != j) continue;
            const int32_t *t = m->t + 3 * (size_t)f;
            for (int k = 0; k < 3; k++)
                if (map[t[k]] >= 0) {
                    memcpy(b->mm.m.P + 3 * (size_t)map[t[k]], m->P + 3 * (size_t)t[k], sizeof(double) * 3);
                    b->kind[map[t[k]]] = kind[t[k]];
                    map[t[k]] = -1;
                }
        }
    }
    b->n_halo = nh, b->n_lock = nl;
    return VP_OK;
}

/* The cost bound of a quadric pass on slabs: the k-th smallest first cost of the slabs' candidates,
 * k = f times the collapses the targets still ask for (each collapse removes two faces and each
 * face counts for the tissues on its two sides: the sum of the excesses over four). The slabs then
 * take the collapses the whole mesh's error order would take first, each in its own region, and
 * stop where a flat region would be taken further than a curved one (what shares of the targets
 * alone do); the whole-mesh pass after them goes on in the global error order. Costs grow as
 * quadrics add up and each collapse takes three edges, so the slabs do fewer collapses than k. */
static double pass_tau(const vp_mmesh *mm, const dctx *D, const int32_t *tg, int max_id, double f)
{
    int64_t *c = malloc(sizeof(int64_t) * ((size_t)max_id + 1));
    size_t n = 0;
    for (int j = 0; j < BLOCKS; j++) n += vp_cq_size(&D[j].H);
    double *a = malloc(sizeof(double) * (n ? n : 1));
    if (!c || !a || !n) {
        free(c), free(a);
        return 0; /* the whole-mesh pass then does it all */
    }
    count_tissues(mm, 0, max_id, c);
    double need = 0;
    for (int T = 0; T <= max_id; T++)
        if (tg[T] > 0 && c[T] > tg[T]) need += (double)(c[T] - tg[T]);
    size_t i = 0;
    for (int j = 0; j < BLOCKS; j++) {
        for (size_t h = 0; h < D[j].H.n; h++) a[i++] = D[j].H.a[h].cost;
        for (size_t h = 0; h < D[j].H.nrest; h++) a[i++] = D[j].H.rest[h].cost;
    }
    double k = f * need / 4;
    double tau = vp_select_kth(a, n, k < (double)(n - 1) ? (size_t)k : n - 1);
    free(c), free(a);
    return tau;
}

enum { SLAB_ERR = 256 }; /* room for a slab's error message */

/* A slab's pass after pass_begin (st: its status so far, err: room for its message). */
static void slab_run(dctx *D, block_mesh *b, vp_status *st, char *err)
{
    vp_status s = *st;
    if (!s && D->open) s = pass_run(D);
    s = pass_end(D, s, &b->kind);
    if (s && !*st) *st = s, snprintf(err, SLAB_ERR, "%s", vp_error_message());
}

/* One quadric pass (or the flat sweeps) on every slab, in parallel, then the slabs put back
 * together: the straddlers and their nodes as they were, each slab's own faces and free nodes as
 * it left them. Each slab takes its share of the targets (share times the target, in proportion to
 * its own faces) and, when tau_f > 0, stops at the cost bound of pass_tau(tau_f). kind: the nodes'
 * kinds, updated for the merged mesh. */
static vp_status decimate_blocks(vp_mmesh *mm, const int32_t *tg, int max_id, int flat, double share, double tau_f,
                                 uint8_t **kind)
{
    vp_mesh *m = &mm->m;
    double zb[BLOCKS + 1];
    block_bounds(m, zb);
    int8_t *slab = vp_malloc_huge((size_t)m->np + 1), *fown = vp_malloc_huge((size_t)m->nt + 1);
    block_mesh *B = calloc(BLOCKS, sizeof *B);
    int64_t *total = calloc((size_t)max_id + 1, sizeof(int64_t));
    if (!slab || !fown || !B || !total) {
        free(slab), free(fown), free(B), free(total);
        return vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    }
#pragma omp parallel for schedule(static)
    for (int32_t v = 0; v < m->np; v++) {
        double z = m->P[3 * (size_t)v + 2];
        int j = 0;
        while (j < BLOCKS - 1 && z >= zb[j + 1]) j++;
        slab[v] = z > zb[j] && z < zb[j + 1] ? (int8_t)j : -1;
    }
#pragma omp parallel for schedule(static)
    for (int32_t f = 0; f < m->nt; f++) fown[f] = (int8_t)owner(slab, m->t + 3 * (size_t)f);
    /* the targets are shared out over the faces the slabs own (straddlers are left to the end) */
    for (int32_t f = 0; f < m->nt; f++) {
        if (fown[f] >= 0)
            for (int k = 0; k < 2; k++)
                if (mm->side[2 * (size_t)f + k] <= max_id) total[mm->side[2 * (size_t)f + k]]++;
    }
    vp_status st[BLOCKS] = {VP_OK};
    char err[BLOCKS][SLAB_ERR] = {{0}};
    dctx D[BLOCKS];
    block_lim lim[BLOCKS];
    int32_t *tgj[BLOCKS] = {NULL};
    int64_t *cnt[BLOCKS] = {NULL};
    uint8_t *lock[BLOCKS] = {NULL};
    memset(D, 0, sizeof D);
    /* the slabs go to the threads as they come free (next, next_run); idle counts the threads with
     * none left, whose wait at the barrier then runs the batch tests of the slabs still going */
    int next = 0, next_run = 0, idle = 0;
#pragma omp parallel
    {
        int32_t *map = vp_malloc_huge(sizeof(int32_t) * ((size_t)m->np + 1));
        if (map)
            for (int32_t v = 0; v < m->np; v++) map[v] = -1;
        for (int j; (j = __atomic_fetch_add(&next, 1, __ATOMIC_RELAXED)) < BLOCKS;) {
            tgj[j] = malloc(sizeof(int32_t) * ((size_t)max_id + 1));
            cnt[j] = malloc(sizeof(int64_t) * ((size_t)max_id + 1));
            vp_status s = map && tgj[j] && cnt[j] ? block_build(mm, *kind, fown, zb, j, map, &B[j])
                                                  : vp_error_set(VP_ERR_MEM, "decimate: out of memory");
            block_mesh *b = &B[j];
            if (!s && !(lock[j] = vp_calloc_huge((size_t)b->mm.m.np + 1, 1))) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
            if (!s) {
                memset(lock[j], 1, (size_t)b->n_lock);
                count_tissues(&b->mm, b->n_halo, max_id, cnt[j]);
                /* the slab's share of each target, rounded up (the whole-mesh pass takes the rest) */
                for (int T = 0; T <= max_id; T++)
                    tgj[j][T] = tg[T] <= 0 ? 0
                                : flat    ? tg[T]
                                          : (int32_t)mx(4, ceil(share * tg[T] * (double)cnt[j][T] / (double)(total[T] ? total[T] : 1)));
                lim[j] = (block_lim){b->n_halo, lock[j], zb[j], zb[j + 1], INFINITY, &idle};
                s = pass_begin(&D[j], &b->mm, tgj[j], max_id, cnt[j], flat, &lim[j], &b->kind);
            }
            if (s) st[j] = s, snprintf(err[j], sizeof err[j], "%s", vp_error_message());
            /* with no bound to choose from all the slabs, the slab runs at once: a thread that set up a
             * quick slab does not wait at the loop's end for the others to be set up (at 1 mm the
             * setups took 0.07-0.57 s) */
            if (!(tau_f > 0)) slab_run(&D[j], &B[j], &st[j], err[j]);
        }
        free(map);
        if (tau_f > 0) {
#pragma omp barrier
#pragma omp single
            {
                double tau = pass_tau(mm, D, tg, max_id, tau_f);
                for (int j = 0; j < BLOCKS; j++) lim[j].tau = tau;
            }
            for (int j; (j = __atomic_fetch_add(&next_run, 1, __ATOMIC_RELAXED)) < BLOCKS;) slab_run(&D[j], &B[j], &st[j], err[j]);
        }
        __atomic_add_fetch(&idle, 1, __ATOMIC_RELAXED);
    }
    for (int j = 0; j < BLOCKS; j++) free(tgj[j]), free(cnt[j]), free(lock[j]);
    vp_status s = VP_OK;
    for (int j = 0; j < BLOCKS && !s; j++)
        if (st[j]) s = vp_error_set(st[j], "%s", err[j]);
    /* merge: straddler nodes (in mesh order), then each slab's free nodes; straddlers, then own faces */
    int32_t *g2m = s ? NULL : vp_malloc_huge(sizeof(int32_t) * ((size_t)m->np + 1));
    if (!s && !g2m) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    if (!s) {
        for (int32_t v = 0; v < m->np; v++) g2m[v] = -1;
        int32_t np = 0, nt = 0;
        for (int32_t f = 0; f < m->nt; f++) {
            if (fown[f] >= 0) continue;
            const int32_t *t = m->t + 3 * (size_t)f;
            for (int k = 0; k < 3; k++)
                if (g2m[t[k]] < 0) g2m[t[k]] = np++;
            nt++;
        }
        int32_t n_strad_v = np, n_strad_f = nt;
        for (int j = 0; j < BLOCKS; j++) np += B[j].mm.m.np - B[j].n_lock, nt += B[j].mm.m.nt - B[j].n_halo;
        vp_mmesh out;
        vp_mmesh_init(&out);
        s = vp_mesh_alloc(&out.m, np, nt, m->tissue != NULL);
        memcpy(out.m.name, m->name, sizeof out.m.name);
        out.side = s ? NULL : vp_malloc_huge(sizeof(uint16_t) * 2 * ((size_t)nt + 1));
        uint8_t *ok = s ? NULL : vp_malloc_huge((size_t)np + 1);
        if (!s && (!out.side || !ok)) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
        if (!s) {
            int32_t fo = 0;
            for (int32_t f = 0; f < m->nt; f++) {
                if (fown[f] >= 0) continue;
                const int32_t *t = m->t + 3 * (size_t)f;
                for (int k = 0; k < 3; k++) {
                    out.m.t[3 * (size_t)fo + k] = g2m[t[k]];
                    memcpy(out.m.P + 3 * (size_t)g2m[t[k]], m->P + 3 * (size_t)t[k], sizeof(double) * 3);
                    ok[g2m[t[k]]] = (*kind)[t[k]];
                }
                out.side[2 * (size_t)fo] = mm->side[2 * (size_t)f], out.side[2 * (size_t)fo + 1] = mm->side[2 * (size_t)f + 1];
                if (m->tissue) out.m.tissue[fo] = m->tissue[f];
                fo++;
            }
            int32_t vo = n_strad_v;
            for (int j = 0; j < BLOCKS; j++) {
                const block_mesh *b = &B[j];
                int32_t off = vo - b->n_lock;
                memcpy(out.m.P + 3 * (size_t)vo, b->mm.m.P + 3 * (size_t)b->n_lock,
                       sizeof(double) * 3 * (size_t)(b->mm.m.np - b->n_lock));
                memcpy(ok + vo, b->kind + b->n_lock, (size_t)(b->mm.m.np - b->n_lock));
                for (int32_t f = b->n_halo; f < b->mm.m.nt; f++, fo++) {
                    for (int k = 0; k < 3; k++) {
                        int32_t l = b->mm.m.t[3 * (size_t)f + k];
                        out.m.t[3 * (size_t)fo + k] = l < b->n_lock ? g2m[b->node[l]] : off + l;
                    }
                    out.side[2 * (size_t)fo] = b->mm.side[2 * (size_t)f], out.side[2 * (size_t)fo + 1] = b->mm.side[2 * (size_t)f + 1];
                    if (m->tissue) out.m.tissue[fo] = b->mm.m.tissue[f];
                }
                vo += b->mm.m.np - b->n_lock;
            }
            (void)n_strad_f;
            vp_mmesh_free(mm);
            *mm = out;
            free(*kind), *kind = ok, ok = NULL;
        } else
            vp_mmesh_free(&out);
        free(ok);
    }
    for (int j = 0; j < BLOCKS; j++) vp_mmesh_free(&B[j].mm), free(B[j].node), free(B[j].kind);
    free(B), free(slab), free(fown), free(total), free(g2m);
    return s;
}

vp_status vp_mmesh_flatten(vp_mmesh *mm, int64_t *removed)
{
    int max_id = 0;
    for (size_t i = 0; i < 2 * (size_t)mm->m.nt; i++) max_id = mm->side[i] > max_id ? mm->side[i] : max_id;
    int32_t *tg = malloc(sizeof(int32_t) * ((size_t)max_id + 1));
    int64_t *count = malloc(sizeof(int64_t) * ((size_t)max_id + 1));
    if (!tg || !count) {
        free(tg), free(count);
        return vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    }
    for (int T = 0; T <= max_id; T++) tg[T] = 4; /* any tissue may lose faces: the shape does not change */
    int32_t nt0 = mm->m.nt;
    /* the kinds once, for the slabs and the whole mesh */
    uint8_t *kind = vp_malloc_huge((size_t)mm->m.np + 1);
    vp_status s = kind ? vp_mmesh_node_kinds(mm, kind) : vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    /* in slabs first, then the whole mesh for the faces across the slab bounds (and the few
     * collapses the slabs' last sweeps left) */
    double t0 = vp_time_now();
    if (!s && mm->m.nt > g_block_min) s = decimate_blocks(mm, tg, max_id, 1, 1, 0, &kind);
    double t1 = vp_time_now();
    if (!s) s = decimate_pass(mm, tg, max_id, count, 1, NULL, &kind);
    vp_log_debug("decimate: flat stage: %.1f s in slabs, %.1f s whole", t1 - t0, vp_time_now() - t1);
    if (removed) *removed = nt0 - mm->m.nt;
    free(tg), free(count), free(kind);
    return s;
}

/* Passes to 2^k times the targets for k = 3, 2, 1, 0: each pass starts from fresh quadrics and
 * revives the collapses the previous one refused, which lowers the largest deviation. 1 mm
 * head-phantom skull (marching tetrahedra, 1.56 M faces) at 3000 faces, Hausdorff raw / after HC x2:
 * 1 pass 3.4 mm; 3 passes 2.12 / 1.98; 4 passes 1.81 / 1.67; 5 passes 1.95 / 1.64; 7 passes
 * 2.27 / 2.13: the largest deviation depends on the collapse order by +-0.3 mm. */
#define DECIMATE_PASSES 4
vp_status vp_mmesh_decimate(vp_mmesh *mm, const int32_t *target_nt, int max_id, vp_decimate_report *rep)
{
    if (max_id < 0 || max_id > UINT16_MAX) return vp_error_set(VP_ERR_ARG, "decimate: tissue ids up to %d", max_id);
    vp_decimate_report r = {min_quality(&mm->m), 0, mm->m.nt, mm->m.nt};
    int64_t *count = malloc(sizeof(int64_t) * (size_t)(max_id + 1)), *count0 = malloc(sizeof(int64_t) * (size_t)(max_id + 1));
    int32_t *tg = malloc(sizeof(int32_t) * (size_t)(max_id + 1));
    if (!count || !count0 || !tg) {
        free(count), free(count0), free(tg);
        return vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    }
    count_tissues(mm, 0, max_id, count0);
    uint8_t *kind = vp_malloc_huge((size_t)mm->m.np + 1); /* the kinds once, for every pass */
    vp_status s = kind ? vp_mmesh_node_kinds(mm, kind) : vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    for (int k = DECIMATE_PASSES - 1; k >= 0 && !s; k--) {
        int work = 0;
        count_tissues(mm, 0, max_id, count);
        for (int T = 0; T <= max_id; T++) {
            int32_t t = target_nt[T];
            tg[T] = t > 0 ? (t < 4 ? 4 : t) << k : 0;
            work |= tg[T] > 0 && count[T] > (k > 0 ? 2 * (int64_t)tg[T] : tg[T]);
        }
        double t0 = vp_time_now();
        if (work && k == DECIMATE_PASSES - 1) s = decimate_pass(mm, tg, max_id, count, 1, NULL, &kind);
        double t1 = vp_time_now();
        if (!s && work && k == DECIMATE_PASSES - 1 && mm->m.nt > g_block_min) {
            /* the slabs take each tissue to twice the first pass's target, each to its share: the
             * shares do not follow the error (a curved slab gives up as many faces as a flat one),
             * so the last half is left to the error order (all of it in the slabs: the HC skull of
             * surface_decimate ends 8.5 mm from the original instead of 1.4 mm; with 1.25 and 1.5
             * times the targets, 4.5 and 2.0 mm) */
            s = decimate_blocks(mm, tg, max_id, 0, 2, 0, &kind);
        }
        /* the later passes: the collapses under the cost bound in the slabs, the rest on the whole
         * mesh (the first pass's whole-mesh part stays whole: with a bounded slab step there too,
         * the raw skull of surface_decimate went to 1.9-2.3 mm, bound factors 2-4) */
        if (!s && work && k < DECIMATE_PASSES - 1 && mm->m.nt > BLOCK_MIN_TAU)
            s = decimate_blocks(mm, tg, max_id, 0, 1, PASS_TAU_F, &kind);
        double t2 = vp_time_now();
        if (!s && work) s = decimate_pass(mm, tg, max_id, count, 0, NULL, &kind);
        if (work)
            vp_log_debug("decimate: pass to %dx the targets: %.1f s flat, %.1f s in slabs, %.1f s whole, %d faces left",
                         1 << k, t1 - t0, t2 - t1, vp_time_now() - t2, mm->m.nt);
    }
    if (!s && vp_log_get_level() >= VP_LOG_DEBUG) {
        count_tissues(mm, 0, max_id, count);
        for (int T = 0; T <= max_id; T++)
            if (count0[T] > 0)
                vp_log_debug("decimate: tissue %d: %lld -> %lld faces (target %d)", T, (long long)count0[T],
                             (long long)count[T], target_nt[T]);
    }
    free(count), free(count0), free(tg), free(kind);
    r.nt_after = mm->m.nt;
    r.q_min_after = min_quality(&mm->m);
    if (!s && rep) *rep = r;
    return s;
}
