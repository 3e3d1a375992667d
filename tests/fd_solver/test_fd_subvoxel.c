/* Sub-voxel face conductances: the face formula (series resistance of the two parts of the
 * centre-centre segment, times the aperture) and its sigma derivative; interface fractions from
 * smoothed labels reproduce 1/2 on grid-aligned interfaces and locate a tilted plane better than
 * the staircase does; apertures are 1 where the body surface is grid-aligned. */
#include <stdlib.h>
#include <string.h>

#include "vp_fd_system.h"
#include "vp_test.h"

#define N 16

static size_t idx(int i, int j, int k) { return (size_t)i + N * ((size_t)j + N * (size_t)k); }

int main(void)
{
    const int n[3] = {N, N, N};
    const double h[3] = {1e-3, 1e-3, 1e-3}, A = 1e-6 / 1e-3;
    uint16_t *lab = malloc(sizeof(uint16_t) * N * N * N);
    float *sig = malloc(sizeof(float) * N * N * N);
    /* 1: the face formula with given fractions and apertures */
    float *fx = malloc(sizeof(float) * N * N * N), *ax = malloc(sizeof(float) * N * N * N);
    for (size_t c = 0; c < (size_t)N * N * N; c++) sig[c] = (c % N) < 8 ? 0.3f : 0.01f, fx[c] = 0.8f, ax[c] = 0.6f;
    vp_fd_subvoxel sv = {{fx, NULL, NULL}, {ax, NULL, NULL}};
    vp_fd_system *s = NULL;
    VP_CHECK_OK(vp_fd_system_create(&s, n, h, sig, VP_FACES_SUBVOXEL, &sv));
    if (!s) VP_TEST_END();
    double g = vp_fd_system_face(s, 0, idx(7, 3, 3));
    VP_CHECK_REL(g, 0.6 * A / (0.8 / 0.3 + 0.2 / 0.01), 1e-6);
    VP_CHECK_REL(vp_fd_system_face(s, 1, idx(7, 3, 3)), A * 0.3, 1e-6); /* y: no data = harmonic */
    /* dg/dsigma against a finite difference of the formula */
    double e = 1e-4, gp = 0.6 * A / (0.8 / (0.3 + e) + 0.2 / 0.01), gm = 0.6 * A / (0.8 / (0.3 - e) + 0.2 / 0.01);
    VP_CHECK_REL(vp_fd_system_face_dsigma(s, 0, idx(7, 3, 3), 0), (gp - gm) / (2 * e), 1e-5);
    gp = 0.6 * A / (0.8 / 0.3 + 0.2 / (0.01 + 1e-6)), gm = 0.6 * A / (0.8 / 0.3 + 0.2 / (0.01 - 1e-6));
    VP_CHECK_REL(vp_fd_system_face_dsigma(s, 0, idx(7, 3, 3), 1), (gp - gm) / 2e-6, 1e-5);
    vp_fd_system_free(s);
    fx[idx(2, 2, 2)] = 1.5f;
    VP_CHECK(vp_fd_system_create(&s, n, h, sig, VP_FACES_SUBVOXEL, &sv) == VP_ERR_ARG);

    /* 2: grid-aligned interface and body surface: f = 1/2, apertures 1, same as harmonic */
    for (int k = 0; k < N; k++)
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) {
                size_t c = idx(i, j, k);
                lab[c] = k >= 12 ? 0 : (i < 8 ? 1 : 2);
                sig[c] = lab[c] == 0 ? 0.0f : (lab[c] == 1 ? 0.3f : 0.01f);
            }
    VP_CHECK_OK(vp_fd_subvoxel_from_labels(n, lab, sig, 1.0, &sv));
    double maxdf = 0, minap = 1;
    for (int k = 0; k < 12; k++)
        for (int j = 0; j < N; j++) {
            double df = fabs(sv.frac[0][idx(7, j, k)] - 0.5);
            if (df > maxdf) maxdf = df;
            if (sv.aperture[0][idx(3, j, 11)] < minap) minap = sv.aperture[0][idx(3, j, 11)];
        }
    VP_CHECK(maxdf < 1e-6);
    VP_CHECK(minap > 0.9);
    vp_fd_subvoxel_free(&sv);

    /* 3: a tilted plane x = 7.3 - 0.37 y: the smoothed estimate beats the staircase's 1/2 */
    for (int k = 0; k < N; k++)
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) {
                size_t c = idx(i, j, k);
                lab[c] = i < 7.3 - 0.37 * (j - 8) ? 1 : 2;
                sig[c] = lab[c] == 1 ? 0.3f : 0.01f;
            }
    VP_CHECK_OK(vp_fd_subvoxel_from_labels(n, lab, sig, 1.0, &sv));
    double err_sv = 0, err_st = 0;
    int cnt = 0;
    for (int j = 3; j < N - 3; j++)
        for (int i = 0; i + 1 < N; i++) {
            size_t c = idx(i, j, 8);
            if (lab[c] == lab[c + 1]) continue;
            double ftrue = 7.3 - 0.37 * (j - 8) - i;
            err_sv += fabs(sv.frac[0][c] - ftrue);
            err_st += fabs(0.5 - ftrue);
            cnt++;
        }
    fprintf(stderr, "tilted plane: mean |f - f_true| = %.3f (smoothed labels) vs %.3f (staircase), %d faces\n",
            err_sv / cnt, err_st / cnt, cnt);
    VP_CHECK(cnt >= 8);
    VP_CHECK(err_sv < 0.6 * err_st);
    vp_fd_subvoxel_free(&sv);
    VP_CHECK(vp_fd_subvoxel_from_labels(n, lab, sig, 0.0, &sv) == VP_ERR_ARG);
    free(lab), free(sig), free(fx), free(ax);
    VP_TEST_END();
}
