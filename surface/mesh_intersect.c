/* Geometric queries on triangle meshes: crossing face pairs (self and between meshes) over a
 * uniform grid of cells kept as sorted (cell, face) pairs, ray parity point-in-mesh with the
 * Moller-Trumbore ray-triangle test (study Eqs. 2.17-2.21), and the Hausdorff distance. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_topology.h"
#include "vp_surface.h"
#include "vp_vec3.h"

/* fmax is a library call (its NaN rules), a visible cost in the tests below, whose arguments are
 * never NaN */
static inline double dmax(double a, double b) { return a > b ? a : b; }

/* Moller-Trumbore: ray o + s d hits triangle (a,b,c) at s with barycentrics (u,v); 0 when
 * parallel. */
static int mt_hit(const double *o, const double *d, const double *a, const double *b, const double *c, double *s,
                  double *u, double *v)
{
    double e1[3], e2[3], pv[3], tv[3], qv[3];
    vp_v3_sub(b, a, e1), vp_v3_sub(c, a, e2);
    vp_v3_cross(d, e2, pv);
    double det = vp_v3_dot(e1, pv);
    double scale = sqrt(vp_v3_dot(e1, e1) * vp_v3_dot(e2, e2) * vp_v3_dot(d, d));
    if (fabs(det) <= 1e-12 * scale) return 0;
    double inv = 1.0 / det;
    vp_v3_sub(o, a, tv);
    *u = vp_v3_dot(tv, pv) * inv;
    vp_v3_cross(tv, e1, qv);
    *v = vp_v3_dot(d, qv) * inv;
    *s = vp_v3_dot(e2, qv) * inv;
    return 1;
}

static int same_point(const double *a, const double *b) { return a[0] == b[0] && a[1] == b[1] && a[2] == b[2]; }

/* Segment p->q crosses the interior of triangle (a,b,c) strictly. Never when p or q is a node of the
 * triangle: the segment then meets the plane only there, or lies in it (edge_in_face's case). The
 * Moller-Trumbore test does not see that when the other end is within about 1e-9 of the plane: the
 * rounding of the shared node's distance to it then puts the hit anywhere on the segment and near
 * the node, inside or outside the triangle depending on the order of its nodes (a pair touching
 * at one node counted as a crossing in one tissue's orientation of the faces and not in the
 * other's). */
static int seg_crosses(const double *p, const double *q, const double *a, const double *b, const double *c)
{
    if (same_point(p, a) || same_point(p, b) || same_point(p, c) || same_point(q, a) || same_point(q, b) ||
        same_point(q, c))
        return 0;
    const double eps = 1e-9;
    double d[3], s, u, v;
    vp_v3_sub(q, p, d);
    if (!mt_hit(p, d, a, b, c, &s, &u, &v)) return 0;
    return s > eps && s < 1 - eps && u > eps && v > eps && u + v < 1 - eps;
}

/* Some node of B strictly above and some strictly below A's plane, "strictly" meaning farther than
 * 1e-10 of the triangles' size: nodes on the lattice of 1/12 voxel (marching tetrahedra) are not
 * exact in binary, and an edge lying in the other face's plane up to rounding must not count. */
static int straddles(const double *const A[3], const double *const B[3])
{
    double e1[3], e2[3], n[3];
    vp_v3_sub(A[1], A[0], e1), vp_v3_sub(A[2], A[0], e2);
    vp_v3_cross(e1, e2, n);
    double l = 0;
    for (int k = 0; k < 3; k++) {
        double d[3];
        vp_v3_sub(B[k], A[0], d);
        l = dmax(l, vp_v3_dot(d, d));
    }
    double tol = 1e-10 * sqrt(vp_v3_dot(n, n) * dmax(l, dmax(vp_v3_dot(e1, e1), vp_v3_dot(e2, e2))));
    int pos = 0, neg = 0;
    for (int k = 0; k < 3; k++) {
        double d[3];
        vp_v3_sub(B[k], A[0], d);
        double x = vp_v3_dot(n, d);
        pos |= x > tol, neg |= x < -tol;
    }
    return pos && neg;
}

/* Orientation of (p, q, r) in the plane of axes (a, b), 0 within tol. */
static int orient2(const double *p, const double *q, const double *r, int a, int b, double tol)
{
    double o = (q[a] - p[a]) * (r[b] - p[b]) - (q[b] - p[b]) * (r[a] - p[a]);
    return o > tol ? 1 : o < -tol ? -1 : 0;
}

