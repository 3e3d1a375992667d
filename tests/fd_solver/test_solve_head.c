/* The head phantom at 2 mm, C3 to the left shoulder (voltage pads, 2 mA): the current through
 * every axial cross-section of the neck equals the injected current within 0.1%, the anode's
 * Dirichlet faces carry exactly that current, the power equals V0 I, and the exact voltage
 * responses sum to one, with the dry skin dominating them (Table 5.3). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_phantom.h"
#include "vp_solve.h"
#include "vp_test.h"

static void electrode(vp_electrode_spec *e, const char *name, const char *pos, double I)
{
    vp_electrode_spec_default(e);
    snprintf(e->name, sizeof e->name, "%s", name);
    snprintf(e->position, sizeof e->position, "%s", pos);
    e->current_A = I;
}

/* Current (A) downward through the faces between axial layers k and k+1 of the domain. */
static double plane_current(const vp_solution *sol, int k)
{
    const vp_grid *g = &sol->dom.grid;
    double I = 0;
    for (int j = 0; j < g->ny; j++)
        for (int i = 0; i < g->nx; i++) {
            size_t c = vp_grid_index(g, i, j, k), up = vp_grid_index(g, i, j, k + 1);
            double gf = vp_fd_system_face(sol->sys, 2, c), pc = vp_solution_phi(sol, c), pu = vp_solution_phi(sol, up);
            if (gf > 0 && isfinite(pc) && isfinite(pu)) I += gf * (pu - pc);
        }
    return I;
}

int main(void)
{
    vp_labels v;
    VP_CHECK_OK(vp_phantom_head(2.0, &v));
    if (vp_test_failures) VP_TEST_END();
    const vp_landmark *sh = vp_labels_find_landmark(&v, "shoulder_left");
    VP_CHECK(sh != NULL);
    if (!sh) VP_TEST_END();

    vp_solve_config c;
    vp_solve_config_default(&c);
    c.n_el = 2;
    c.el = calloc(2, sizeof *c.el);
    electrode(&c.el[0], "anode", "C3", 0.002);
    electrode(&c.el[1], "cathode", "shoulder_left", -0.002);
    vp_solution sol;
    VP_CHECK_OK(vp_solve_run(&v, &c, &sol));
    if (vp_test_failures) VP_TEST_END();
    /* the neck: 35 to 65 mm above the top of the acromion (below the jaw, above the shoulders) */
    const vp_grid *g = &sol.dom.grid;
    int planes = 0;
    for (int k = 0; k + 1 < g->nz; k++) {
        double z = g->origin_mm[2] + (k + 0.5) * g->spacing_mm[2];
        if (z < sh->xyz_mm[2] + 35 || z > sh->xyz_mm[2] + 65) continue;
        double I = plane_current(&sol, k);
        if (fabs(I - 0.002) > 0.001 * 0.002) fprintf(stderr, "neck plane z = %.1f mm: %.9g A\n", z, I);
        VP_CHECK_REL(I, 0.002, 0.001);
        planes++;
    }
    VP_CHECK(planes >= 10);
    /* the same current leaves the anode's fixed-voltage faces */
    double Ia = 0;
    const vp_pad *pa = &sol.el[0].pad;
    for (size_t i = 0; i < pa->n_outer; i++) {
        const vp_bc_face *f = &pa->outer[i];
        double gs = 2.0 * sol.sigma_of_id[sol.dom.labels[f->cell]] * vp_face_area_m2(g, f->axis) / (g->spacing_mm[f->axis] * 1e-3);
        Ia += gs * (sol.el[0].voltage_V - vp_solution_phi(&sol, f->cell));
    }
    VP_CHECK_REL(Ia, 0.002, 1e-6);
    VP_CHECK_REL(sol.power_W, sol.V0 * 0.002, 1e-6);
    VP_CHECK_REL(sol.impedance, sol.V0 / 0.002, 1e-12);
    double ssum = 0, sskin = 0;
    for (int r = 0; r < sol.metrics.n_tissue; r++) {
        if (isfinite(sol.metrics.tissue[r].S)) ssum += sol.metrics.tissue[r].S;
        if (strcmp(sol.metrics.tissue[r].name, "skin") == 0) sskin = sol.metrics.tissue[r].S;
    }
    VP_CHECK_NEAR(ssum, 1.0, 1e-6);
    VP_CHECK(sskin > 0.5);
    fprintf(stderr, "C3-shoulder_left: V0 %.4f V, S_skin %.3f, %d neck planes\n", sol.V0, sskin, planes);
    vp_solution_free(&sol);
    vp_solve_config_free(&c);
    vp_labels_free(&v);
    VP_TEST_END();
}
