/* Internal to the decimator (surface/decimate_*.c and mmesh_decimate.c; not installed): the state
 * of one pass (dctx), the face grid's cells, the crossing query, the hot helpers every part calls
 * (static inline, so that splitting the decimator into files costs no call in its inner loops) and
 * the functions one part gives another. The parts:
 *   decimate_quadric.c   quadrics (Garland & Heckbert 1997) and the placement under the junction rule
 *   decimate_ring.c      rings, junction edges, fan quality
 *   decimate_grid.c      the hashed face grid (live faces by cell, with their float boxes)
 *   decimate_query.c     the crossing query of a collapse's new star against the face grid
 *   decimate_collapse.c  the tests of a collapse (link condition, topology, flips, quality,
 *                        clearance) and the collapse itself (rewire, grid and queue updates)
 *   decimate_flat.c      the exact flat stage (flat regions and straight creases)
 *   decimate_queue.c     the quadric pass: candidates in heap order, one by one or in batches
 *   decimate_pass.c      a pass's lifecycle: set-up, run, compaction, tear-down
 *   decimate_slab.c      the same pass on four z-slabs at once
 *   mmesh_decimate.c     the public entries vp_mmesh_flatten and vp_mmesh_decimate */
#ifndef VP_SURFACE_DECIMATE_INTERNAL_H
#define VP_SURFACE_DECIMATE_INTERNAL_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "cand_queue.h"
#include "mesh_topology.h"
#include "vp_surface.h"
#include "vp_vec3.h"

/* A node's faces. A negative cap marks a list in the pass's shared pool (vp_dec_pass_begin: one
 * allocation instead of one per node, millions of them); it moves to its own block when it grows
 * (fl_add). */
typedef struct {
    int32_t *f;
    int32_t n, cap;
} flist;

/* The faces in a face-grid cell, with their boxes when they entered the grid (rounded outwards), as
 * seven arrays in one block (min x, y, z, max x, y, z, then the face ids): the crossing queries test
 * a cell's boxes against the query box in a loop the compiler vectorises, and read nothing else of
 * the faces outside it (the scan of a cell's entries is a large part of a query). */
typedef struct {
    uint64_t key; /* the cell's hash key, UINT64_MAX in an empty slot of the table */
    float *b;     /* b[a * cap + i]: coordinate a (0-2 min, 3-5 max) of entry i; the ids follow at b + 6 cap */
    int32_t n, cap;
} clist;

/* A face of a collapse's star and the cells it was in before the collapse (vp_dec_do_collapse). */
typedef struct {
    int32_t f;
    int64_t c0[3], c1[3];
} moved_face;

/* The state of one pass over a mesh (the whole mesh, or one slab's). */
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
    uint8_t *flat_skip; /* per node, in the flat sweeps: fails the plane test (vp_dec_flat_sweep) */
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
    moved_face *mv;              /* vp_dec_do_collapse's scratch */
    size_t mv_cap;
    int32_t np0, alive, next_rebuild;
    int flat;
    int batch; /* candidates tested at once in the batched quadric passes (vp_decimate_opts) */
    double err2; /* a collapse's quadric error per unit of quadric area at most this (mm^2); 0: no bound */
} dctx;

/* A block of the mesh decimated on its own, beside the others (vp_dec_blocks): its first n_halo
 * faces are halo (not counted, never changed), lock marks the nodes that must neither move nor go,
 * a node that moves must stay strictly between z0 and z1, and no collapse costs more than tau. */
typedef struct block_lim {
    int32_t n_halo;
    const uint8_t *lock;
    double z0, z1, tau;
    const int *idle; /* threads of the slabs' loop with no slab left (NULL: none can help) */
} block_lim;

/* Most faces on one edge, and most nodes in one ring, that the tests take (more: refused). */
#define EDGE_MAX 16
#define RING_MAX 256

/* The quality floor: a collapse may make a face below it only when the star is already worse. */
#ifndef VP_DECIMATE_QFLOOR
#define VP_DECIMATE_QFLOOR 0.2
#endif

/* The vp_dec_* functions below are the decimator's own: hidden from libvoxphantom's exports (as
 * when they were static in one file), so calls between the parts stay direct. */
#pragma GCC visibility push(hidden)

/* ---- hot helpers ---- */