/* Dominant axis of n and the two others, for projecting a plane onto a coordinate plane. */
static void plane_axes(const double n[3], int *a, int *b)
{
    int w = fabs(n[0]) > fabs(n[1]) ? (fabs(n[0]) > fabs(n[2]) ? 0 : 2) : (fabs(n[1]) > fabs(n[2]) ? 1 : 2);
    *a = (w + 1) % 3, *b = (w + 2) % 3;
}

/* Point x strictly inside triangle T, in the projection (a, b). */
static int inside2(const double *const T[3], const double *x, int a, int b, double tol)
{
    int turn = orient2(T[0], T[1], T[2], a, b, tol);
    return turn && orient2(T[0], T[1], x, a, b, tol) == turn && orient2(T[1], T[2], x, a, b, tol) == turn &&
           orient2(T[2], T[0], x, a, b, tol) == turn;
}

/* Segment p-q, lying in T's plane, meets T's interior: it properly crosses an edge of T, or an end
 * or its midpoint lies strictly inside T. A segment along an edge of T, or leaving T's node to the
 * outside, does not. */
static int seg_in_plane_hits(const double *p, const double *q, const double *const T[3], const double n[3])
{
    int a, b;
    plane_axes(n, &a, &b);
    double l = 0;
    for (int k = 0; k < 3; k++)
        for (int c = 0; c < 3; c++) l = dmax(l, dmax(fabs(T[k][c] - p[c]), fabs(q[c] - p[c])));
    double tol = 1e-10 * l * l;
    for (int j = 0; j < 3; j++) {
        const double *r = T[j], *s = T[(j + 1) % 3];
        if (orient2(p, q, r, a, b, tol) * orient2(p, q, s, a, b, tol) < 0 &&
            orient2(r, s, p, a, b, tol) * orient2(r, s, q, a, b, tol) < 0)
            return 1;
    }
    double mid[3] = {(p[0] + q[0]) / 2, (p[1] + q[1]) / 2, (p[2] + q[2]) / 2};
    return inside2(T, p, a, b, tol) || inside2(T, q, a, b, tol) || inside2(T, mid, a, b, tol);
}

/* Node x within the tolerance of straddles of T's plane (normal n = e1 x e2 of T). */
static int on_plane(const double *const T[3], const double n[3], const double *x)
{
    double d[3], e1[3], e2[3];
    vp_v3_sub(x, T[0], d), vp_v3_sub(T[1], T[0], e1), vp_v3_sub(T[2], T[0], e2);
    double l = dmax(vp_v3_dot(d, d), dmax(vp_v3_dot(e1, e1), vp_v3_dot(e2, e2)));
    return fabs(vp_v3_dot(n, d)) <= 1e-10 * sqrt(vp_v3_dot(n, n) * l);
}

/* An edge of B lying in A's plane that meets A's interior: the faces touch along a line inside
 * A, which is no crossing in the strict sense but a self-contact that TetGen (gmsh -3) rejects
 * as a segment-facet intersection, and which decimation can make where a thin sheet folds. */
static int edge_in_face(const double *const A[3], const double *const B[3])
{
    double e1[3], e2[3], n[3];
    vp_v3_sub(A[1], A[0], e1), vp_v3_sub(A[2], A[0], e2);
    vp_v3_cross(e1, e2, n);
    int on[3];
    for (int k = 0; k < 3; k++) on[k] = on_plane(A, n, B[k]);
    for (int k = 0; k < 3; k++)
        if (on[k] && on[(k + 1) % 3] && seg_in_plane_hits(B[k], B[(k + 1) % 3], A, n)) return 1;
    return 0;
}

/* The nodes of B that are not nodes of A all on one side of A's plane, farther than 100 times the
 * tolerances of on_plane and straddles (and at least one such node). Then B meets A's plane only in
 * the shared nodes, a node or an edge of A: no edge of B lies in A's plane but that shared edge (on
 * A's border), B does not straddle the plane, and B's interior is too far from it for an edge of A
 * to meet it in B's plane; so the pair neither crosses nor touches inside. Most pairs the face grids
 * offer are neighbours sharing a node or an edge, and end here at the cost of one normal and three
 * dot products (the full test was a quarter of the decimation time). */
