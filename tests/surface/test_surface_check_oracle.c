/* The mesh checks against defects planted on purpose, with independent oracles:
 * - self-intersections: a tetrahedron pierced by a triangle in a plane between its apex and base
 *   crosses exactly its three side faces; a closed icosphere has none;
 * - crossings between two surfaces: a brute-force count here (segment-triangle tests, O(n m),
 *   written for this test) equals vp_mesh_intersections for two overlapping spheres, and nested
 *   spheres give 0;
 * - non-manifold edges and vertices: a fin on a tetrahedron's edge (one edge with 3 faces, two
 *   boundary edges), two tetrahedra sharing one vertex (one non-manifold vertex);
 * - vp_mesh_hausdorff of two concentric spheres of radii 10 and 12 mm: the brute-force
 *   node-to-triangle distance computed here, and the bracket [2, 12 - r_in] that geometry gives
 *   (r_in: the inner sphere polyhedron's smallest face-plane distance to the centre). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "vp_surface.h"
#include "vp_test.h"
#include "vp_test_icosphere.h"

/* ---- test geometry ---- */

static void from_arrays(vp_mesh *m, const double *P, int np, const int *t, int nt)
{
    vp_mesh_init(m);
    vp_mesh_alloc(m, np, nt, 0);
    memcpy(m->P, P, sizeof(double) * 3 * (size_t)np);
    for (int i = 0; i < 3 * nt; i++) m->t[i] = t[i];
}

/* ---- independent oracles ---- */

static void sub3(const double *a, const double *b, double *o) { o[0] = a[0] - b[0], o[1] = a[1] - b[1], o[2] = a[2] - b[2]; }
static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static void cross3(const double *a, const double *b, double *o)
{
    o[0] = a[1] * b[2] - a[2] * b[1], o[1] = a[2] * b[0] - a[0] * b[2], o[2] = a[0] * b[1] - a[1] * b[0];
}

/* Segment pq crosses the interior of triangle abc (strictly: general position assumed). */
static int seg_tri(const double *p, const double *q, const double *a, const double *b, const double *c)
{
    double e1[3], e2[3], n[3], ap[3], aq[3];
    sub3(b, a, e1), sub3(c, a, e2), cross3(e1, e2, n);
    sub3(p, a, ap), sub3(q, a, aq);
    double dp = dot3(n, ap), dq = dot3(n, aq);
    if (!(dp * dq < 0)) return 0;
    double s = dp / (dp - dq), x[3];
    for (int k = 0; k < 3; k++) x[k] = p[k] + s * (q[k] - p[k]);
    const double *v[3] = {a, b, c};
    for (int e = 0; e < 3; e++) {
        double ed[3], xv[3], w[3];
        sub3(v[(e + 1) % 3], v[e], ed), sub3(x, v[e], xv), cross3(ed, xv, w);
        if (!(dot3(w, n) > 0)) return 0;
    }
    return 1;
}

/* Two triangles cross when an edge of one pierces the other. */
static int tri_tri(const double *const A[3], const double *const B[3])
{
    for (int e = 0; e < 3; e++) {
        if (seg_tri(A[e], A[(e + 1) % 3], B[0], B[1], B[2])) return 1;
        if (seg_tri(B[e], B[(e + 1) % 3], A[0], A[1], A[2])) return 1;
    }
    return 0;
}

static int64_t brute_crossings(const vp_mesh *a, const vp_mesh *b)
{
    int64_t n = 0;
    for (int32_t f = 0; f < a->nt; f++) {
        const double *A[3] = {a->P + 3 * a->t[3 * f], a->P + 3 * a->t[3 * f + 1], a->P + 3 * a->t[3 * f + 2]};
        for (int32_t g = 0; g < b->nt; g++) {
            const double *B[3] = {b->P + 3 * b->t[3 * g], b->P + 3 * b->t[3 * g + 1], b->P + 3 * b->t[3 * g + 2]};
            n += tri_tri(A, B);
        }
    }
    return n;
}

