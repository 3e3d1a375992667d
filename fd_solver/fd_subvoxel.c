/* Sub-voxel interface positions and cut-cell apertures from a label volume, for the
 * VP_FACES_SUBVOXEL face conductances: each tissue's indicator is smoothed with a Gaussian
 * (sigma in voxels) around the two cells of a face, the interface is placed where the level set
 * u_A - u_B of the two tissues crosses zero on the centre-centre segment (linear interpolation),
 * except beside a layer at most the window's half width thick along the axis, which keeps its
 * staircase faces (and so its thickness),
 * and at the body surface the face aperture follows from the distance to the smoothed surface of
 * the conducting region, d = sigma * Phi^-1(u), as for a locally planar surface. A smooth
 * level-set surface instead of the staircase is what halves the field error of a resistive
 * skull (issue 3); with grid-aligned interfaces it reproduces f = 1/2 and aperture 1. The
 * per-face kernel (vp_sv_face) serves both the full-box arrays of vp_fd_subvoxel_from_labels and
 * the assembly, which derives the faces on the fly (fd_system.c). This is the scheme for label
 * volumes without a geometry of their own (segmented, NIfTI); the phantoms and voxelized meshes
 * carry one (core/vp_geometry.h, fd_solver/face_geometry.c). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "vp_mg.h"

/* inverse of the standard normal CDF (Acklam's rational approximation, |error| < 1.2e-9) */
static double norm_inv(double p)
{
    static const double a[6] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                                1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
    static const double b[5] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                                6.680131188771972e+01,  -1.328068155288572e+01};
    static const double c[6] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                                -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
    static const double d[4] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                                3.754408661907416e+00};
    if (p <= 0) return -HUGE_VAL;
    if (p >= 1) return HUGE_VAL;
    if (p < 0.02425) {
        double q = sqrt(-2 * log(p));
        return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
               ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
    }
    if (p > 1 - 0.02425) return -norm_inv(1 - p);
    double q = p - 0.5, r = q * q;
    return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
           (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
}

vp_status vp_sv_init(vp_sv_ctx *x, const int n[3], const uint16_t *labels, const float *sigma, double smooth_vox)
{
    memset(x, 0, sizeof *x);
    if (!(smooth_vox > 0) || smooth_vox > VP_SV_MAXW / 2.0)
        return vp_error_set(VP_ERR_ARG, "solver: sub-voxel smoothing of %g voxels is outside (0, %g]", smooth_vox,
                            VP_SV_MAXW / 2.0);
    for (int d = 0; d < 3; d++) x->n[d] = n[d];
    x->stride[0] = 1, x->stride[1] = (size_t)n[0], x->stride[2] = (size_t)n[0] * (size_t)n[1];
    x->lab = labels, x->sig = sigma, x->smooth = smooth_vox;
    x->W = (int)ceil(2 * smooth_vox);
    for (int q = 0; q <= x->W; q++) x->w[q] = exp(-0.5 * q * q / (smooth_vox * smooth_vox));
    x->sw_inner = 0; /* the window's weight sum, accumulated in the order smoothed() uses */
    for (int dk = -x->W; dk <= x->W; dk++)
        for (int dj = -x->W; dj <= x->W; dj++)
            for (int di = -x->W; di <= x->W; di++) x->sw_inner += x->w[abs(dj)] * x->w[abs(dk)] * x->w[abs(di)];
    return VP_OK;
}

int vp_sv_near_air(const vp_sv_ctx *x, int i, int j, int k)
{
    const int W = x->W, p0[3] = {i, j, k};
    const size_t c = (size_t)i + x->stride[1] * (size_t)j + x->stride[2] * (size_t)k;
    for (int e = 0; e < 3; e++) {
        int lo = p0[e] - W < 0 ? -p0[e] : -W, hi = p0[e] + W + 1 >= x->n[e] ? x->n[e] - 1 - p0[e] : W + 1;
        for (int q = lo; q <= hi; q++)
            if (!(x->sig[(size_t)((long)c + (long)q * (long)x->stride[e])] > 0)) return 1;
    }
    return 0;
}

