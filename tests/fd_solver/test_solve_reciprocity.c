/* Reciprocity of the whole electrode chain (pads, boundary conditions, electrode potentials): on
 * the 3 mm 4-shell sphere, the transfer resistance from pair A (C3, Fp2) to pair B (Oz, T8) equals
 * the one from B to A within 1e-6 relative, for current electrodes (face-area-weighted electrode
 * potentials) and for voltage electrodes (zero-current pads as floating equipotentials). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_phantom.h"
#include "vp_solve.h"
#include "vp_test.h"

static void electrode(vp_electrode_spec *e, const char *pos, double I)
{
    vp_electrode_spec_default(e);
    snprintf(e->name, sizeof e->name, "%s", pos);
    snprintf(e->position, sizeof e->position, "%s", pos);
    e->pad.size_mm[0] = e->pad.size_mm[1] = 25;
    e->current_A = I;
}

static void transfer(const vp_labels *v, vp_bc_kind bc, double *r_ba, double *r_ab)
{
    vp_solve_config c;
    vp_solve_config_default(&c);
    c.bc = bc;
    c.solve.tol = 1e-12;
    c.solve.max_iter = 400;
    c.n_el = 4;
    c.el = calloc(4, sizeof *c.el);
    double V[2][4] = {{0}};
    const double I = 0.001;
    for (int run = 0; run < 2; run++) {
        electrode(&c.el[0], "C3", run == 0 ? I : 0);
        electrode(&c.el[1], "Fp2", run == 0 ? -I : 0);
        electrode(&c.el[2], "Oz", run == 1 ? I : 0);
        electrode(&c.el[3], "T8", run == 1 ? -I : 0);
        vp_solution sol;
        VP_CHECK_OK(vp_solve_run(v, &c, &sol));
        if (vp_test_failures) break;
        for (int e = 0; e < 4; e++) V[run][e] = sol.el[e].voltage_V;
        vp_solution_free(&sol);
    }
    *r_ba = (V[0][2] - V[0][3]) / I;
    *r_ab = (V[1][0] - V[1][1]) / I;
    fprintf(stderr, "%s electrodes: R_BA %.10g ohm, R_AB %.10g ohm\n", bc == VP_BC_CURRENT ? "current" : "voltage", *r_ba,
            *r_ab);
    vp_solve_config_free(&c);
}

int main(void)
{
    const double radii[4] = {82, 85, 90, 95}, sigma[4] = {0.33, 1.79, 0.01, 0.43};
    vp_labels v;
    VP_CHECK_OK(vp_phantom_sphere(radii, sigma, NULL, 4, 3.0, &v));
    if (vp_test_failures) VP_TEST_END();
    double a, b;
    transfer(&v, VP_BC_CURRENT, &a, &b);
    VP_CHECK(fabs(a) > 1e-3);
    VP_CHECK_REL(a, b, 1e-6);
    transfer(&v, VP_BC_VOLTAGE, &a, &b);
    VP_CHECK(fabs(a) > 1e-3);
    VP_CHECK_REL(a, b, 1e-6);
    vp_labels_free(&v);
    VP_TEST_END();
}
