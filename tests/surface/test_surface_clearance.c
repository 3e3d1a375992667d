/* vp_tris_near, the decimator's clearance test: analytic pairs on either side of its gap and angle,
 * the flat sliver fold whose 3-decimal NASTRAN rounding crossed in the 2 mm head chain, and the
 * property it is for: a random near-degenerate pair it passes does not cross after every node is
 * rounded to 3 decimals (the NASTRAN default), while without it thousands of such pairs do. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_topology.h"
#include "vp_test.h"

static int near(const double *a0, const double *a1, const double *a2, const double *b0, const double *b1,
                const double *b2)
{
    const double *A[3] = {a0, a1, a2}, *B[3] = {b0, b1, b2};
    int n = vp_tris_near(A, B, VP_CLEAR_GAP_MM, VP_CLEAR_SIN);
    /* the test is symmetric in the two faces and in their orientation */
    const double *Ar[3] = {a0, a2, a1};
    VP_CHECK(vp_tris_near(B, A, VP_CLEAR_GAP_MM, VP_CLEAR_SIN) == n);
    VP_CHECK(vp_tris_near(Ar, B, VP_CLEAR_GAP_MM, VP_CLEAR_SIN) == n);
    return n;
}

static int cross(const double *const A[3], const double *const B[3]) { return vp_tris_cross(A, B) || vp_tris_cross(B, A); }

static uint64_t rng_state = 0x9e3779b97f4a7c15ull;
static double urand(void) /* [0, 1) */
{
    rng_state ^= rng_state << 13, rng_state ^= rng_state >> 7, rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}

static double round3(double x) { return round(x * 1000) / 1000; }