/* fmin/fmax are library calls (NaN rules), too slow for the box tests */
static inline double mn(double a, double b) { return a < b ? a : b; }
static inline double mx(double a, double b) { return a > b ? a : b; }
static inline int has_node(const int32_t *t, int32_t n) { return t[0] == n || t[1] == n || t[2] == n; }
static inline int has_tissue(const uint16_t *s, int T) { return s[0] == T || s[1] == T; }
static inline const int32_t *tri(const dctx *D, int32_t f) { return D->m->t + 3 * (size_t)f; }
static inline double *pos(const dctx *D, int32_t n) { return D->m->P + 3 * (size_t)n; }

static inline int in_list(const int32_t *a, int n, int32_t x)
{
    for (int i = 0; i < n; i++)
        if (a[i] == x) return 1;
    return 0;
}

/* The node after n in face t (n one of its nodes). */
static inline int32_t follows(const int32_t *t, int32_t n) { return t[0] == n ? t[1] : t[1] == n ? t[2] : t[0]; }

/* Faces on edge (u, v), into out (up to cap); returns the count. */
static inline int edge_faces(const dctx *D, int32_t u, int32_t v, int32_t *out, int cap)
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

/* The side pair of every face of u and of v when they all have the same one, else NULL. */
static inline const uint16_t *one_pair(const dctx *D, int32_t u, int32_t v)
{
    const uint16_t *su = D->side + 2 * (size_t)D->vf[u].f[0], *sv = D->side + 2 * (size_t)D->vf[v].f[0];
    return D->uni[u] && D->uni[v] && su[0] == sv[0] && su[1] == sv[1] ? su : NULL;
}

/* Removing faces e[0..ne) of node n is allowed by the targets: every tissue on their sides is
 * untargeted or above target, and at least one of them is targeted. (One face tells when all of
 * n's faces have one side pair.) */
static inline int targets_allow(const dctx *D, const int32_t *e, int ne, int32_t n)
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

/* Do faces f and g (sides sf, sg; unit normals nf, ng) fold a tissue's surface onto itself, the
 * dihedral angle of a tissue on both under 10 deg? Gmsh rejects such nearly overlapping facets, and
 * the crossing test does not see them (the two faces only touch). */
static inline int folds(const uint16_t *sf, const double *nf, const uint16_t *sg, const double *ng)
{
    for (int s = 0; s < 2; s++) {
        int T = sf[s];
        if (T == 0 || !has_tissue(sg, T)) continue;
        double o = (s == 0) == (sg[0] == T) ? 1 : -1; /* T's own orientation of both */
        if (o * (nf[0] * ng[0] + nf[1] * ng[1] + nf[2] * ng[2]) < -0.985) return 1;
    }
    return 0;
}

/* ---- face grid cells (decimate_grid.c) ---- */

static inline int32_t *cl_face(const clist *l) { return (int32_t *)(l->b + 6 * (size_t)l->cap); }
/* A face's entry in a cell list: its id, or ~id (negative) when its box covers more cells than one
 * (the query's cell_hits then needs to know in which of them a query meets it). */
static inline int32_t cl_entry_face(int32_t e) { return e < 0 ? ~e : e; }

static inline uint64_t cell_key(int64_t x, int64_t y, int64_t z)
{
    return ((uint64_t)(x & 0x1fffff) << 42) | ((uint64_t)(y & 0x1fffff) << 21) | (uint64_t)(z & 0x1fffff);
}

/* The slot where the search for key starts (the cell's own slot, mostly: the table is at most half full). */
static inline size_t cell_slot_first(size_t cap, uint64_t key) { return (key * 0x9e3779b97f4a7c15ull) >> 17 & (cap - 1); }

static inline size_t cell_slot(const clist *cell, size_t cap, uint64_t key)
{
    size_t i = cell_slot_first(cap, key);
    while (cell[i].key != UINT64_MAX && cell[i].key != key) i = (i + 1) & (cap - 1);
    return i;
}

/* The cell of key, made when missing if create is set (then D is changed: never in a query). */
static inline clist *cell_get(const dctx *D, uint64_t key, int create)
{
    clist *l = &D->cell[cell_slot(D->cell, D->ccap, key)];
    if (l->key == UINT64_MAX) {
        if (!create) return NULL;
        l->key = key;
    }
    return l;
}

