/* The field pass's common-cell path (fd_solver/fields.c) against its general code, cell by cell
 * and bit for bit: a body of three tissues in layers one to three voxels thick with specks of
 * another tissue, air holes inside it (NaN neighbours within a row's span), rows whose spans end
 * at different places (the body's sides are ragged), current pads (boundary faces) and both face
 * schemes (sub-voxel faces carry moved conductances above a tissue's own sigma A / h). The
 * potential is a smooth field with a per-cell ripple, so that no two faces carry alike currents.
 * Each row is asked whole and in parts (span ends inside the asked range and at its ends). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_metrics_box.h"
#include "vp_solve.h"
#include "vp_test.h"
#include "vp_test_solve.h"
#include "vp_test_tissue.h"

#define N 24

static uint32_t hash(uint32_t x)
{
    x ^= x >> 16, x *= 0x7feb352dU, x ^= x >> 15, x *= 0x846ca68bU, x ^= x >> 16;
    return x;
}

/* a smooth potential with a ripple (V) */
static double ripple(const void *ctx, int i, int j, int k, size_t x)
{
    (void)ctx;
    return 0.01 * (0.3 * i - 0.5 * j + k) + 1e-4 * (hash((uint32_t)x) % 1000);
}

/* the same bits, NaN alike */
static int same(float a, float b)
{
    return (isnan(a) && isnan(b)) || memcmp(&a, &b, sizeof a) == 0;
}

/* the rows i0 .. i1 - 1 of fr with and without the common-cell path; counts the differences */
static size_t compare_rows(vp_field_rows *fr, int j, int k, int i0, int i1, float *buf)
{
    const size_t n = 3 * (size_t)(i1 - i0);
    float *J[2] = {buf, buf + n}, *E[2] = {buf + 2 * n, buf + 3 * n};
    for (int q = 0; q < 2; q++) {
        vp_field_rows_general_only(fr, q);
        vp_field_rows_get(fr, j, k, i0, i1, J[q], E[q]);
    }
    size_t bad = 0;
    for (size_t c = 0; c < n; c++) bad += !same(J[0][c], J[1][c]) || !same(E[0][c], E[1][c]);
    return bad;
}

static void run(vp_face_scheme faces)
{
    vp_labels v;
    vp_grid g = {N, N, N, {1, 1, 1}, {0, 0, 0}};
    vp_labels_init(&v);
    VP_CHECK_OK(vp_labels_alloc(&v, &g, 0));
    vp_test_add_tissue(&v.tissues, 1, "white_matter", 0.126);
    vp_test_add_tissue(&v.tissues, 2, "grey_matter", 0.275);
    vp_test_add_tissue(&v.tissues, 3, "csf", 1.65);
    vp_test_add_tissue(&v.tissues, 4, "skull", 0.01);
    static const uint16_t layer[] = {1, 1, 1, 1, 1, 1, 1, 2, 3, 3, 3, 3, 3, 2, 2, 1, 2, 3, 2, 2, 2, 2, 2, 2};
    for (int k = 0; k < N; k++)
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) {
                const uint32_t h = hash((uint32_t)(i + N * (j + N * k)));
                /* the body: 2 to 4 voxels of air at each row's ends */
                const uint32_t r = (uint32_t)(j + N * k);
                const int a0 = 2 + (int)(hash(r + 7777) % 3), a1 = N - 2 - (int)(hash(r) % 3);
                const int in = i >= a0 && i < a1 && j >= 2 && j < N - 2 && k >= 2 && k < N - 2;
                uint16_t id = layer[k];
                if (h % 211 == 0) id = 4;
                if (h % 307 == 0) id = 0; /* a hole */
                v.labels[vp_grid_index(&g, i, j, k)] = in ? id : 0;
            }
    vp_solve_config cfg;
    vp_test_current_config(&cfg, faces, 2);
    /* the pads on the two z ends of the body */
    vp_test_bare_pad(&cfg.el[0], "anode", "11.5,11.5,2", 0.001, 5);
    vp_test_bare_pad(&cfg.el[1], "cathode", "11.5,11.5,21", -0.001, 5);
    vp_solution sol;
    const int failed = vp_test_failures; /* this run's own failures end it, the other's do not */
    VP_CHECK_OK(vp_solve_prepare(&v, &cfg, &sol));
    if (vp_test_failures > failed) goto out;
    VP_CHECK_OK(vp_solve_assemble(&sol));
    if (vp_test_failures > failed) goto out;
    vp_test_put_potential(&sol, ripple, NULL);
    const vp_grid *dg = &sol.dom.grid;
    vp_field_rows *fr;
    VP_CHECK_OK(vp_field_rows_init(&sol, &fr));
    float *buf = malloc(12 * (size_t)dg->nx * sizeof *buf);
    size_t bad = 0, rows = 0;
    for (int k = 0; k < dg->nz; k++)
        for (int j = 0; j < dg->ny; j++) {
            bad += compare_rows(fr, j, k, 0, dg->nx, buf);
            /* parts: a span's end inside, the asked range ending inside the span, and ranges
             * before or after most spans (air at the ragged ends) */
            const int part[4][2] = {{0, dg->nx / 2}, {dg->nx / 3, dg->nx}, {0, 1}, {dg->nx - 1, dg->nx}};
            for (int p = 0; p < 4; p++) bad += compare_rows(fr, j, k, part[p][0], part[p][1], buf);
            rows++;
        }
    printf("%s faces: %dx%dx%d domain, %zu rows, %zu cells differ\n", faces == VP_FACES_HARMONIC ? "harmonic" : "sub-voxel",
           dg->nx, dg->ny, dg->nz, rows, bad);
    VP_CHECK(rows > 100);
    VP_CHECK(bad == 0);
    free(buf);
    vp_field_rows_free(fr);
out:
    vp_labels_free(&v);
    vp_solution_free(&sol);
    vp_solve_config_free(&cfg);
}

int main(void)
{
    const vp_face_scheme faces[2] = {VP_FACES_HARMONIC, VP_FACES_SUBVOXEL};
    for (int f = 0; f < 2; f++) run(faces[f]);
    VP_TEST_END();
}