static int tris_apart(const double *const A[3], const double *const B[3])
{
    double e1[3], e2[3], n[3], d[3], x[3], l = 0;
    vp_v3_sub(A[1], A[0], e1), vp_v3_sub(A[2], A[0], e2);
    vp_v3_cross(e1, e2, n);
    int own[3], nown = 0;
    for (int k = 0; k < 3; k++) {
        own[k] = !same_point(B[k], A[0]) && !same_point(B[k], A[1]) && !same_point(B[k], A[2]);
        nown += own[k];
        vp_v3_sub(B[k], A[0], d), x[k] = vp_v3_dot(n, d), l = dmax(l, vp_v3_dot(d, d));
    }
    if (!nown) return 0;
    double tol = 1e-8 * sqrt(vp_v3_dot(n, n) * dmax(l, dmax(vp_v3_dot(e1, e1), vp_v3_dot(e2, e2))));
    int pos = 0, neg = 0;
    for (int k = 0; k < 3; k++)
        if (own[k]) pos += x[k] > tol, neg += x[k] < -tol;
    return pos == nown || neg == nown;
}

/* An edge of one face passing through the other (both straddling each other's plane). */
static int edges_cross(const double *const A[3], const double *const B[3])
{
    for (int k = 0; k < 3; k++) {
        if (seg_crosses(A[k], A[(k + 1) % 3], B[0], B[1], B[2])) return 1;
        if (seg_crosses(B[k], B[(k + 1) % 3], A[0], A[1], A[2])) return 1;
    }
    return 0;
}

int vp_tris_cross(const double *const A[3], const double *const B[3])
{
    if (tris_apart(A, B) || tris_apart(B, A)) return 0;
    /* in-plane contact (coplanar faces included: their overlap always puts an edge of one in the
     * other's interior or crossing its edges) */
    if (edge_in_face(A, B) || edge_in_face(B, A)) return 1;
    /* a crossing edge has its ends strictly on both sides of the other face's plane, so each face
     * straddles the other's plane */
    if (!straddles(A, B) || !straddles(B, A)) return 0;
    return edges_cross(A, B);
}

/* vp_tris_cross of the pair in any of the four orientations, each test made once where the
 * orientation cannot change its answer: reversing a face negates its normal exactly (the same
 * products, subtracted the other way round) and keeps its first node, so tris_apart and
 * straddles give the same answer; the in-plane and edge tests start from other nodes and can
 * differ in floating point for a pair that only touches. */
int vp_tris_cross_any(const double *const A[3], const double *const B[3])
{
    if (tris_apart(A, B) || tris_apart(B, A)) return 0;
    const double *Ar[3] = {A[0], A[2], A[1]}, *Br[3] = {B[0], B[2], B[1]};
    const double *const *As[4] = {A, Ar, A, Ar}, *const *Bs[4] = {B, B, Br, Br};
    for (int o = 0; o < 4; o++)
        if (edge_in_face(As[o], Bs[o]) || edge_in_face(Bs[o], As[o])) return 1;
    if (!straddles(A, B) || !straddles(B, A)) return 0;
    for (int o = 0; o < 4; o++)
        if (edges_cross(As[o], Bs[o])) return 1;
    return 0;
}

typedef struct {
    const vp_mesh *const *m; /* nm meshes; global face f belongs to mesh fm[f], local face f - off[fm[f]] */
    int nm;
    int32_t *off, nt;
    uint16_t *fm;
    float *box; /* 6 per face: min xyz, max xyz */
    double lo[3], h;
    int64_t dim[3];
    uint64_t *key;
    int64_t *face;
    size_t npair;
} face_grid;

static const double *node(const face_grid *G, int32_t f, int k)
{
    const vp_mesh *m = G->m[G->fm[f]];
    int32_t g = f - G->off[G->fm[f]];
    return m->P + 3 * (size_t)m->t[3 * (size_t)g + k];
}

static void grid_free(face_grid *G) { free(G->box), free(G->key), free(G->face), free(G->off), free(G->fm); }

