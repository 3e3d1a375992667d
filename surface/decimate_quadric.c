/* Quadric error metrics (Garland & Heckbert, "Surface simplification using quadric error metrics",
 * SIGGRAPH 1997) and the collapse point under the junction rule: faces give plane quadrics, junction
 * edges line quadrics (as G&H's boundary constraints), a regular edge takes the quadric's optimum,
 * a junction edge the best point on itself, and a junction node or a corner stays where it is; a
 * regular edge's point keeps the volumes on both sides of its star (volume_plane). */
#include <math.h>
#include <string.h>

#include "decimate_internal.h"

/* q: a11 a12 a13 a14 a22 a23 a24 a33 a34 a44 of the symmetric 4x4 form */

static void quadric_add_outer(double *q, const double p[4], double w)
{
    int i = 0;
    for (int r = 0; r < 4; r++)
        for (int s = r; s < 4; s++) q[i++] += w * p[r] * p[s];
}

void vp_dec_face_plane_quadric(const double *a, const double *b, const double *c, double *q)
{
    double n[3];
    vp_v3_normal(a, b, c, n);
    double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(l > 0)) return;
    for (int k = 0; k < 3; k++) n[k] /= l;
    double p[4] = {n[0], n[1], n[2], -(n[0] * a[0] + n[1] * a[1] + n[2] * a[2])};
    quadric_add_outer(q, p, 0.5 * l); /* area weighted */
}

/* Squared distance to the line through a and b, weighted by |ab|^2 (the scale of a face's area
 * weight): the sum of two plane quadrics through the line, orthogonal to each other. */
void vp_dec_edge_line_quadric(const double *a, const double *b, double *q)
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

/* y = A^-1 rhs by Cramer's rule (det: A's determinant). */
static void solve3(const double A[3][3], const double *rhs, double det, double *y)
{
    for (int c = 0; c < 3; c++) {
        double M[3][3];
        memcpy(M, A, sizeof M);
        for (int r = 0; r < 3; r++) M[r][c] = rhs[r];
        y[c] = (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0])) /
               det;
    }
}

/* Whether y lies within an edge length of the edge's midpoint (far optima come from nearly flat
 * quadrics, far volume-plane points from nearly flat stars). */
static int near_edge(const double *pu, const double *pv, const double *y)
{
    double e2 = 0, d2 = 0;
    for (int k = 0; k < 3; k++) {
        double mid = 0.5 * (pu[k] + pv[k]);
        e2 += (pu[k] - pv[k]) * (pu[k] - pv[k]);
        d2 += (y[k] - mid) * (y[k] - mid);
    }
    return d2 <= e2;
}

/* Free placement: the quadric's optimum when it is well posed and near the edge, else the best of
 * the midpoint and the ends. With a volume plane (vol: g and k of g . x = k, volume_plane) the
 * point is the best of those on the plane: the quadric's optimum on it and the candidates above
 * moved onto it along g, those near the edge; when none is, the free candidates. */
static void best_free(const double *q, const double *pu, const double *pv, const double *vol, double *x, double *cost)
{
    double A[3][3] = {{q[0], q[1], q[2]}, {q[1], q[4], q[5]}, {q[2], q[5], q[7]}}, b[3] = {-q[3], -q[6], -q[8]};
    double det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) - A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                 A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
    double tr = A[0][0] + A[1][1] + A[2][2];
    const int posed = fabs(det) > 1e-9 * tr * tr * tr && tr > 0;
    double cands[9][3], opt[3];
    int nc = 0;
    if (posed) {
        solve3(A, b, det, opt);
        if (near_edge(pu, pv, opt)) memcpy(cands[nc++], opt, sizeof opt);
    }
    for (int k = 0; k < 3; k++) cands[nc][k] = 0.5 * (pu[k] + pv[k]);
    nc++;
    memcpy(cands[nc++], pu, sizeof(double) * 3);
    memcpy(cands[nc++], pv, sizeof(double) * 3);
    int first = 0;
    if (vol) {
        const double g2 = vp_v3_dot(vol, vol);
        const int nfree = nc;
        if (posed) { /* min over the plane: x = opt - lambda A^-1 g, lambda from g . x = k */
            double u[3], y[3];
            solve3(A, vol, det, u);
            const double gu = vp_v3_dot(vol, u);
            if (gu > 0) {
                const double lambda = (vp_v3_dot(vol, opt) - vol[3]) / gu;
                for (int k = 0; k < 3; k++) y[k] = opt[k] - lambda * u[k];
                if (near_edge(pu, pv, y)) memcpy(cands[nc++], y, sizeof y);
            }
        }
        for (int i = 0; i < nfree; i++) {
            double y[3], t = (vol[3] - vp_v3_dot(vol, cands[i])) / g2;
            for (int k = 0; k < 3; k++) y[k] = cands[i][k] + t * vol[k];
            if (near_edge(pu, pv, y)) memcpy(cands[nc++], y, sizeof y);
        }
        if (nc > nfree) first = nfree;
    }
    double best = INFINITY;
    for (int i = first; i < nc; i++) {
        double c = quad_eval(q, cands[i]);
        if (c < best) best = c, memcpy(x, cands[i], sizeof(double) * 3);
    }
    *cost = best < 0 ? 0 : best;
}

