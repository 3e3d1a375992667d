/* Scalp arcs: the scalp curve in the plane of its end points and a via point, found by casting
 * rays in that plane from the chord's midpoint to the 0.5 level of the trilinear body indicator,
 * and measured by its length over the scalp. The proportional arcs of the 10-10 system
 * (positions1010.c) and the landmark detector's profiles (landmarks_detect.c) are built on it. */
#include "scalp_arc.h"

#include <math.h>

#include "vp_labels_scan.h" /* vp_body_mask_at */

int vp_normalise3(double *a)
{
    double n = sqrt(vp_dot3(a, a));
    if (!(n > 1e-12)) return 0;
    for (int i = 0; i < 3; i++) a[i] /= n;
    return 1;
}

int vp_body_inside(const vp_labels *v, const double x_mm[3])
{
    const vp_grid *g = &v->grid;
    double q[3];
    vp_grid_to_index(g, x_mm, q);
    int i0[3];
    double f[3];
    const int n[3] = {g->nx, g->ny, g->nz};
    for (int a = 0; a < 3; a++) {
        double fl = floor(q[a]);
        /* far outside the grid: no body (and no integer overflow in the casts below) */
        if (!(fl > -2 && fl < n[a] + 1)) return 0;
        i0[a] = (int)fl;
        f[a] = q[a] - fl;
    }
    /* the eight corners' body bits first: a ray's samples lie mostly deep inside the body or in
     * the air, where the weights (summing to 1) need not be formed (most of a 10-10 position's
     * cost, 12 arcs of 721 rays marched in half-voxel steps) */
    unsigned in = 0;
    if (v->labels && i0[0] >= 0 && i0[0] + 1 < n[0] && i0[1] >= 0 && i0[1] + 1 < n[1] && i0[2] >= 0 && i0[2] + 1 < n[2]) {
        /* (the usual case: every corner in the grid, no bounds to test) */
        const size_t sy = (size_t)n[0], sz = sy * (size_t)n[1];
        const uint16_t *l = v->labels + vp_grid_index(g, i0[0], i0[1], i0[2]);
        const size_t o[8] = {0, 1, sy, sy + 1, sz, sz + 1, sz + sy, sz + sy + 1};
        for (int c = 0; c < 8; c++) in |= (unsigned)(l[o[c]] != 0) << c;
    } else {
        for (int c = 0; c < 8; c++) {
            const int ii[3] = {i0[0] + (c & 1), i0[1] + ((c >> 1) & 1), i0[2] + ((c >> 2) & 1)};
            const int inside = ii[0] >= 0 && ii[0] < n[0] && ii[1] >= 0 && ii[1] < n[1] && ii[2] >= 0 && ii[2] < n[2];
            /* the labels, or without them (a placement from the streamed pass) the body mask */
            if (inside && (v->labels ? v->labels[vp_grid_index(g, ii[0], ii[1], ii[2])] != 0
                                     : vp_body_mask_at(v->body, ii[0], ii[1], ii[2])))
                in |= 1u << c;
        }
    }
    if (in == 0 || in == 0xffu) return in != 0;
    double val = 0;
    for (int c = 0; c < 8; c++) {
        double wgt = 1;
        for (int a = 0; a < 3; a++) wgt *= ((c >> a) & 1) ? f[a] : 1 - f[a];
        if (wgt != 0 && (in >> c & 1u)) val += wgt;
    }
    return val >= 0.5;
}

