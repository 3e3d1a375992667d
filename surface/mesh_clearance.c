/* Clearance between two triangles: near contacts that are no crossing in the coordinates at hand
 * but become one after a small perturbation (the 3-decimal rounding of a NASTRAN file), or that a
 * mesher's exact predicates reject (TetGen: "two facets intersect"). Distances after Ericson,
 * "Real-Time Collision Detection" (2005), 5.1.5 (point-triangle, vp_point_tri_d2) and 5.1.9
 * (segment-segment). */
#include <math.h>

#include "mesh_topology.h"
#include "vp_vec3.h"

static int same(const double *a, const double *b) { return a[0] == b[0] && a[1] == b[1] && a[2] == b[2]; }
static double clamp01(double t) { return t < 0 ? 0 : t > 1 ? 1 : t; }

/* Squared distance between segments p1-q1 and p2-q2. */
static double seg_seg_d2(const double *p1, const double *q1, const double *p2, const double *q2)
{
    double d1[3], d2[3], r[3], c1[3], c2[3], d[3];
    vp_v3_sub(q1, p1, d1), vp_v3_sub(q2, p2, d2), vp_v3_sub(p1, p2, r);
    double a = vp_v3_dot(d1, d1), e = vp_v3_dot(d2, d2), f = vp_v3_dot(d2, r), s, t;
    if (a <= 0 && e <= 0) return vp_v3_dot(r, r);
    if (a <= 0) s = 0, t = clamp01(f / e);
    else {
        double c = vp_v3_dot(d1, r);
        if (e <= 0) t = 0, s = clamp01(-c / a);
        else {
            double b = vp_v3_dot(d1, d2), den = a * e - b * b;
            s = den > 0 ? clamp01((b * f - c * e) / den) : 0;
            t = (b * s + f) / e;
            if (t < 0) t = 0, s = clamp01(-c / a);
            else if (t > 1) t = 1, s = clamp01((b - c) / a);
        }
    }
    for (int k = 0; k < 3; k++) c1[k] = p1[k] + d1[k] * s, c2[k] = p2[k] + d2[k] * t;
    vp_v3_sub(c1, c2, d);
    return vp_v3_dot(d, d);
}

/* Edge s-w of one face, from the node s it shares with face (s, a, b) of normal n = (a-s) x (b-s),
 * lies within the angle asin(sin_max) of that face's plane and points into its corner at s, or
 * within that angle of it: the edge then runs inside the face (or along its border), as near to it
 * as that angle allows, and a perturbation of that size can turn the pair into a crossing. */
static int edge_hugs(const double *s, const double *w, const double *a, const double *b, const double *n,
                     double sin_max)
{
    double e[3], ea[3], eb[3], p[3], t[3];
    vp_v3_sub(w, s, e);
    double nn = vp_v3_dot(n, n), h = vp_v3_dot(n, e);
    if (!(nn > 0) || h * h > sin_max * sin_max * nn * vp_v3_dot(e, e)) return 0;
    vp_v3_sub(a, s, ea), vp_v3_sub(b, s, eb);
    for (int k = 0; k < 3; k++) p[k] = e[k] - h / nn * n[k]; /* e projected into the face's plane */
    double lp = sqrt(vp_v3_dot(p, p)), la = sqrt(vp_v3_dot(ea, ea)), lb = sqrt(vp_v3_dot(eb, eb)), ln = sqrt(nn);
    if (!(lp > 0) || vp_v3_dot(p, ea) * lb + vp_v3_dot(p, eb) * la <= 0) return 0; /* not towards the corner's side */
    /* the signed sines of the angles from the corner's first side to p and from p to its second */
    vp_v3_cross(ea, p, t);
    if (vp_v3_dot(t, n) < -sin_max * la * lp * ln) return 0;
    vp_v3_cross(p, eb, t);
    return vp_v3_dot(t, n) >= -sin_max * lp * lb * ln;
}

