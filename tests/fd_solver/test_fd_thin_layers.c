/* Resistive layers between two conductors, current across them: a bar of cells along x with a
 * fixed potential on its two end faces, whose resistance is the closed-form series value
 * (L - t)/(sigma_c A) + t/(sigma_l A) of a layer t thick.
 *  1. Exact geometry (core/vp_geometry.h, two plane fields x - x0 and x - x1): layers 0.4, 1,
 *     1.5, 2 and 3 voxels thick at offsets of 0, 0.13, 0.37, 0.5 and 0.81 voxel from the grid,
 *     contrast 1e3: the face model (fd_solver/face_geometry.c) gives the true slab within 1%
 *     (a one-voxel layer is exact to rounding: every segment crosses at most one interface).
 *  2. Labels only (the smoothed-indicator route of fd_subvoxel.c): a grid-aligned layer one, two
 *     and three voxels thick keeps its thickness (the sub-voxel faces equal the harmonic faces),
 *     where the former zero crossing of u_A - u_B thinned a one-voxel layer to about 0.4 of it. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_face_geom.h"
#include "vp_fd_system.h"
#include "vp_test.h"

#define NX 16
#define NY 3
#define NZ 3
#define H 1e-3 /* m */

static const double SIG_C = 0.3, SIG_L = 0.0003; /* conductor and layer (S/m) */

static size_t idx(int i, int j, int k) { return (size_t)i + NX * ((size_t)j + NY * (size_t)k); }

/* Resistance (ohm) between the end faces of the bar, the end cells' outer half cells included. */
static double bar_resistance(vp_fd_system *s, const uint16_t *lab, const float *sig_of)
{
    const double A = H * H;
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++) {
            VP_CHECK_OK(vp_fd_system_add_dirichlet(s, idx(0, j, k), 2 * sig_of[lab[idx(0, j, k)]] * A / H, 1.0));
            VP_CHECK_OK(vp_fd_system_add_dirichlet(s, idx(NX - 1, j, k), 2 * sig_of[lab[idx(NX - 1, j, k)]] * A / H, 0.0));
        }
    vp_fd_solve_opts o;
    vp_fd_solve_opts_default(&o);
    o.tol = 1e-12;
    o.max_iter = 500;
    double *phi = malloc(sizeof(double) * NX * NY * NZ);
    vp_fd_stats st;
    VP_CHECK_OK(vp_fd_solve(s, &o, phi, &st));
    double I = 0;
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++) I += 2 * sig_of[lab[idx(0, j, k)]] * A / H * (1.0 - phi[idx(0, j, k)]);
    free(phi);
    return 1.0 / I;
}

/* mm coordinates: voxel centres at x = i (mm), the bar's end faces at -0.5 and NX - 0.5 */
static double plane_field(int i, double x0) { return i - x0; }