/* Gaussian-weighted fractions around cell (i,j,k): of label A, of label B and (want_c) of
 * conducting cells; the window is clamped at the box edges (edges continue) */
static void smoothed(const vp_sv_ctx *x, int i, int j, int k, uint16_t A, uint16_t B, int want_c, double *uA,
                     double *uB, double *uC)
{
    const int W = x->W, *n = x->n;
    const double *w = x->w;
    double sa = 0, sb = 0, sc = 0, sw = 0;
    if (i >= W && j >= W && k >= W && i + W < n[0] && j + W < n[1] && k + W < n[2]) {
        /* inside the box (nearly every cell): no clamping, and adding 0 instead of branching,
         * which gives the same sums bit for bit; sw is the same for every such cell */
        for (int dk = -W; dk <= W; dk++)
            for (int dj = -W; dj <= W; dj++) {
                const double wjk = w[abs(dj)] * w[abs(dk)];
                const size_t row = x->stride[1] * (size_t)(j + dj) + x->stride[2] * (size_t)(k + dk) + (size_t)i;
                const uint16_t *lab = x->lab + row;
                const float *sig = x->sig + row;
                for (int di = -W; di <= W; di++) {
                    double ww = wjk * w[abs(di)];
                    sa += lab[di] == A ? ww : 0.0;
                    sb += lab[di] == B && B != A ? ww : 0.0;
                    if (want_c) sc += sig[di] > 0 ? ww : 0.0;
                }
            }
        *uA = sa / x->sw_inner, *uB = sb / x->sw_inner, *uC = sc / x->sw_inner;
        return;
    }
    for (int dk = -W; dk <= W; dk++) {
        int kk = k + dk < 0 ? 0 : (k + dk >= n[2] ? n[2] - 1 : k + dk);
        for (int dj = -W; dj <= W; dj++) {
            int jj = j + dj < 0 ? 0 : (j + dj >= n[1] ? n[1] - 1 : j + dj);
            const double wjk = w[abs(dj)] * w[abs(dk)];
            const size_t row = x->stride[1] * (size_t)jj + x->stride[2] * (size_t)kk;
            const uint16_t *lab = x->lab + row;
            const float *sig = x->sig + row;
            for (int di = -W; di <= W; di++) {
                int ii = i + di < 0 ? 0 : (i + di >= n[0] ? n[0] - 1 : i + di);
                double ww = wjk * w[abs(di)];
                sw += ww;
                if (lab[ii] == A) sa += ww;
                else if (lab[ii] == B) sb += ww;
                if (want_c && sig[ii] > 0) sc += ww;
            }
        }
    }
    *uA = sa / sw, *uB = sb / sw, *uC = sc / sw;
}

/* How many cells of tissue t follow each other from cell c along axis d in direction dir (c
 * included), counted up to the window's half width + 1. */
static int run_length(const vp_sv_ctx *x, size_t c, int d, int dir, uint16_t t)
{
    int pos = (int)(c / x->stride[d] % (size_t)x->n[d]), run = 0;
    while (run <= x->W && pos >= 0 && pos < x->n[d] && x->lab[c] == t) {
        run++;
        pos += dir;
        c = dir > 0 ? c + x->stride[d] : c - x->stride[d];
    }
    return run;
}