/* The plane of the collapse points of (a, b) that move no volume between the two tissues of its
 * star (Lindstrom & Turk 1998's volume preservation): with every face oriented by its sides, six
 * times the signed volume between the old star and the new fan around x is g . (x - pa) - h,
 * linear in x (each new face holds x once; an old face of a holds pa, the origin, so only b's
 * faces off the edge add to h). Placed on it, a collapse keeps both tissues' volumes exactly:
 * the quadric optimum of a curved interface lies on the chords, and collapses there shrank the
 * 2 mm head's fitted CSF by 2.9 % through decimation to 3000 faces. Into vol as g and k = g . pa
 * + h; 0 when the faces do not all separate one pair of tissues, or g vanishes (a flat fan's own
 * plane is the surface's, and g is its normal times twice its area). */
static int volume_plane(const dctx *D, int32_t a, int32_t b, double *vol)
{
    const double *O = pos(D, a);
    const uint16_t *s0 = D->side + 2 * (size_t)D->vf[a].f[0];
    double g[3] = {0, 0, 0}, h = 0;
    for (int k = 0; k < 2; k++) {
        const int32_t n = k ? b : a, o = k ? a : b;
        const flist *l = &D->vf[n];
        for (int32_t i = 0; i < l->n; i++) {
            const int32_t *t = tri(D, l->f[i]);
            const uint16_t *s = D->side + 2 * (size_t)l->f[i];
            const double sg = s[0] == s0[0] && s[1] == s0[1] ? 1 : s[0] == s0[1] && s[1] == s0[0] ? -1 : 0;
            if (sg == 0) return 0;
            if (has_node(t, o)) continue; /* a face on the edge: gone, and its old term 0 */
            const int32_t p = follows(t, n), r = follows(t, p);
            double dp[3], dr[3], c[3];
            vp_v3_sub(pos(D, p), O, dp), vp_v3_sub(pos(D, r), O, dr), vp_v3_cross(dp, dr, c);
            for (int e = 0; e < 3; e++) g[e] += sg * c[e];
            if (k) {
                double dn[3];
                vp_v3_sub(pos(D, n), O, dn);
                h += sg * vp_v3_dot(dn, c);
            }
        }
    }
    double e[3];
    vp_v3_sub(pos(D, b), O, e);
    if (!(vp_v3_dot(g, g) > 1e-12 * vp_v3_dot(e, e) * vp_v3_dot(e, e))) return 0;
    memcpy(vol, g, sizeof g);
    vol[3] = vp_v3_dot(g, O) + h;
    return 1;
}

/* How (a, b) may collapse under the junction rule; 0 when never. A regular node goes into its
 * neighbour (any kind) at that neighbour's place when the neighbour is on a junction; two curve
 * nodes of a junction edge meet on that edge; a curve node goes into a corner at the corner. */
static int plan(const dctx *D, int32_t a, int32_t b, int32_t *keep, int32_t *gone, double *x, double *cost, double *area);

/* The collapse under the error bound: the area-weighted plane quadrics sum their weights on the
 * diagonal (a11 + a22 + a33 = sum of w |n|^2), so cost / area is the mean squared distance of the new
 * point from the planes the collapse merges. */
int vp_dec_plan(const dctx *D, int32_t a, int32_t b, int32_t *keep, int32_t *gone, double *x, double *cost)
{
    double area;
    if (!plan(D, a, b, keep, gone, x, cost, &area)) return 0;
    return !(D->err2 > 0 && *cost > D->err2 * area);
}

static int plan(const dctx *D, int32_t a, int32_t b, int32_t *keep, int32_t *gone, double *x, double *cost, double *area)
{
    int ka = D->kind[a], kb = D->kind[b];
    double q[10];
    for (int i = 0; i < 10; i++) q[i] = D->Q[10 * (size_t)a + i] + D->Q[10 * (size_t)b + i];
    *area = q[0] + q[4] + q[7];
    if (ka == VP_MM_REGULAR && kb == VP_MM_REGULAR) {
        *keep = a, *gone = b;
        double vol[4];
        best_free(q, pos(D, a), pos(D, b), volume_plane(D, a, b, vol) ? vol : NULL, x, cost);
        return 1;
    }
    if (ka != VP_MM_REGULAR && kb != VP_MM_REGULAR) {
        if ((ka == VP_MM_CORNER && kb == VP_MM_CORNER) || !vp_dec_is_junction(D, a, b)) return 0;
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

