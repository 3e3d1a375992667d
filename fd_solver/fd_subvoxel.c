/* Sub-voxel interface positions and cut-cell apertures from a label volume, for the
 * VP_FACES_SUBVOXEL face conductances: each tissue's indicator is smoothed with a Gaussian
 * (sigma in voxels) around the two cells of a face, the interface is placed where the level set
 * u_A - u_B of the two tissues crosses zero on the centre-centre segment (linear interpolation),
 * and at the body surface the face aperture follows from the distance to the smoothed surface of
 * the conducting region, d = sigma * Phi^-1(u), as for a locally planar surface. A smooth
 * level-set surface instead of the staircase is what halves the field error of a resistive
 * skull (issue 3); with grid-aligned interfaces it reproduces f = 1/2 and aperture 1. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "vp_fd_system.h"

#define SV_MAXW 4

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

/* Gaussian-weighted fractions around cell (i,j,k): of label A, of label B, of conducting cells */
static void smoothed(const int n[3], const uint16_t *lab, const float *sig, const double *w, int W, int i, int j,
                     int k, uint16_t A, uint16_t B, double *uA, double *uB, double *uC)
{
    double sa = 0, sb = 0, sc = 0, sw = 0;
    for (int dk = -W; dk <= W; dk++) {
        int kk = k + dk < 0 ? 0 : (k + dk >= n[2] ? n[2] - 1 : k + dk); /* clamp: edges continue */
        for (int dj = -W; dj <= W; dj++) {
            int jj = j + dj < 0 ? 0 : (j + dj >= n[1] ? n[1] - 1 : j + dj);
            const double wjk = w[abs(dj)] * w[abs(dk)];
            const size_t row = (size_t)n[0] * ((size_t)jj + (size_t)n[1] * (size_t)kk);
            for (int di = -W; di <= W; di++) {
                int ii = i + di < 0 ? 0 : (i + di >= n[0] ? n[0] - 1 : i + di);
                double ww = wjk * w[abs(di)];
                size_t c = row + (size_t)ii;
                sw += ww;
                if (lab[c] == A) sa += ww;
                else if (lab[c] == B) sb += ww;
                if (sig[c] > 0) sc += ww;
            }
        }
    }
    *uA = sa / sw, *uB = sb / sw, *uC = sc / sw;
}

vp_status vp_fd_subvoxel_from_labels(const int n[3], const uint16_t *labels, const float *sigma, double smooth_vox,
                                     vp_fd_subvoxel *sv)
{
    memset(sv, 0, sizeof *sv);
    if (!(smooth_vox > 0) || smooth_vox > SV_MAXW / 2.0)
        return vp_error_set(VP_ERR_ARG, "solver: sub-voxel smoothing of %g voxels is outside (0, %g]", smooth_vox,
                            SV_MAXW / 2.0);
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
    const int W = (int)ceil(2 * smooth_vox);
    double w[SV_MAXW + 1];
    for (int q = 0; q <= W; q++) w[q] = exp(-0.5 * q * q / (smooth_vox * smooth_vox));
    const size_t stride[3] = {1, n0, n01};
#pragma omp parallel for schedule(dynamic, 1)
    for (int k = 0; k < n[2]; k++)
        for (int j = 0; j < n[1]; j++)
            for (int i = 0; i < n[0]; i++) {
                const size_t c = (size_t)i + n0 * (size_t)j + n01 * (size_t)k;
                const int ijk[3] = {i, j, k};
                for (int d = 0; d < 3; d++) {
                    fr[d][c] = 0.5f;
                    ap[d][c] = 1.0f;
                    if (ijk[d] + 1 >= n[d] || !(sigma[c] > 0)) continue;
                    const size_t cn = c + stride[d];
                    if (!(sigma[cn] > 0)) continue;
                    /* near the body surface? (any non-conducting cell within the window) */
                    int near_air = 0;
                    for (int q = -W; q <= W + 1 && !near_air; q++)
                        for (int e = 0; e < 3 && !near_air; e++) {
                            int p[3] = {i, j, k};
                            p[e] += q;
                            if (p[e] < 0 || p[e] >= n[e]) continue;
                            if (!(sigma[(size_t)p[0] + n0 * (size_t)p[1] + n01 * (size_t)p[2]] > 0)) near_air = 1;
                        }
                    if (labels[c] == labels[cn] && !near_air) continue;
                    int nb[3] = {i, j, k};
                    nb[d]++;
                    double a0, b0, c0, a1, b1, c1;
                    smoothed(n, labels, sigma, w, W, i, j, k, labels[c], labels[cn], &a0, &b0, &c0);
                    smoothed(n, labels, sigma, w, W, nb[0], nb[1], nb[2], labels[c], labels[cn], &a1, &b1, &c1);
                    if (labels[c] != labels[cn]) {
                        double p0 = a0 - b0, p1 = a1 - b1; /* > 0 on c's side */
                        double f = 0.5;
                        if (p0 > 0 && p1 < 0) f = p0 / (p0 - p1);
                        else if (p0 <= 0) f = 0.05; /* thin feature of c's tissue: keep a sliver */
                        else f = 0.95;
                        fr[d][c] = (float)(f < 0.05 ? 0.05 : (f > 0.95 ? 0.95 : f));
                    }
                    if (near_air) {
                        /* distance (voxels) of the face centre below the smoothed body surface */
                        double u = 0.5 * (c0 + c1);
                        double dist = smooth_vox * norm_inv(u < 1e-6 ? 1e-6 : (u > 1 - 1e-6 ? 1 - 1e-6 : u));
                        double a = dist + 0.5;
                        ap[d][c] = (float)(a < 0.05 ? 0.05 : (a > 1 ? 1 : a));
                    }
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