/* Distance from p to triangle abc (Ericson, Real-Time Collision Detection, 5.1.5). */
static double point_tri(const double *p, const double *a, const double *b, const double *c)
{
    double ab[3], ac[3], ap[3], bp[3], cp[3], x[3];
    sub3(b, a, ab), sub3(c, a, ac), sub3(p, a, ap);
    double d1 = dot3(ab, ap), d2 = dot3(ac, ap);
    if (d1 <= 0 && d2 <= 0) memcpy(x, a, sizeof x);
    else {
        sub3(p, b, bp);
        double d3 = dot3(ab, bp), d4 = dot3(ac, bp);
        sub3(p, c, cp);
        double d5 = dot3(ab, cp), d6 = dot3(ac, cp);
        double vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
        if (d3 >= 0 && d4 <= d3) memcpy(x, b, sizeof x);
        else if (d6 >= 0 && d5 <= d6) memcpy(x, c, sizeof x);
        else if (vc <= 0 && d1 >= 0 && d3 <= 0) {
            double v = d1 / (d1 - d3);
            for (int k = 0; k < 3; k++) x[k] = a[k] + v * ab[k];
        } else if (vb <= 0 && d2 >= 0 && d6 <= 0) {
            double w = d2 / (d2 - d6);
            for (int k = 0; k < 3; k++) x[k] = a[k] + w * ac[k];
        } else if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
            double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
            for (int k = 0; k < 3; k++) x[k] = b[k] + w * (c[k] - b[k]);
        } else {
            double den = 1 / (va + vb + vc), v = vb * den, w = vc * den;
            for (int k = 0; k < 3; k++) x[k] = a[k] + ab[k] * v + ac[k] * w;
        }
    }
    double d[3];
    sub3(p, x, d);
    return sqrt(dot3(d, d));
}

static double brute_directed(const vp_mesh *a, const vp_mesh *b)
{
    double worst = 0;
    for (int32_t i = 0; i < a->np; i++) {
        double best = INFINITY;
        for (int32_t g = 0; g < b->nt; g++)
            best = fmin(best, point_tri(a->P + 3 * i, b->P + 3 * b->t[3 * g], b->P + 3 * b->t[3 * g + 1],
                                        b->P + 3 * b->t[3 * g + 2]));
        worst = fmax(worst, best);
    }
    return worst;
}

/* Smallest distance from the centre c to the plane of a face. */
static double inradius(const vp_mesh *m, const double c[3])
{
    double r = INFINITY;
    for (int32_t f = 0; f < m->nt; f++) {
        const double *a = m->P + 3 * m->t[3 * f], *b = m->P + 3 * m->t[3 * f + 1], *cc = m->P + 3 * m->t[3 * f + 2];
        double e1[3], e2[3], n[3], ac[3];
        sub3(b, a, e1), sub3(cc, a, e2), cross3(e1, e2, n), sub3(a, c, ac);
        r = fmin(r, fabs(dot3(n, ac)) / sqrt(dot3(n, n)));
    }
    return r;
}