static vp_status grid_build(face_grid *G, const vp_mesh *const *ms, int nm, double h_factor)
{
    memset(G, 0, sizeof *G);
    G->m = ms, G->nm = nm;
    G->off = malloc(sizeof(int32_t) * (size_t)(nm + 1));
    if (!G->off) return vp_error_set(VP_ERR_MEM, "mesh: out of memory");
    int64_t tot = 0;
    for (int i = 0; i < nm; i++) G->off[i] = (int32_t)tot, tot += ms[i]->nt;
    if (tot > INT32_MAX) return vp_error_set(VP_ERR_MEM, "mesh: too many faces");
    G->off[nm] = G->nt = (int32_t)tot;
    G->box = malloc(sizeof(float) * 6 * (size_t)(G->nt ? G->nt : 1));
    G->fm = malloc(sizeof(uint16_t) * (size_t)(G->nt ? G->nt : 1));
    if (!G->box || !G->fm) return vp_error_set(VP_ERR_MEM, "mesh: out of memory");
    for (int i = 0; i < nm; i++)
        for (int32_t f = G->off[i]; f < G->off[i + 1]; f++) G->fm[f] = (uint16_t)i;
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, elen = 0;
    for (int32_t f = 0; f < G->nt; f++) {
        float *bx = G->box + 6 * (size_t)f;
        for (int a2 = 0; a2 < 3; a2++) bx[a2] = INFINITY, bx[3 + a2] = -INFINITY;
        for (int k = 0; k < 3; k++) {
            const double *p = node(G, f, k);
            for (int a2 = 0; a2 < 3; a2++) {
                if (p[a2] < bx[a2]) bx[a2] = (float)p[a2];
                if (p[a2] > bx[3 + a2]) bx[3 + a2] = (float)p[a2];
                if (p[a2] < lo[a2]) lo[a2] = p[a2];
                if (p[a2] > hi[a2]) hi[a2] = p[a2];
            }
        }
        for (int a2 = 0; a2 < 3; a2++) { /* float rounding must not shrink the box */
            bx[a2] = nextafterf(bx[a2], -INFINITY);
            bx[3 + a2] = nextafterf(bx[3 + a2], INFINITY);
        }
        elen += (bx[3] - bx[0]) + (bx[4] - bx[1]) + (bx[5] - bx[2]);
    }
    if (!G->nt) return VP_OK;
    elen /= 3.0 * G->nt;
    double ext = fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2]));
    G->h = fmax(h_factor * elen, ext / 2000.0);
    if (!(G->h > 0)) G->h = 1;
    for (int a2 = 0; a2 < 3; a2++) {
        G->lo[a2] = lo[a2];
        G->dim[a2] = (int64_t)((hi[a2] - lo[a2]) / G->h) + 1;
    }
    /* count then fill (cell, face) pairs */
    size_t n = 0;
    for (int pass = 0; pass < 2; pass++) {
        if (pass) {
            G->key = malloc(sizeof(uint64_t) * (n ? n : 1));
            G->face = malloc(sizeof(int64_t) * (n ? n : 1));
            if (!G->key || !G->face) return vp_error_set(VP_ERR_MEM, "mesh: out of memory building the grid");
            n = 0;
        }
        for (int32_t f = 0; f < G->nt; f++) {
            const float *bx = G->box + 6 * (size_t)f;
            int64_t c0[3], c1[3];
            for (int a2 = 0; a2 < 3; a2++) {
                c0[a2] = (int64_t)((bx[a2] - G->lo[a2]) / G->h);
                c1[a2] = (int64_t)((bx[3 + a2] - G->lo[a2]) / G->h);
                if (c0[a2] < 0) c0[a2] = 0;
                if (c1[a2] >= G->dim[a2]) c1[a2] = G->dim[a2] - 1;
            }
            for (int64_t z = c0[2]; z <= c1[2]; z++)
                for (int64_t y = c0[1]; y <= c1[1]; y++)
                    for (int64_t x = c0[0]; x <= c1[0]; x++) {
                        if (pass) {
                            G->key[n] = (uint64_t)((z * G->dim[1] + y) * G->dim[0] + x);
                            G->face[n] = f;
                        }
                        n++;
                    }
        }
    }
    G->npair = n;
    return vp_sort_keys(G->key, G->face, n);
}

static uint64_t cell_of(const face_grid *G, const double *p)
{
    int64_t c[3];
    for (int a = 0; a < 3; a++) {
        c[a] = (int64_t)((p[a] - G->lo[a]) / G->h);
        if (c[a] < 0) c[a] = 0;
        if (c[a] >= G->dim[a]) c[a] = G->dim[a] - 1;
    }
    return (uint64_t)((c[2] * G->dim[1] + c[1]) * G->dim[0] + c[0]);
}