static void geometry_layer(double x0, double t)
{
    const int n[3] = {NX, NY, NZ};
    vp_geometry geo;
    VP_CHECK_OK(vp_geometry_init(&geo, n, 3.0));
    const int lo[3] = {0, 0, 0}, hi[3] = {NX - 1, NY - 1, NZ - 1};
    int f0, f1;
    VP_CHECK_OK(vp_geometry_add_field(&geo, "left", lo, hi, 100.0f, &f0));
    VP_CHECK_OK(vp_geometry_add_field(&geo, "right", lo, hi, 100.0f, &f1));
    for (int f = 0; f < 2; f++) {
        float *b[2];
        for (int bi = 0; bi < 2; bi++) b[bi] = vp_levelset_alloc_block(&geo.field[f].ls, bi, 0, 0);
        for (int k = 0; k < 8; k++)
            for (int j = 0; j < 8; j++)
                for (int i = 0; i < 16; i++)
                    b[i / 8][(i % 8) + 8 * (j + 8 * k)] = (float)plane_field(i, f == 0 ? x0 : x0 + t);
    }
    /* tissue 1 left of x0 and right of x0 + t, tissue 2 (the layer) between */
    vp_geom_cond c_left = {(uint8_t)f0, 0, 0.0f}, c_layer = {(uint8_t)f1, 0, 0.0f};
    VP_CHECK_OK(vp_geometry_add_rule(&geo, 1, 1, &c_left));
    VP_CHECK_OK(vp_geometry_add_rule(&geo, 2, 1, &c_layer));
    VP_CHECK_OK(vp_geometry_add_rule(&geo, 1, 0, NULL));
    VP_CHECK_OK(vp_geometry_finish(&geo, NULL));
    /* the domain: labels are the tissue at the centres */
    vp_domain d;
    memset(&d, 0, sizeof d);
    d.grid = (vp_grid){NX, NY, NZ, {1, 1, 1}, {0, 0, 0}};
    d.labels = calloc(NX * NY * NZ, sizeof(uint16_t));
    d.owner = calloc(NX * NY * NZ, 1);
    d.pad_id = 3;
    float sig_of[4] = {0, (float)SIG_C, (float)SIG_L, 2.0f};
    float *sigma = malloc(sizeof(float) * NX * NY * NZ);
    float v[VP_GEOM_MAX_FIELDS];
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++)
            for (int i = 0; i < NX; i++) {
                vp_geometry_values(&geo, i, j, k, v);
                d.labels[idx(i, j, k)] = vp_geometry_tissue(&geo, v);
                sigma[idx(i, j, k)] = sig_of[d.labels[idx(i, j, k)]];
            }
    vp_face_geom fg;
    vp_face_geom_init(&fg, &geo, &d, sig_of);
    vp_fd_subvoxel sv;
    memset(&sv, 0, sizeof sv);
    sv.face_g = vp_face_geom_face_g;
    sv.face_ctx = &fg;
    vp_fd_system *s = NULL;
    const int nn[3] = {NX, NY, NZ};
    const double h[3] = {H, H, H};
    VP_CHECK_OK(vp_fd_system_create(&s, nn, h, sigma, VP_FACES_SUBVOXEL, &sv));
    if (s) {
        double R = bar_resistance(s, d.labels, sig_of), A = NY * NZ * H * H, L = NX * H;
        double Rt = (L - t * H) / (SIG_C * A) + t * H / (SIG_L * A);
        printf("geometry: layer %.2f voxels at x0 = %.2f: R %.6g ohm, slab %.6g ohm (%+.4f%%)\n", t, x0, R, Rt,
               100 * (R / Rt - 1));
        VP_CHECK_REL(R, Rt, 0.01);
        vp_fd_system_free(s);
    }
    free(sigma), free(d.labels), free(d.owner);
    vp_geometry_free(&geo);
}

static void label_layer(int t)
{
    uint16_t *lab = malloc(sizeof(uint16_t) * NX * NY * NZ);
    float *sigma = malloc(sizeof(float) * NX * NY * NZ);
    float sig_of[3] = {0, (float)SIG_C, (float)SIG_L};
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++)
            for (int i = 0; i < NX; i++) {
                lab[idx(i, j, k)] = i >= 7 && i < 7 + t ? 2 : 1;
                sigma[idx(i, j, k)] = sig_of[lab[idx(i, j, k)]];
            }
    vp_fd_subvoxel sv;
    memset(&sv, 0, sizeof sv);
    sv.labels = lab;
    sv.smooth_vox = 1.0;
    const int nn[3] = {NX, NY, NZ};
    const double h[3] = {H, H, H};
    vp_fd_system *s = NULL, *hs = NULL;
    VP_CHECK_OK(vp_fd_system_create(&s, nn, h, sigma, VP_FACES_SUBVOXEL, &sv));
    VP_CHECK_OK(vp_fd_system_create(&hs, nn, h, sigma, VP_FACES_HARMONIC, NULL));
    if (s && hs) {
        double R = bar_resistance(s, lab, sig_of), Rh = bar_resistance(hs, lab, sig_of);
        double A = NY * NZ * H * H, L = NX * H, Rt = (L - t * H) / (SIG_C * A) + t * H / (SIG_L * A);
        printf("labels: grid-aligned layer of %d voxel(s): R %.6g ohm (harmonic %.6g, slab %.6g)\n", t, R, Rh, Rt);
        VP_CHECK_REL(R, Rt, 1e-6);
        VP_CHECK_REL(Rh, Rt, 1e-6);
    }
    vp_fd_system_free(s), vp_fd_system_free(hs);
    free(lab), free(sigma);
}

int main(void)
{
    static const double thick[] = {0.4, 1.0, 1.5, 2.0, 3.0}, offset[] = {0.0, 0.13, 0.37, 0.5, 0.81};
    for (size_t a = 0; a < sizeof thick / sizeof thick[0]; a++)
        for (size_t b = 0; b < sizeof offset / sizeof offset[0]; b++) geometry_layer(5.5 + offset[b], thick[a]);
    for (int t = 1; t <= 3; t++) label_layer(t);
    VP_TEST_END();
}