int main(void)
{
    const double o[3] = {0, 0, 0};
    vp_mesh_report rep;

    /* A closed icosphere: no defect of any kind. */
    vp_mesh s;
    icosphere(&s, 10, o, 3);
    VP_CHECK_OK(vp_mesh_check(&s, &rep));
    VP_CHECK(vp_mesh_report_defects(&rep) == 0);
    VP_CHECK(rep.self_intersections == 0 && rep.nonmanifold_edges == 0 && rep.boundary_edges == 0);
    VP_CHECK(rep.components == 1 && rep.genus == 0);

    /* Tetrahedron (apex at z = 2, base at z = 0) pierced by a large triangle at z = 1: its three
     * side faces cross the triangle, the base does not. */
    {
        double P[] = {-1, -1, 0, 2, -1, 0, -1, 2, 0, 0, 0, 2, -10, -10, 1, 10, -10, 1, 0, 10, 1};
        int t[] = {0, 2, 1, 0, 1, 3, 1, 2, 3, 2, 0, 3, 4, 5, 6};
        vp_mesh m;
        from_arrays(&m, P, 7, t, 5);
        int64_t pairs = -1;
        VP_CHECK_OK(vp_mesh_self_intersections(&m, &pairs));
        VP_CHECK(pairs == 3);
        VP_CHECK_OK(vp_mesh_check(&m, &rep));
        VP_CHECK(rep.self_intersections == 3);
        /* lift the sheet above the apex: no crossing left */
        for (int k = 4; k < 7; k++) m.P[3 * k + 2] = 2.5;
        VP_CHECK_OK(vp_mesh_self_intersections(&m, &pairs));
        VP_CHECK(pairs == 0);
        vp_mesh_free(&m);
    }

    /* Crossings between two surfaces: overlapping spheres against the brute-force count; nested
     * spheres do not cross. */
    {
        vp_mesh a, b, c;
        const double cb[3] = {9.3, 1.7, -0.9}; /* off the symmetry planes: general position */
        icosphere(&a, 10, o, 2);
        icosphere(&b, 8, cb, 2);
        icosphere(&c, 5, o, 2);
        int64_t pairs = -1, want = brute_crossings(&a, &b);
        VP_CHECK_OK(vp_mesh_intersections(&a, &b, &pairs));
        fprintf(stderr, "overlapping spheres: %lld crossing pairs (brute force %lld)\n", (long long)pairs, (long long)want);
        VP_CHECK(want > 20);
        VP_CHECK(pairs == want);
        const vp_mesh *all[3] = {&a, &b, &c};
        int64_t counts[9];
        VP_CHECK_OK(vp_mesh_crossings(all, 3, counts));
        VP_CHECK(counts[0 * 3 + 1] == want);
        VP_CHECK(counts[0 * 3 + 2] == 0);                  /* c nested in a */
        VP_CHECK(counts[1 * 3 + 2] == brute_crossings(&b, &c));
        VP_CHECK(counts[0] == 0 && counts[4] == 0 && counts[8] == 0);
        vp_mesh_free(&a), vp_mesh_free(&b), vp_mesh_free(&c);
    }

    /* Non-manifold edge: a fin triangle on edge (1,3) of a closed tetrahedron. */
    {
        double P[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 2, -1, 2};
        int t[] = {0, 2, 1, 0, 1, 3, 1, 2, 3, 2, 0, 3, 1, 4, 3};
        vp_mesh m;
        from_arrays(&m, P, 5, t, 5);
        VP_CHECK_OK(vp_mesh_check(&m, &rep));
        VP_CHECK(rep.nonmanifold_edges == 1);
        VP_CHECK(rep.boundary_edges == 2);
        VP_CHECK(vp_mesh_report_defects(&rep) > 0);
        vp_mesh_free(&m);
    }
    /* Non-manifold vertex: two closed tetrahedra sharing node 3 only. */
    {
        double P[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 2, 0, 1, 2, 0, 0, 2};
        int t[] = {0, 2, 1, 0, 1, 3, 1, 2, 3, 2, 0, 3, /* second: base 3 4 5 below apex 6 */
                   3, 4, 5, 3, 6, 4, 4, 6, 5, 5, 6, 3};
        vp_mesh m;
        from_arrays(&m, P, 7, t, 8);
        VP_CHECK_OK(vp_mesh_check(&m, &rep));
        VP_CHECK(rep.nonmanifold_vertices == 1);
        VP_CHECK(rep.nonmanifold_edges == 0 && rep.boundary_edges == 0);
        vp_mesh_free(&m);
    }

    /* Hausdorff distance of concentric spheres of radii 10 and 12 mm. */
    {
        vp_mesh in, out;
        icosphere(&in, 10, o, 3);
        icosphere(&out, 12, o, 3);
        /* the outer sphere turned (about (1,2,3) by 0.3 rad), so that its nodes lie over faces of
         * the inner one and the distance is not simply 12 - 10 */
        double ax[3] = {1, 2, 3}, an = 0.3, l = sqrt(dot3(ax, ax));
        for (int k = 0; k < 3; k++) ax[k] /= l;
        for (int32_t i = 0; i < out.np; i++) {
            double *p = out.P + 3 * i, kx[3], q[3];
            cross3(ax, p, kx);
            double kd = dot3(ax, p);
            for (int k = 0; k < 3; k++) q[k] = p[k] * cos(an) + kx[k] * sin(an) + ax[k] * kd * (1 - cos(an));
            memcpy(p, q, sizeof q);
        }
        double d = -1;
        VP_CHECK_OK(vp_mesh_hausdorff(&in, &out, &d));
        double want = fmax(brute_directed(&in, &out), brute_directed(&out, &in)), r_in = inradius(&in, o);
        fprintf(stderr, "concentric spheres: Hausdorff %.9f mm (brute force %.9f, bracket [2, %.9f])\n", d, want, 12 - r_in);
        VP_CHECK_NEAR(d, want, 1e-9);
        VP_CHECK(d > 2 + 1e-3 && d <= 12 - r_in + 1e-12); /* a node over a face: more than 12 - 10 */
        VP_CHECK_OK(vp_mesh_hausdorff(&out, &in, &d));
        VP_CHECK_NEAR(d, want, 1e-9); /* symmetric */
        vp_mesh_free(&in), vp_mesh_free(&out);
    }
    vp_mesh_free(&s);
    VP_TEST_END();
}