/* Crossing face pairs among nm meshes: counts[i * nm + j] (i <= j; i == j within one mesh). */
static vp_status count_crossings(const vp_mesh *const *ms, int nm, int64_t *counts)
{
    face_grid G;
    vp_status s = grid_build(&G, ms, nm, 1.0);
    if (s) {
        grid_free(&G);
        return s;
    }
    size_t nruns = 0;
    size_t *run = malloc(sizeof(size_t) * (G.npair + 1));
    if (!run) {
        grid_free(&G);
        return vp_error_set(VP_ERR_MEM, "mesh: out of memory");
    }
    for (size_t i = 0; i < G.npair; i++)
        if (i == 0 || G.key[i] != G.key[i - 1]) run[nruns++] = i;
    run[nruns] = G.npair;
    memset(counts, 0, sizeof(int64_t) * (size_t)nm * (size_t)nm);
#pragma omp parallel
    {
        int64_t *mine = calloc((size_t)nm * (size_t)nm, sizeof(int64_t));
#pragma omp for schedule(dynamic, 256)
        for (size_t r = 0; r < nruns; r++) {
            size_t i0 = run[r], i1 = run[r + 1];
            if (!mine) continue;
            for (size_t i = i0; i < i1; i++) {
                int32_t f = (int32_t)G.face[i];
                const float *bf = G.box + 6 * (size_t)f;
                for (size_t j = i + 1; j < i1; j++) {
                    int32_t g = (int32_t)G.face[j];
                    const float *bg = G.box + 6 * (size_t)g;
                    double mn[3];
                    int overlap = 1;
                    for (int q = 0; q < 3; q++) {
                        if (bf[q] > bg[3 + q] || bg[q] > bf[3 + q]) overlap = 0;
                        mn[q] = dmax(bf[q], bg[q]);
                    }
                    if (!overlap || cell_of(&G, mn) != G.key[i]) continue; /* each pair in one cell only */
                    const double *A[3] = {node(&G, f, 0), node(&G, f, 1), node(&G, f, 2)};
                    const double *B[3] = {node(&G, g, 0), node(&G, g, 1), node(&G, g, 2)};
                    if (vp_tris_cross(A, B)) {
                        int a = G.fm[f], b = G.fm[g];
                        if (a > b) a = G.fm[g], b = G.fm[f];
                        mine[a * nm + b]++;
                    }
                }
            }
        }
#pragma omp critical
        for (int q = 0; mine && q < nm * nm; q++) counts[q] += mine[q];
        free(mine);
    }
    free(run);
    grid_free(&G);
    return VP_OK;
}

vp_status vp_mesh_self_intersections(const vp_mesh *m, int64_t *pairs)
{
    const vp_mesh *ms[1] = {m};
    return count_crossings(ms, 1, pairs);
}

vp_status vp_mesh_intersections(const vp_mesh *a, const vp_mesh *b, int64_t *pairs)
{
    const vp_mesh *ms[2] = {a, b};
    int64_t c[4];
    vp_status s = count_crossings(ms, 2, c);
    if (!s) *pairs = c[1];
    return s;
}

vp_status vp_mesh_crossings(const vp_mesh *const *meshes, int n, int64_t *counts)
{
    if (n > 65535) return vp_error_set(VP_ERR_ARG, "mesh: too many meshes");
    return count_crossings(meshes, n, counts);
}

int vp_mesh_point_inside(const vp_mesh *m, const double p[3])
{
    static const double dirs[3][3] = {{0.5773502691896258, 0.5773502691896257, 0.5773502691896259},
                                      {-0.6246950475544243, 0.3123475237772121, 0.7156985957045312},
                                      {0.2672612419124244, -0.8017837257372732, 0.5345224838248488}};
    int votes = 0;
    for (int r = 0; r < 3; r++) {
        int hits = 0;
        for (int32_t f = 0; f < m->nt; f++) {
            const int32_t *t = m->t + 3 * (size_t)f;
            double s, u, v;
            if (mt_hit(p, dirs[r], m->P + 3 * (size_t)t[0], m->P + 3 * (size_t)t[1], m->P + 3 * (size_t)t[2], &s, &u, &v) &&
                s > 0 && u >= 0 && v >= 0 && u + v <= 1)
                hits++;
        }
        votes += hits & 1;
    }
    return votes >= 2;
}