/* A random rotation (by a random unit quaternion) and translation applied to p. */
static void place(const double q[4], const double *o, const double *p, double *out)
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    double R[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                      {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                      {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
    for (int r = 0; r < 3; r++) out[r] = o[r] + R[r][0] * p[0] + R[r][1] * p[1] + R[r][2] * p[2];
}

int main(void)
{
    const double deg = M_PI / 180;
    /* A in z = 0 with its 90 deg corner at the origin; B shares the origin */
    double s[3] = {0, 0, 0}, a1[3] = {10, 0, 0}, a2[3] = {0, 10, 0};
    double far[3] = {-5, -4, 6}; /* B's other node, steeply above A and outside its corner */
    for (int i = 0; i < 4; i++) {
        double ang[4] = {0.1, 0.4, 0.7, 5}, t = tan(ang[i] * deg); /* B's edge against A's plane */
        double w_in[3] = {3, 3, 3 * sqrt(2) * t};     /* above A's interior */
        double w_out[3] = {-3, 3, 3 * sqrt(2) * t};   /* beside the corner, 45 deg outside */
        double w_edge[3] = {4, -0.01, 4 * t};         /* along A's side s-a1, 0.14 deg outside */
        int hug = ang[i] < 0.5;
        VP_CHECK(near(s, a1, a2, s, w_in, far) == hug);
        VP_CHECK(near(s, a1, a2, s, w_out, far) == 0);
        /* (at 0.7 deg A's side s-a1 is itself within 0.5 deg of B's plane, beside B's edge: near) */
        if (i != 2) VP_CHECK(near(s, a1, a2, s, w_edge, far) == hug);
        /* B's far node below the plane instead: B then cuts A's plane, through A's interior for
         * w_in (a crossing at any angle) */
        double below[3] = {-5, -4, -6};
        VP_CHECK(near(s, a1, a2, s, w_in, below) == 1);
    }
    /* exactly in the plane and inside: a contact the crossing test already counts */
    double w0[3] = {3, 3, 0};
    VP_CHECK(near(s, a1, a2, s, w0, far) == 1);

    /* no shared node: parallel faces at a height, and faces side by side in one plane */
    for (int i = 0; i < 4; i++) {
        double hgt[4] = {0.002, 0.009, 0.011, 0.1}, h = hgt[i];
        double b0[3] = {1, 1, h}, b1[3] = {4, 1, h}, b2[3] = {1, 4, h};
        VP_CHECK(near(s, a1, a2, b0, b1, b2) == (h < VP_CLEAR_GAP_MM));
        double c0[3] = {-h, 1, 0}, c1[3] = {-h, 5, 0}, c2[3] = {-5, 3, 0}; /* across A's side x = 0 */
        VP_CHECK(near(s, a1, a2, c0, c1, c2) == (h < VP_CLEAR_GAP_MM));
    }
    /* faces on one edge are left to the dihedral test unless they cross */
    {
        double e1[3] = {10, 0, 0}, fold[3] = {1, 1, 1e-5}, cut[3] = {1, 1, 0};
        double opp[3] = {0, -10, 0};
        VP_CHECK(near(s, a1, a2, s, e1, fold) == 0);
        VP_CHECK(near(s, a1, a2, s, e1, opp) == 0);
        VP_CHECK(near(s, a1, a2, s, e1, cut) == 1); /* lies in A: overlap */
    }

    /* the fold of the 2 mm head (fat), at its NASTRAN coordinates: a planar quad 7640-7676-7677-7641
     * whose diagonal 7641-7676 is an edge of two faces and whose other diagonal 7640-7677 is an edge
     * of two others; each of the first two against each of the second shares one node */
    {
        double g7640[3] = {230.327, 7.621, -228.308}, g7676[3] = {230.173, 7.673, -227.756};
        double g7677[3] = {229.673, 8.173, -227.756}, g7641[3] = {229.621, 8.327, -228.308};
        /* 7678 inside the quad's plane by 0.116 mm (the bump the quad's star went over) */
        double n[3] = {0, 0, 0}, u[3], v[3], g7678[3];
        for (int k = 0; k < 3; k++) u[k] = g7676[k] - g7640[k], v[k] = g7641[k] - g7640[k];
        n[0] = u[1] * v[2] - u[2] * v[1], n[1] = u[2] * v[0] - u[0] * v[2], n[2] = u[0] * v[1] - u[1] * v[0];
        double ln = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (int k = 0; k < 3; k++) g7678[k] = 0.5 * (g7676[k] + g7640[k]) + 0.2 * (g7677[k] - g7640[k]) - 0.116 * n[k] / ln;
        const double *F1[3] = {g7641, g7676, g7640}, *F2[3] = {g7640, g7678, g7677};
        VP_CHECK(cross(F1, F2)); /* exactly coplanar at 3 decimals: a crossing (TetGen agrees) */
        /* 6 um off the plane towards 7678, as in the float32 file: no crossing, but near */
        double lifted[3];
        for (int k = 0; k < 3; k++) lifted[k] = g7677[k] - 0.006 * n[k] / ln;
        const double *F2l[3] = {g7640, g7678, lifted};
        VP_CHECK(!cross(F1, F2l));
        VP_CHECK(vp_tris_near(F1, F2l, VP_CLEAR_GAP_MM, VP_CLEAR_SIN));
    }

    /* the property: random pairs, sharing one node or none, built near the degenerate cases (edges
     * at 0-2 deg from the other face's plane, gaps 0-0.05 mm, corners and sides met at small angles),
     * edges of 0.5-5 mm, placed at random in a 500 mm box. A pair vp_tris_near passes stays apart
     * after rounding to 3 decimals; the count of pairs that cross only after rounding shows the
     * cases are hard enough. */
    int64_t passed = 0, flagged = 0, crossed_after = 0, would_cross = 0;
    for (int it = 0; it < 400000; it++) {
        double q[4], ql = 0, o[3];
        for (int k = 0; k < 4; k++) q[k] = urand() - 0.5, ql += q[k] * q[k];
        for (int k = 0; k < 4; k++) q[k] /= sqrt(ql);
        for (int k = 0; k < 3; k++) o[k] = (urand() - 0.5) * 500;
        /* local frame: A = (0, a, b) in z = 0 with a corner of 20-150 deg at the origin */
        double la = 0.5 + 4.5 * urand(), lb = 0.5 + 4.5 * urand(), alpha = (20 + 130 * urand()) * deg;
        double L[6][3] = {{0, 0, 0}, {la, 0, 0}, {lb * cos(alpha), lb * sin(alpha), 0}};
        int shared = urand() < 0.6;
        if (shared) { /* B = (0, w1, w2): w1 near A's plane at an angle near A's corner */
            double l1 = 0.5 + 4.5 * urand(), phi = (-10 + (alpha / deg + 20) * urand()) * deg, th = 2 * urand() * deg;
            if (urand() < 0.5) th = -th;
            double l2 = 0.5 + 4.5 * urand(), phi2 = phi + (20 + 130 * urand()) * deg * (urand() < 0.5 ? -1 : 1);
            double th2 = (urand() < 0.3 ? 2 * urand() : 5 + 80 * urand()) * deg * (urand() < 0.5 ? -1 : 1);
            double P[2][3] = {{l1 * cos(th) * cos(phi), l1 * cos(th) * sin(phi), l1 * sin(th)},
                              {l2 * cos(th2) * cos(phi2), l2 * cos(th2) * sin(phi2), l2 * sin(th2)}};
            memcpy(L[3], L[0], sizeof L[0]), memcpy(L[4], P[0], sizeof P[0]), memcpy(L[5], P[1], sizeof P[1]);
        } else { /* B near A: a node or an edge at a small gap above A, or beside a side */
            double gap = 0.05 * urand() * urand(), bx = urand() * 0.6 * la, by = urand() * 0.3 * lb;
            double tilt = (urand() - 0.5) * 4 * deg;
            double P[3][3] = {{bx, by, gap}, {bx + 2 + 3 * urand(), by + urand(), gap + 3 * sin(tilt)},
                              {bx + urand(), by - 1 - 3 * urand(), gap + 2 * urand()}};
            memcpy(L[3], P[0], sizeof P[0]), memcpy(L[4], P[1], sizeof P[1]), memcpy(L[5], P[2], sizeof P[2]);
        }
        double W[6][3], R[6][3];
        for (int k = 0; k < 6; k++) place(q, o, L[k], W[k]);
        if (shared) memcpy(W[3], W[0], sizeof W[0]);
        for (int k = 0; k < 6; k++)
            for (int c = 0; c < 3; c++) W[k][c] = (double)(float)W[k][c], R[k][c] = round3(W[k][c]);
        const double *A[3] = {W[0], W[1], W[2]}, *B[3] = {W[3], W[4], W[5]};
        const double *Ar[3] = {R[0], R[1], R[2]}, *Br[3] = {R[3], R[4], R[5]};
        if (cross(A, B)) continue; /* a crossing already: not the case */
        int rc = cross(Ar, Br);
        if (vp_tris_near(A, B, VP_CLEAR_GAP_MM, VP_CLEAR_SIN)) {
            flagged++;
            would_cross += rc;
        } else {
            passed++;
            crossed_after += rc;
        }
    }
    fprintf(stderr, "random pairs: %lld passed (%lld cross after rounding), %lld flagged (%lld of them cross after rounding)\n",
            (long long)passed, (long long)crossed_after, (long long)flagged, (long long)would_cross);
    VP_CHECK(crossed_after == 0);
    VP_CHECK(would_cross > 100 && passed > 10000 && flagged > 10000);

    /* two faces meeting only at node P, A's far node a2 within 1e-8 mm of B's plane and outside B's
     * corner at P (from a decimated random-label volume): no crossing in any order of either face's
     * nodes (Moller-Trumbore on the edge P-a2, nearly in B's plane, found one in 27 of these cases
     * before seg_crosses' shared-node rule) */
    {
        double P[3] = {2.5, 4.75, 8.25}, a1[3] = {2.33333333, 4.87718221, 7.66666651}, a2[3] = {2.75, 4.5, 8.25};
        double b1[3] = {1.51196495, 5.33333333, 7.84529829}, b2[3] = {2.5, 5.75, 9.25}, nb[3], d[3];
        double e1[3] = {b1[0] - P[0], b1[1] - P[1], b1[2] - P[2]}, e2[3] = {b2[0] - P[0], b2[1] - P[1], b2[2] - P[2]};
        nb[0] = e1[1] * e2[2] - e1[2] * e2[1], nb[1] = e1[2] * e2[0] - e1[0] * e2[2], nb[2] = e1[0] * e2[1] - e1[1] * e2[0];
        double ln = sqrt(nb[0] * nb[0] + nb[1] * nb[1] + nb[2] * nb[2]);
        for (int k = 0; k < 3; k++) d[k] = a2[k] - P[k];
        double h = (nb[0] * d[0] + nb[1] * d[1] + nb[2] * d[2]) / ln;
        const double *A0[3] = {a1, P, a2}, *B0[3] = {b1, b2, P};
        double a2_0[3] = {a2[0], a2[1], a2[2]};
        int hits = 0;
        for (int off = -40; off <= 40; off++) { /* a2 0.25e-9 mm apart, from 1e-8 below to 1e-8 above */
            for (int k = 0; k < 3; k++) a2[k] = a2_0[k] - (h + off * 0.25e-9) * nb[k] / ln;
            for (int ra = 0; ra < 6; ra++) /* three rotations of each face, both orientations */
                for (int rb = 0; rb < 6; rb++) {
                    const double *A[3], *B[3];
                    for (int k = 0; k < 3; k++) {
                        A[k] = A0[ra < 3 ? (ra + k) % 3 : (ra - k + 3) % 3];
                        B[k] = B0[rb < 3 ? (rb + k) % 3 : (rb - k + 3) % 3];
                    }
                    hits += vp_tris_cross(A, B);
                }
        }
        fprintf(stderr, "faces touching at one node, an edge 0-1e-8 mm off the plane: %d of 2916 cases cross\n", hits);
        VP_CHECK(hits == 0);
    }
    VP_TEST_END();
}