/* The cell along axis a of coordinate x: floor((x - lo) / h) with the reciprocal of h and the floor
 * in integers (no library call; the coordinates are finite, the cells far within int64). Any
 * rounding of the product will do, the same for every face and query. */
static inline int64_t cell_of(const dctx *D, double x, int a)
{
    double t = (x - D->lo[a]) * D->ih;
    int64_t i = (int64_t)t;
    return i - (t < (double)i);
}

/* The box d (min x, y, z, max x, y, z) rounded outwards to float. */
static inline void box_to_float(const double *d, float *b)
{
    for (int a = 0; a < 3; a++) b[a] = vp_float_down(d[a]), b[3 + a] = vp_float_up(d[3 + a]);
}

/* Face f's box rounded outwards to float (b: min x, y, z, max x, y, z) and the cells it covers:
 * the cells follow the float box, so that a point of it lies in one of them (the query's cell_hits). */
static inline void face_cells(const dctx *D, int32_t f, float b[6], int64_t c0[3], int64_t c1[3])
{
    const int32_t *t = tri(D, f);
    const double *V[3] = {pos(D, t[0]), pos(D, t[1]), pos(D, t[2])};
    double d[6];
    for (int a = 0; a < 3; a++) d[a] = mn(V[0][a], mn(V[1][a], V[2][a])), d[3 + a] = mx(V[0][a], mx(V[1][a], V[2][a]));
    box_to_float(d, b);
    for (int a = 0; a < 3; a++) c0[a] = cell_of(D, b[a], a), c1[a] = cell_of(D, b[3 + a], a);
}

clist *vp_dec_cells_new(size_t cap);
int vp_dec_grid_put(dctx *D, int32_t f, const float b[6], const int64_t c0[3], const int64_t c1[3]);
int vp_dec_grid_add(dctx *D, int32_t f);
void vp_dec_grid_edit(dctx *D, int32_t f, const int64_t c0[3], const int64_t c1[3], const float *b);
vp_status vp_dec_grid_keep(dctx *D);

/* ---- the crossing query (decimate_query.c) ---- */

enum { QUERY_MOVED = 96, QUERY_MOVED_PAD = QUERY_MOVED + 4, QUERY_CELLS = 128, QUERY_HITS = 512 };

/* A crossing query of the face grid: does a moved face of a collapse's new star cross or come near
 * (vp_tris_near) a live face not on u or v, or fold a tissue's surface across its link edge? It
 * goes in three steps, so that the collapse's other tests run while its cells load:
 * vp_dec_query_begin (the moved faces and the cells under them, whose slots in the cell table it
 * prefetches), vp_dec_query_lists (the cells' lists, the first line of whose entries it prefetches)
 * and vp_dec_query_cross. The moved faces: their boxes grown by the clearance (fs), normals as
 * vp_tris_near_n takes them (pn), the planes' offsets pn.x (pd) and the normals' lengths (pl), their
 * nodes (fa), their ids (ff) and their index in the star (idx). */
typedef struct {
    double pn[QUERY_MOVED][3], pd[QUERY_MOVED], pl[QUERY_MOVED];
    /* the boxes rounded outwards to float, by coordinate (fs[a][k]: coordinate a of face k's), and
     * past the last face boxes that meet nothing: the faces' boxes are tested against them four at a
     * time, and the query's cells are those under them */
    float fs[6][QUERY_MOVED_PAD];
    float qb[6]; /* the box of them all, rounded outwards to float */
    int32_t fa[QUERY_MOVED][3], ff[QUERY_MOVED]; /* nodes (v as u) and face ids */
    int idx[QUERY_MOVED], nm;
    /* the cells under the moved faces, each once (full: they outnumber the list, and the query
     * walks them again in batches) */
    uint64_t keys[QUERY_CELLS];
    int64_t cc[QUERY_CELLS][3];
    const clist *cl[QUERY_CELLS];
    int nk, full;
} query;

/* The query of the new star S[0..ns) (nodes sa, v as u; normals sn of lengths sl; moved marks the
 * faces that move) and its cells; prefetches their slots in the cell table. */
void vp_dec_query_begin(const dctx *D, query *q, const double *const (*S)[3], const int32_t *sf, const int32_t (*sa)[3],
                        const double (*sn)[3], const double *sl, const uint8_t *moved, int ns);