/* Closest point on triangle (Ericson, Real-Time Collision Detection 5.1.5); returns squared distance. */
double vp_point_tri_d2(const double *p, const double *a, const double *b, const double *c)
{
    double ab[3], ac[3], ap[3], bp[3], cp[3], r[3];
    vp_v3_sub(b, a, ab), vp_v3_sub(c, a, ac), vp_v3_sub(p, a, ap);
    double d1 = vp_v3_dot(ab, ap), d2 = vp_v3_dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) return vp_v3_dot(ap, ap);
    vp_v3_sub(p, b, bp);
    double d3 = vp_v3_dot(ab, bp), d4 = vp_v3_dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) return vp_v3_dot(bp, bp);
    double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        double v = d1 / (d1 - d3);
        for (int k = 0; k < 3; k++) r[k] = ap[k] - v * ab[k];
        return vp_v3_dot(r, r);
    }
    vp_v3_sub(p, c, cp);
    double d5 = vp_v3_dot(ab, cp), d6 = vp_v3_dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) return vp_v3_dot(cp, cp);
    double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        double w = d2 / (d2 - d6);
        for (int k = 0; k < 3; k++) r[k] = ap[k] - w * ac[k];
        return vp_v3_dot(r, r);
    }
    double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        for (int k = 0; k < 3; k++) r[k] = p[k] - (b[k] + w * (c[k] - b[k]));
        return vp_v3_dot(r, r);
    }
    double den = 1.0 / (va + vb + vc), v = vb * den, w = vc * den;
    for (int k = 0; k < 3; k++) r[k] = p[k] - (a[k] + ab[k] * v + ac[k] * w);
    return vp_v3_dot(r, r);
}

static size_t lower_bound(const uint64_t *k, size_t n, uint64_t x)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (k[mid] < x) lo = mid + 1;
        else hi = mid;
    }
    return lo;
}

/* Largest distance from a node of a to the surface of b. */
static vp_status one_sided(const vp_mesh *a, const vp_mesh *b, double *out)
{
    face_grid G;
    const vp_mesh *ms[1] = {b};
    vp_status s = grid_build(&G, ms, 1, 2.0);
    if (s) {
        grid_free(&G);
        return s;
    }
    double worst = 0;
#pragma omp parallel for schedule(dynamic, 512) reduction(max : worst)
    for (int32_t v = 0; v < a->np; v++) {
        const double *p = a->P + 3 * (size_t)v;
        int64_t c[3];
        for (int q = 0; q < 3; q++) c[q] = (int64_t)floor((p[q] - G.lo[q]) / G.h);
        double best = INFINITY;
        int64_t maxr = G.dim[0] + G.dim[1] + G.dim[2];
        for (int64_t r = 0; r <= maxr; r++) {
            /* cells on the shell of Chebyshev radius r */
            for (int64_t z = c[2] - r; z <= c[2] + r; z++) {
                if (z < 0 || z >= G.dim[2]) continue;
                for (int64_t y = c[1] - r; y <= c[1] + r; y++) {
                    if (y < 0 || y >= G.dim[1]) continue;
                    for (int64_t x = c[0] - r; x <= c[0] + r; x++) {
                        if (x < 0 || x >= G.dim[0]) continue;
                        if (llabs(x - c[0]) != r && llabs(y - c[1]) != r && llabs(z - c[2]) != r) continue;
                        uint64_t key = (uint64_t)((z * G.dim[1] + y) * G.dim[0] + x);
                        for (size_t i = lower_bound(G.key, G.npair, key); i < G.npair && G.key[i] == key; i++) {
                            int32_t f = (int32_t)G.face[i];
                            double d2 = vp_point_tri_d2(p, node(&G, f, 0), node(&G, f, 1), node(&G, f, 2));
                            if (d2 < best) best = d2;
                        }
                    }
                }
            }
            if (best < INFINITY && sqrt(best) <= r * G.h) break;
        }
        double d = sqrt(best);
        if (d > worst) worst = d;
    }
    grid_free(&G);
    *out = worst;
    return VP_OK;
}

vp_status vp_mesh_hausdorff(const vp_mesh *a, const vp_mesh *b, double *dist_mm)
{
    double d1, d2;
    vp_status s = one_sided(a, b, &d1);
    if (!s) s = one_sided(b, a, &d2);
    if (!s) *dist_mm = fmax(d1, d2);
    return s;
}