void vp_sv_face(const vp_sv_ctx *x, int i, int j, int k, int d, int near_air, vp_sv_cache *cache, float *frac,
                float *aperture)
{
    const size_t c = (size_t)i + x->stride[1] * (size_t)j + x->stride[2] * (size_t)k, cn = c + x->stride[d];
    const uint16_t A = x->lab[c], B = x->lab[cn];
    *frac = 0.5f;
    *aperture = 1.0f;
    if (A == B && !near_air) return;
    int nb[3] = {i, j, k};
    nb[d]++;
    double a0, b0, c0, a1, b1, c1;
    int q = 0;
    while (cache && q < cache->n && cache->B[q] != B) q++;
    if (cache && q < cache->n) {
        a0 = cache->u[q][0], b0 = cache->u[q][1], c0 = cache->u[q][2];
    } else {
        smoothed(x, i, j, k, A, B, near_air, &a0, &b0, &c0);
        if (cache && cache->n < 3) {
            cache->B[cache->n] = B;
            cache->u[cache->n][0] = a0, cache->u[cache->n][1] = b0, cache->u[cache->n][2] = c0;
            cache->n++;
        }
    }
    smoothed(x, nb[0], nb[1], nb[2], A, B, near_air, &a1, &b1, &c1);
    if (A != B && (run_length(x, c, d, -1, A) <= x->W || run_length(x, cn, d, +1, B) <= x->W)) {
        /* a layer at most the window's half width thick along the axis: its smoothed indicator
         * never reaches 1/2 (one voxel: 0.40) and the window sees its far side, so any level of
         * it would thin the layer; the staircase face keeps its thickness exactly */
        *frac = 0.5f;
    } else if (A != B) {
        double p0 = a0 - b0, p1 = a1 - b1; /* > 0 on c's side */
        double f = 0.5;
        if (p0 > 0 && p1 < 0) f = p0 / (p0 - p1);
        else if (p0 <= 0) f = 0.05; /* thin feature of c's tissue: keep a sliver */
        else f = 0.95;
        *frac = (float)(f < 0.05 ? 0.05 : (f > 0.95 ? 0.95 : f));
    }
    if (near_air) {
        /* distance (voxels) of the face centre below the smoothed body surface */
        double u = 0.5 * (c0 + c1);
        double dist = x->smooth * norm_inv(u < 1e-6 ? 1e-6 : (u > 1 - 1e-6 ? 1 - 1e-6 : u));
        double a = dist + 0.5;
        *aperture = (float)(a < 0.05 ? 0.05 : (a > 1 ? 1 : a));
    }
}

vp_status vp_fd_subvoxel_from_labels(const int n[3], const uint16_t *labels, const float *sigma, double smooth_vox,
                                     vp_fd_subvoxel *sv)
{
    memset(sv, 0, sizeof *sv);
    vp_sv_ctx x;
    vp_status st = vp_sv_init(&x, n, labels, sigma, smooth_vox);
    if (st) return st;
    const size_t n0 = (size_t)n[0], n01 = n0 * (size_t)n[1], N = n01 * (size_t)n[2];
    float *fr[3], *ap[3];
    for (int d = 0; d < 3; d++) {
        fr[d] = malloc(N * sizeof(float));
        ap[d] = malloc(N * sizeof(float));
        if (!fr[d] || !ap[d]) {
            for (int e = 0; e <= d; e++) free(fr[e]), free(ap[e]);
            return vp_error_set(VP_ERR_MEM, "solver: out of memory for sub-voxel data of %zu cells", N);
        }
    }
#pragma omp parallel for schedule(dynamic, 1)
    for (int k = 0; k < n[2]; k++)
        for (int j = 0; j < n[1]; j++)
            for (int i = 0; i < n[0]; i++) {
                const size_t c = (size_t)i + n0 * (size_t)j + n01 * (size_t)k;
                const int ijk[3] = {i, j, k};
                int near_air = -1; /* not known yet */
                vp_sv_cache cache = {0};
                for (int d = 0; d < 3; d++) {
                    fr[d][c] = 0.5f;
                    ap[d][c] = 1.0f;
                    if (ijk[d] + 1 >= n[d] || !(sigma[c] > 0) || !(sigma[c + x.stride[d]] > 0)) continue;
                    if (near_air < 0) near_air = vp_sv_near_air(&x, i, j, k);
                    vp_sv_face(&x, i, j, k, d, near_air, &cache, &fr[d][c], &ap[d][c]);
                }
            }
    for (int d = 0; d < 3; d++) {
        sv->frac[d] = fr[d];
        sv->aperture[d] = ap[d];
    }
    return VP_OK;
}
void vp_fd_subvoxel_free(vp_fd_subvoxel *sv)
{
    for (int d = 0; d < 3; d++) {
        free((void *)sv->frac[d]);
        free((void *)sv->aperture[d]);
        sv->frac[d] = sv->aperture[d] = NULL;
    }
}