/* The lists of q's cells, their entries prefetched. */
void vp_dec_query_lists(const dctx *D, query *q);
/* 1 when a moved face crosses, comes near or folds onto a face of the grid not on u or v. */
int vp_dec_query_cross(const dctx *D, query *q, const double *const (*S)[3], int32_t u, int32_t v);

/* ---- quadrics and placement (decimate_quadric.c) ---- */

/* q: a11 a12 a13 a14 a22 a23 a24 a33 a34 a44 of the symmetric 4x4 form, added to */
void vp_dec_face_plane_quadric(const double *a, const double *b, const double *c, double *q);
void vp_dec_edge_line_quadric(const double *a, const double *b, double *q);
/* How (a, b) may collapse under the junction rule (keep, gone, the point x and its cost); 0 when never. */
int vp_dec_plan(const dctx *D, int32_t a, int32_t b, int32_t *keep, int32_t *gone, double *x, double *cost);

/* ---- rings and junctions (decimate_ring.c) ---- */

int vp_dec_is_junction(const dctx *D, int32_t u, int32_t v);
/* Node set around n (excluding n) over the faces with tissue T on a side (T's own surface), or
 * over all its faces when T < 0, into out; returns the count (max cap). */
int vp_dec_ring_tissue(const dctx *D, int32_t n, int T, int32_t *out, int cap);
static inline int vp_dec_ring(const dctx *D, int32_t n, int32_t *out, int cap)
{
    return vp_dec_ring_tissue(D, n, -1, out, cap);
}
/* The same node set as vp_dec_ring, in another order (faster for a regular node). */
int vp_dec_ring_set(const dctx *D, int32_t n, int32_t *out, int cap);
/* The worst quality of n's faces. */
double vp_dec_fan_quality(const dctx *D, int32_t n);

/* ---- a collapse (decimate_collapse.c) ---- */

/* The topological tests of collapsing v into u (faces e[0..ne) on the edge). */
int vp_dec_topology_ok(const dctx *D, int32_t u, int32_t v, const int32_t *e, int ne);
/* All the tests a collapse of v into u at x must pass, past the targets. */
int vp_dec_collapse_ok(const dctx *D, int32_t u, int32_t v, const double *x, const int32_t *e, int ne);
/* The faces of v go to u, the faces on the edge die; -1 when out of memory. */
int vp_dec_rewire(dctx *D, int32_t u, int32_t v);
/* The quadric pass's collapse: rewire, the new point and quadric, grid and queue updated. */
int vp_dec_do_collapse(dctx *D, int32_t u, int32_t v, const double *x);

/* ---- the passes ---- */

/* decimate_flat.c: the flat sweeps of a pass until one removes less than 1 % of the faces. */
vp_status vp_dec_flat_run(dctx *D);
/* decimate_queue.c: edge (u, v) into the queue when the targets and the junction rule allow it
 * (-1: out of memory), and the quadric pass itself. */
int vp_dec_push_edge(dctx *D, int32_t u, int32_t v);
vp_status vp_dec_quadric_run(dctx *D);
/* decimate_pass.c: count[T], T = 0..max_id, the faces from face `from` on with T on a side; a
 * pass's three steps (decimate_pass.c says what each does) and the three in a row on the whole mesh. */
void vp_dec_count_tissues(const vp_mmesh *mm, int32_t from, int max_id, int64_t *count);
vp_status vp_dec_pass_begin(dctx *D, vp_mmesh *mm, const int32_t *tg, int max_id, int64_t *count, int flat,
                            const block_lim *lim, const vp_decimate_opts *o, uint8_t **kind);
vp_status vp_dec_pass_run(dctx *D);
vp_status vp_dec_pass_end(dctx *D, vp_status s, uint8_t **kind);
vp_status vp_dec_pass(vp_mmesh *mm, const int32_t *tg, int max_id, int64_t *count, int flat, const vp_decimate_opts *o,
                      uint8_t **kind);
/* decimate_slab.c: one pass (or the flat sweeps) on four z-slabs in parallel, then put together. */
vp_status vp_dec_blocks(vp_mmesh *mm, const int32_t *tg, int max_id, int flat, double share, double tau_f,
                        const vp_decimate_opts *o, uint8_t **kind);

#pragma GCC visibility pop

#endif
