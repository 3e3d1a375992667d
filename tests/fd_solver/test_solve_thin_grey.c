/* The region averages of Eq. 5.1 in a grey-matter ribbon one voxel thin, beside CSF, with a
 * known current along it. Planar layers tilted against the grid (normal (0, sin 30, cos 30)):
 * white matter, a grey-matter layer 0.9 voxel thick, CSF (73 times as conductive), and the
 * potential of a uniform field E0 t along the layers (t in their plane, oblique to every axis):
 * the exact solution for any conductivities that vary across the layers only, so the current
 * density in grey matter is sigma_GM E0 t everywhere, and the grey-matter averages are
 * Jz_avg = sigma_GM E0 |t_z| and Jxy_avg = sigma_GM E0 |t_xy| exactly. The potential is put in
 * place (vp_solve_set_potential) and the solution's fields and metrics read it as they read a
 * solve; the region is the grey matter away from the body's sides (air) and the pads. A grey-matter voxel with CSF on one side of an axis and white matter on the other
 * must take that axis's current from the white-matter face: through the CSF face the current
 * along the layer is the CSF's (the mean of the two faces, the rule before, gave Jz_avg +49% and
 * Jxy_avg +4.6% here with harmonic faces). Both face schemes from the labels alone (NIfTI
 * input): harmonic, and sub-voxel from the smoothed indicators. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_regions.h"
#include "vp_solve.h"
#include "vp_test.h"
#include "vp_test_solve.h"
#include "vp_test_tissue.h"

#define N 28
#define H_MM 1.0

static const double SIG_GM = 0.0275, SIG_CSF = 2.0, E0 = 0.5; /* S/m, S/m, V/m */

typedef struct {
    const vp_grid *g;
    const double *t;
} uniform_field;

static double uniform_phi(const void *ctx, int i, int j, int k, size_t x)
{
    const uniform_field *u = ctx;
    double p[3];
    (void)x;
    vp_grid_to_world(u->g, i, j, k, p);
    return -E0 * 1e-3 * (u->t[0] * p[0] + u->t[1] * p[1] + u->t[2] * p[2]); /* p in mm */
}

static void run(vp_face_scheme faces)
{
    const double th = 30 * M_PI / 180, al = 50 * M_PI / 180;
    const double n[3] = {0, sin(th), cos(th)};
    const double t[3] = {cos(al), sin(al) * cos(th), -sin(al) * sin(th)}; /* unit, n . t = 0 */
    vp_labels v;
    vp_grid g = {N, N, N, {H_MM, H_MM, H_MM}, {0, 0, 0}};
    vp_labels_init(&v);
    VP_CHECK_OK(vp_labels_alloc(&v, &g, 1));
    vp_test_add_tissue(&v.tissues, 1, "white_matter", SIG_GM); /* as grey matter: the white side is exact */
    vp_test_add_tissue(&v.tissues, 2, "grey_matter", SIG_GM);
    vp_test_add_tissue(&v.tissues, 3, "csf", SIG_CSF);
    vp_test_add_tissue(&v.regions_table, 1, "cortex", NAN);
    /* the body: the grid less 3 voxels of air on every side; the layers through its middle */
    const double c0 = 0.5 * (N - 1) * H_MM;
    size_t ngm = 0, thin = 0;
    for (int k = 3; k < N - 3; k++)
        for (int j = 3; j < N - 3; j++)
            for (int i = 3; i < N - 3; i++) {
                double s = n[1] * (j * H_MM - c0) + n[2] * (k * H_MM - c0) + 0.13;
                uint16_t id = s < 0 ? 1 : s < 0.9 * H_MM ? 2 : 3;
                size_t c = vp_grid_index(&g, i, j, k);
                v.labels[c] = id;
                /* the region: grey voxels 2 voxels or more inside the body (those at its sides
                 * have air beside them, where the field is not the layers' any more) */
                int inner = i >= 5 && j >= 5 && k >= 5 && i < N - 5 && j < N - 5 && k < N - 5;
                v.regions[c] = id == 2 && inner;
                ngm += id == 2 && inner;
            }
    /* how many grey voxels have no grey neighbour along y or z (the case under test) */
    for (int k = 5; k < N - 5; k++)
        for (int j = 5; j < N - 5; j++)
            for (int i = 5; i < N - 5; i++) {
                size_t c = vp_grid_index(&g, i, j, k);
                if (!v.regions[c]) continue;
                int ty = v.labels[c + N] != 2 && v.labels[c - N] != 2;
                int tz = v.labels[c + N * N] != 2 && v.labels[c - N * N] != 2;
                thin += ty || tz;
            }
    VP_CHECK(ngm > 200 && thin > 100);
    vp_solve_config cfg;
    vp_test_current_config(&cfg, faces, 2);
    char pa[64], pc[64];
    /* the pads on the two x sides, in the CSF, away from the region */
    snprintf(pa, sizeof pa, "%.1f,%.1f,%.1f", 2.5 * H_MM, c0 + 8, c0 + 8);
    snprintf(pc, sizeof pc, "%.1f,%.1f,%.1f", (N - 3.5) * H_MM, c0 + 8, c0 + 8);
    vp_test_bare_pad(&cfg.el[0], "anode", pa, 0.001, 4);
    vp_test_bare_pad(&cfg.el[1], "cathode", pc, -0.001, 4);
    vp_solution sol;
    VP_CHECK_OK(vp_solve_prepare(&v, &cfg, &sol));
    if (vp_test_failures) goto out;
    VP_CHECK_OK(vp_solve_assemble(&sol));
    if (vp_test_failures) goto out;
    /* phi = -E0 t . x at every conducting cell */
    const uniform_field uf = {&sol.dom.grid, t};
    vp_test_put_potential(&sol, uniform_phi, &uf);
    VP_CHECK_OK(vp_solve_finish(&sol, &v));
    if (vp_test_failures) goto out;
    const vp_metric_row *gm = NULL;
    for (int r = 0; r < sol.metrics.n_region; r++)
        if (strcmp(sol.metrics.region[r].name, "cortex") == 0) gm = &sol.metrics.region[r];
    VP_CHECK(gm != NULL);
    if (gm) {
        VP_CHECK(gm->n_cells == ngm);
        double jz = SIG_GM * E0 * fabs(t[2]), jxy = SIG_GM * E0 * hypot(t[0], t[1]);
        printf("%s faces: %zu grey voxels (%zu one voxel thin along y or z): Jz_avg %.6g (exact %.6g, %+.2f%%), "
               "Jxy_avg %.6g (exact %.6g, %+.2f%%)\n",
               faces == VP_FACES_HARMONIC ? "harmonic" : "sub-voxel", gm->n_cells, thin, gm->jz_avg, jz,
               100 * (gm->jz_avg / jz - 1), gm->jxy_avg, jxy, 100 * (gm->jxy_avg / jxy - 1));
        VP_CHECK_REL(gm->jz_avg, jz, 1e-4);
        VP_CHECK_REL(gm->jxy_avg, jxy, 1e-4);
    }
out:
    vp_solution_free(&sol);
    vp_solve_config_free(&cfg);
    vp_labels_free(&v);
}

int main(void)
{
    run(VP_FACES_HARMONIC);
    run(VP_FACES_SUBVOXEL); /* from the labels: the smoothed-indicator route (no level sets) */
    VP_TEST_END();
}
