/* Sub-voxel face conductances: the face formula (series resistance of the two parts of the
 * centre-centre segment, times the aperture) and its sigma derivative; interface fractions from
 * smoothed labels reproduce 1/2 on grid-aligned interfaces and locate a tilted plane better than
 * the staircase does; apertures are 1 where the body surface is grid-aligned; the assembly's
 * face-by-face route (sv.labels) builds the same system as the full-box arrays, bit for bit, and
 * the row access (vp_fd_system_row) matches the face queries. */
#include <math.h>
#include <stdio.h>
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
    vp_fd_subvoxel sv = {{fx, NULL, NULL}, {ax, NULL, NULL}, NULL, 0, NULL, NULL, NULL};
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

    /* 4: the assembly's face-by-face path (sv.labels) builds exactly the system of the full-box
     * arrays: nested spheres in air (a core, a shell three voxels thick and a one-voxel shell,
     * which keeps its staircase faces), every face and both dg/dsigma compared bit for bit */
    for (int k = 0; k < N; k++)
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) {
                size_t c = idx(i, j, k);
                double r = sqrt((i - 7.6) * (i - 7.6) + (j - 8.2) * (j - 8.2) + (k - 7.9) * (k - 7.9));
                lab[c] = r < 3.1 ? 1 : (r < 6.1 ? 2 : (r < 7.0 ? 3 : 0));
                static const float sg[5] = {0.0f, 0.33f, 1.79f, 0.01f, 0.33f};
                sig[c] = sg[lab[c]];
            }
    VP_CHECK_OK(vp_fd_subvoxel_from_labels(n, lab, sig, 1.0, &sv));
    vp_fd_system *sa = NULL, *sb = NULL;
    VP_CHECK_OK(vp_fd_system_create(&sa, n, h, sig, VP_FACES_SUBVOXEL, &sv));
    vp_fd_subvoxel sl = {{NULL, NULL, NULL}, {NULL, NULL, NULL}, lab, 1.0, NULL, NULL, NULL};
    VP_CHECK_OK(vp_fd_system_create(&sb, n, h, sig, VP_FACES_SUBVOXEL, &sl));
    if (!sa || !sb) VP_TEST_END();
    int diff = 0, cut = 0, moved = 0;
    for (size_t c = 0; c < (size_t)N * N * N; c++)
        for (int a = 0; a < 3; a++) {
            double ga = vp_fd_system_face(sa, a, c), gb = vp_fd_system_face(sb, a, c);
            diff += ga != gb;
            for (int side = 0; side < 2; side++)
                diff += vp_fd_system_face_dsigma(sa, a, c, side) != vp_fd_system_face_dsigma(sb, a, c, side);
            cut += sv.aperture[a][c] < 1 && ga > 0;
            moved += sv.frac[a][c] != 0.5f && ga > 0;
        }
    fprintf(stderr, "spheres: %d cut faces, %d moved interfaces, %d differences\n", cut, moved, diff);
    VP_CHECK(cut > 100 && moved > 100);
    VP_CHECK(diff == 0);
    /* the row access the fields use: each box row's span holds every conducting cell of the row,
     * and its face conductances are the ones vp_fd_system_face gives */
    int row_bad = 0, spans = 0;
    for (int k = 0; k < N; k++)
        for (int j = 0; j < N; j++) {
            int i0 = -1;
            const float *g[3];
            int len = vp_fd_system_row(sb, j, k, &i0, g);
            spans += len > 0;
            for (int i = 0; i < N; i++) {
                int in = len > 0 && i >= i0 && i < i0 + len;
                if (!in && sig[idx(i, j, k)] > 0) row_bad++;
                for (int a = 0; a < 3 && in; a++) row_bad += g[a][i - i0] != (float)vp_fd_system_face(sb, a, idx(i, j, k));
            }
        }
    VP_CHECK(spans > 50);
    VP_CHECK(row_bad == 0);
    vp_fd_system_free(sa), vp_fd_system_free(sb);
    vp_fd_subvoxel_free(&sv);
    free(lab), free(sig), free(fx), free(ax);
    VP_TEST_END();
}