double vp_ray_to_scalp(const vp_labels *v, const double o[3], const double d[3])
{
    const vp_grid *g = &v->grid;
    double hmin = fmin(g->spacing_mm[0], fmin(g->spacing_mm[1], g->spacing_mm[2]));
    double step = 0.5 * hmin;
    double ext = g->nx * g->spacing_mm[0] + g->ny * g->spacing_mm[1] + g->nz * g->spacing_mm[2];
    double t_in = -1;
    for (double t = 0; t < ext; t += step) {
        double x[3] = {o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]};
        if (vp_body_inside(v, x)) t_in = t;
        else if (t_in >= 0 && t - t_in > 30.0) break;
    }
    if (t_in < 0) return -1;
    double lo = t_in, hi = t_in + step;
    for (int it = 0; it < 30; it++) {
        double mid = 0.5 * (lo + hi);
        double x[3] = {o[0] + mid * d[0], o[1] + mid * d[1], o[2] + mid * d[2]};
        if (vp_body_inside(v, x)) lo = mid;
        else hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* The direction of sample k: theta from 0 (towards A) to pi (towards B) in the arc's plane. */
static void arc_dir(const vp_scalp_arc *arc, int k, double d[3])
{
    const double th = M_PI * k / (VP_ARC_SAMPLES - 1);
    for (int i = 0; i < 3; i++) d[i] = cos(th) * arc->u[i] + sin(th) * arc->w[i];
}

vp_status vp_scalp_arc_build(const vp_labels *v, const double A[3], const double B[3], const double via[3],
                             const char *what, vp_scalp_arc *arc)
{
    for (int i = 0; i < 3; i++) {
        arc->o[i] = 0.5 * (A[i] + B[i]);
        arc->u[i] = A[i] - arc->o[i];
    }
    if (!vp_normalise3(arc->u)) return vp_error_set(VP_ERR_ARG, "scalp arc %s: its end points coincide", what);
    double r[3] = {via[0] - arc->o[0], via[1] - arc->o[1], via[2] - arc->o[2]};
    double ru = vp_dot3(r, arc->u);
    for (int i = 0; i < 3; i++) arc->w[i] = r[i] - ru * arc->u[i];
    if (!vp_normalise3(arc->w)) return vp_error_set(VP_ERR_ARG, "scalp arc %s: the landmarks are collinear", what);
    /* the rays on the threads (a 10-10 position casts 12 arcs' rays, most of a solve's domain
     * stage at 1 mm), each sample's distance into s[k] first, then the points and lengths */
#pragma omp parallel for schedule(dynamic, 16)
    for (int k = 0; k < VP_ARC_SAMPLES; k++) {
        double d[3];
        arc_dir(arc, k, d);
        arc->s[k] = vp_ray_to_scalp(v, arc->o, d);
    }
    for (int k = 0; k < VP_ARC_SAMPLES; k++) {
        double d[3];
        arc_dir(arc, k, d);
        const double t = arc->s[k];
        if (t < 0)
            return vp_error_set(VP_ERR_ARG, "scalp arc %s: no scalp found from the landmarks (are they on this volume?)",
                                what);
        for (int i = 0; i < 3; i++) arc->p[k][i] = arc->o[i] + t * d[i];
        arc->s[k] = 0;
        if (k > 0) {
            double e[3] = {arc->p[k][0] - arc->p[k - 1][0], arc->p[k][1] - arc->p[k - 1][1],
                           arc->p[k][2] - arc->p[k - 1][2]};
            arc->s[k] = arc->s[k - 1] + sqrt(vp_dot3(e, e));
        }
    }
    return VP_OK;
}

void vp_scalp_arc_at_length(const vp_scalp_arc *arc, double s, double out[3])
{
    int k = 1;
    while (k < VP_ARC_SAMPLES - 1 && arc->s[k] < s) k++;
    double ds = arc->s[k] - arc->s[k - 1];
    double f = ds > 0 ? (s - arc->s[k - 1]) / ds : 0;
    f = fmin(fmax(f, 0), 1);
    for (int i = 0; i < 3; i++) out[i] = (1 - f) * arc->p[k - 1][i] + f * arc->p[k][i];
}

void vp_scalp_arc_at(const vp_scalp_arc *arc, double frac, double out[3])
{
    vp_scalp_arc_at_length(arc, frac * vp_scalp_arc_length(arc), out);
}

double vp_scalp_arc_length_of(const vp_scalp_arc *arc, const double q[3])
{
    double r[3] = {q[0] - arc->o[0], q[1] - arc->o[1], q[2] - arc->o[2]};
    double th = atan2(vp_dot3(r, arc->w), vp_dot3(r, arc->u));
    if (th < 0) th = 0;
    double x = th / M_PI * (VP_ARC_SAMPLES - 1);
    int k = (int)floor(x);
    if (k >= VP_ARC_SAMPLES - 1) return vp_scalp_arc_length(arc);
    double f = x - k;
    return (1 - f) * arc->s[k] + f * arc->s[k + 1];
}