/* The nodes of T all farther than gap on one side of the plane through o with normal n. */
static int beyond(const double *const T[3], const double *n, const double *o, double gap)
{
    double m = gap * sqrt(vp_v3_dot(n, n)), d[3];
    int p = 0, q = 0;
    for (int k = 0; k < 3; k++) {
        vp_v3_sub(T[k], o, d);
        double x = vp_v3_dot(n, d);
        p += x > m, q += x < -m;
    }
    return p == 3 || q == 3;
}

/* Both edges s-w1, s-w2 leave the plane of normal n through s to the same side, each at more than
 * the angle asin(sin_max): then neither hugs that plane, and the face (s, w1, w2) meets it only in s. */
static int steep_one_side(const double *s, const double *w1, const double *w2, const double *n, double sin_max)
{
    double e1[3], e2[3];
    vp_v3_sub(w1, s, e1), vp_v3_sub(w2, s, e2);
    double h1 = vp_v3_dot(n, e1), h2 = vp_v3_dot(n, e2), m = sin_max * sin_max * vp_v3_dot(n, n);
    return h1 * h2 > 0 && h1 * h1 > m * vp_v3_dot(e1, e1) && h2 * h2 > m * vp_v3_dot(e2, e2);
}

int vp_tris_near(const double *const A[3], const double *const B[3], double gap, double sin_max)
{
    double na[3], nb[3], u[3], v[3];
    vp_v3_sub(A[1], A[0], u), vp_v3_sub(A[2], A[0], v), vp_v3_cross(u, v, na);
    vp_v3_sub(B[1], B[0], u), vp_v3_sub(B[2], B[0], v), vp_v3_cross(u, v, nb);
    return vp_tris_near_n(A, B, na, nb, gap, sin_max);
}

int vp_tris_near_n(const double *const A[3], const double *const B[3], const double na[3], const double nb[3], double gap,
                   double sin_max)
{
    int ia = -1, ib = -1, shared = 0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            if (same(A[i], B[j])) ia = i, ib = j, shared++;
    return vp_tris_near_shared(A, B, na, nb, shared, ia, ib, gap, sin_max);
}

int vp_tris_near_shared(const double *const A[3], const double *const B[3], const double na[3], const double nb[3],
                        int shared, int ia, int ib, double gap, double sin_max)
{
    if (shared > 1) return vp_tris_cross(A, B); /* faces on one edge: their fold is the dihedral test's */
    const double *a1 = A[(ia + 1) % 3], *a2 = A[(ia + 2) % 3], *b1 = B[(ib + 1) % 3], *b2 = B[(ib + 2) % 3];
    if (shared == 1) {
        /* the usual case, without the crossing test: B steep on one side of A's plane cannot cross
         * A (it meets the plane only in the shared node), and then only A's edges may hug B */
        int b_clear = steep_one_side(B[ib], b1, b2, na, sin_max), a_clear = steep_one_side(A[ia], a1, a2, nb, sin_max);
        if (b_clear && a_clear) return 0;
        if (!b_clear && !a_clear && vp_tris_cross(A, B)) return 1;
        return (!b_clear && (edge_hugs(A[ia], b1, a1, a2, na, sin_max) || edge_hugs(A[ia], b2, a1, a2, na, sin_max))) ||
               (!a_clear && (edge_hugs(B[ib], a1, b1, b2, nb, sin_max) || edge_hugs(B[ib], a2, b1, b2, nb, sin_max)));
    }
    if (vp_tris_cross(A, B)) return 1;
    /* apart by more than the gap when one face's nodes all lie beyond it on one side of the other's plane */
    if (beyond(A, nb, B[0], gap) || beyond(B, na, A[0], gap)) return 0;
    double g2 = gap * gap;
    for (int k = 0; k < 3; k++)
        if (vp_point_tri_d2(A[k], B[0], B[1], B[2]) < g2 || vp_point_tri_d2(B[k], A[0], A[1], A[2]) < g2) return 1;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            if (seg_seg_d2(A[i], A[(i + 1) % 3], B[j], B[(j + 1) % 3]) < g2) return 1;
    return 0;
}
