/* Internal to surface/: the edge structure of a triangle soup (P, t), shared by check and heal.
 * Half-edge h = 3 f + k runs from t[f][k] to t[f][(k+1)%3]. */
#ifndef VP_MESH_TOPOLOGY_H
#define VP_MESH_TOPOLOGY_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "vp_mesh.h"
#include "vp_surface.h"

typedef struct {
    int64_t *he_sorted; /* 3 nt half-edges sorted by their undirected edge */
    uint64_t *key;      /* undirected key (min << 32 | max) per sorted entry */
    int32_t *adj;       /* 3 nt: face across half-edge h, -1 boundary, -2 non-manifold */
    int64_t n_edges, n_boundary, n_nonmanifold, n_inconsistent;
} vp_topo;

vp_status vp_topo_build(const vp_mesh *m, vp_topo *T);
void vp_topo_free(vp_topo *T);

/* Connected components of faces through manifold edges: comp[f] in 0..*n-1. */
vp_status vp_topo_components(const vp_mesh *m, const vp_topo *T, int32_t **comp, int *n);

/* Faces around each node: CSR (start[np+1], list). */
vp_status vp_node_faces(const vp_mesh *m, int32_t **start, int32_t **list);

/* Number of fans (edge-connected groups of faces) around node v, given its faces (nf of them);
 * scratch (nf entries) is left holding the fans' union-find (core/vp_union_find.h): faces i and j
 * are in one fan when vp_uf_find gives them one root. */
int vp_node_fans(const vp_mesh *m, int32_t v, const int32_t *faces, int nf, int32_t *scratch);

/* Sorts n 64-bit keys carrying 64-bit payloads, stably (equal keys keep their order): LSD radix,
 * threaded, the same result for any number of threads. */
vp_status vp_sort_keys(uint64_t *key, int64_t *val, size_t n);

/* 1 when triangles A and B cross (an edge of one passes strictly through the other's interior);
 * shared nodes, touching and coplanar coincident faces do not count (mesh_intersect.c). */
int vp_tris_cross(const double *const A[3], const double *const B[3]);
/* 1 when vp_tris_cross is 1 for A or A reversed against B or B reversed (the smoother's untangling
 * counts such pairs: a pair that only touches can test differently in the two tissues' surfaces). */
int vp_tris_cross_any(const double *const A[3], const double *const B[3]);

/* Squared distance from p to triangle (a, b, c): the closest point by its Voronoi region (Ericson,
 * "Real-Time Collision Detection" 2005, 5.1.5; mesh_intersect.c). */
double vp_point_tri_d2(const double *p, const double *a, const double *b, const double *c);

/* 1 when triangles A and B cross, or come nearer than a small perturbation of their nodes could
 * undo: sharing no node, closer than gap; sharing one node, an edge of one from it within the angle
 * asin(sin_max) of the other's plane and pointing into its corner there (mesh_clearance.c). Faces on
 * one edge count only when they cross. The decimator refuses to make such pairs, whose 3-decimal
 * NASTRAN rounding crossed (a flat sliver fold whose edges hugged each other within 1e-3 deg). */
int vp_tris_near(const double *const A[3], const double *const B[3], double gap, double sin_max);
/* The same with the faces' normals given, na = (A1 - A0) x (A2 - A0) and nb alike (unnormalised), for
 * callers that test one face against many (the decimator's crossing queries). */
int vp_tris_near_n(const double *const A[3], const double *const B[3], const double na[3], const double nb[3], double gap,
                   double sin_max);
/* The same with the shared nodes given: shared of them (by node number, which the caller knows),
 * A[ia] being B[ib] when there is one; vp_tris_near_n finds them by coordinates. */
int vp_tris_near_shared(const double *const A[3], const double *const B[3], const double na[3], const double nb[3],
                        int shared, int ia, int ib, double gap, double sin_max);
/* The decimator's clearance: about 11 times the largest shift of a node rounded to 3 decimals
 * (sqrt(3) 0.5e-3 mm), and 0.5 deg, which the rounding of an edge of 0.1 mm cannot undo */
#define VP_CLEAR_GAP_MM 0.01
#define VP_CLEAR_SIN 0.0087

/* vp_tri_quality (q = 2 r_in / r_out), inline for the decimator's loops, which call it tens of
 * millions of times from another file. */
static inline double vp_tri_quality_inl(const double *A, const double *B, const double *C)
{
    double a = sqrt((B[0] - C[0]) * (B[0] - C[0]) + (B[1] - C[1]) * (B[1] - C[1]) + (B[2] - C[2]) * (B[2] - C[2]));
    double b = sqrt((A[0] - C[0]) * (A[0] - C[0]) + (A[1] - C[1]) * (A[1] - C[1]) + (A[2] - C[2]) * (A[2] - C[2]));
    double c = sqrt((A[0] - B[0]) * (A[0] - B[0]) + (A[1] - B[1]) * (A[1] - B[1]) + (A[2] - B[2]) * (A[2] - B[2]));
    double abc = a * b * c;
    if (!(abc > 0)) return 0;
    double q = (b + c - a) * (c + a - b) * (a + b - c) / abc;
    return q < 0 ? 0 : q > 1 ? 1 : q;
}

/* x rounded to float downwards (vp_float_down) or upwards (vp_float_up), for boxes that rounding
 * must not shrink: the same floats as nextafterf after a rounding the wrong way, without its
 * library call (a float box per face and per query in the decimator). */
static inline float vp_float_step_(float f, int up)
{
    uint32_t b;
    memcpy(&b, &f, sizeof b);
    if (f == 0) b = 0x1u | (up ? 0 : 0x80000000u); /* the smallest subnormal of the sign wanted */
    else b += (f > 0) == (up != 0) ? 1 : -1u;        /* one step away from zero, or towards it */
    memcpy(&f, &b, sizeof f);
    return f;
}
static inline float vp_float_down(double x)
{
    float f = (float)x;
    return (double)f > x ? vp_float_step_(f, 0) : f;
}
static inline float vp_float_up(double x)
{
    float f = (float)x;
    return (double)f < x ? vp_float_step_(f, 1) : f;
}

/* The undirected edges of a multi-material mesh, sorted by key (min << 32 | max), each with a flag:
 * 1 for a junction edge (vp_surface.h: not exactly two faces with the same ordered side pair running
 * it opposite ways). Shared by node kinds, smoothing and decimation (mmesh.c). */
vp_status vp_mmesh_edges(const vp_mmesh *mm, uint64_t **keys, uint8_t **junction, size_t *n_edges);

/* Puts the nodes of crossing faces back to their positions P0 (np x 3, a crossing-free state of the
 * same mesh) until no two faces of m cross; reverted: nodes put back (mesh_untangle.c). */
vp_status vp_mesh_untangle(vp_mesh *m, const double *P0, int64_t *reverted);

#endif
