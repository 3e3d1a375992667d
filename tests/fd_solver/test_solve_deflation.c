/* Deflation of the pads' constant modes (fd_solver/cg_deflation.c) with current electrodes: on
 * the 4 mm head phantom, dry skin, C3 -> Fp2 with four more pads that carry no current (a
 * leadfield's situation), the solve with the pads deflated gives the same electrode voltages as
 * the plain multigrid-CG (1e-7 relative, both to a 1e-11 residual) in at most 60% of its
 * iterations; so does C3 -> Fp2 with the default 50 x 50 x 3 mm pads, one cell thick at 4 mm
 * (deflated piece by piece: fd_solver/solve_run.c, deflate_pads). With voltage electrodes (the
 * default pads, 2 mm head) the deflated solve gives the same V0 in fewer iterations. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_phantom.h"
#include "vp_solve.h"
#include "vp_test.h"

static const char *const positions[6] = {"C3", "Fp2", "O1", "O2", "T7", "T8"};

/* n_el 6: 12 mm discs at the six positions; 2: the default 50 x 50 mm pads at C3 and Fp2 */
static int solve(const vp_labels *v, int no_deflation, int n_el, double V[6], double tol)
{
    vp_solve_config c;
    vp_solve_config_default(&c);
    c.bc = n_el ? VP_BC_CURRENT : VP_BC_VOLTAGE;
    if (!n_el) n_el = 2; /* 0: the default pads with voltage electrodes, V[0] = V0 */
    c.solve.tol = tol;
    c.solve.max_iter = 1000;
    c.solve.no_deflation = no_deflation;
    c.n_el = n_el;
    c.el = calloc((size_t)n_el, sizeof *c.el);
    for (int e = 0; e < n_el; e++) {
        vp_electrode_spec_default(&c.el[e]);
        snprintf(c.el[e].name, sizeof c.el[e].name, "%s", positions[e]);
        snprintf(c.el[e].position, sizeof c.el[e].position, "%s", positions[e]);
        c.el[e].current_A = e == 0 ? 1e-3 : e == 1 ? -1e-3 : 0;
        if (n_el == 2) continue;
        c.el[e].pad.shape = VP_PAD_DISC;
        c.el[e].pad.size_mm[0] = c.el[e].pad.size_mm[1] = 12;
    }
    vp_solution sol;
    int it = -1;
    VP_CHECK_OK(vp_solve_run(v, &c, &sol));
    if (!vp_test_failures) {
        for (int e = 0; e < n_el; e++) V[e] = c.bc == VP_BC_VOLTAGE ? sol.V0 : sol.el[e].voltage_V;
        it = sol.stats.iterations;
        vp_solution_free(&sol);
    }
    vp_solve_config_free(&c);
    return it;
}

int main(void)
{
    vp_labels v;
    VP_CHECK_OK(vp_phantom_head(4.0, &v));
    if (vp_test_failures) VP_TEST_END();
    double Vd[6], Vp[6];
    const int itd = solve(&v, 0, 6, Vd, 1e-11), itp = solve(&v, 1, 6, Vp, 1e-11);
    fprintf(stderr, "CG iterations: %d deflated, %d plain\n", itd, itp);
    VP_CHECK(itd > 0 && itp > 0);
    VP_CHECK(itd <= 0.6 * itp);
    for (int e = 0; e < 6; e++) {
        fprintf(stderr, "%s: %.9g V deflated, %.9g V plain\n", positions[e], Vd[e], Vp[e]);
        VP_CHECK(fabs(Vd[e] - Vp[e]) <= 1e-7 * fabs(Vd[0] - Vd[1]));
    }
    VP_CHECK(fabs(Vd[0] - Vd[1]) > 1.0); /* dry skin: hundreds of volts per mA over 12 mm discs */
    /* 3 mm pads at 4 mm are one cell thick: on the staircase skin each falls apart into pieces
     * joined only along edges, each a mode of its own (one set per pad: 173 iterations) */
    const int it2d = solve(&v, 0, 2, Vd, 1e-11), it2p = solve(&v, 1, 2, Vp, 1e-11);
    fprintf(stderr, "default pads, one cell thick: %d deflated, %d plain\n", it2d, it2p);
    VP_CHECK(it2d > 0 && it2p > 0);
    VP_CHECK(it2d <= 0.6 * it2p);
    for (int e = 0; e < 2; e++) VP_CHECK(fabs(Vd[e] - Vp[e]) <= 1e-7 * fabs(Vd[0] - Vd[1]));
    vp_labels_free(&v);
    /* voltage pads: held by their Dirichlet faces, yet the aggregates leave their modes to CG */
    VP_CHECK_OK(vp_phantom_head(2.0, &v));
    if (vp_test_failures) VP_TEST_END();
    /* (at the default 1e-8, where the pads' modes are what is left: 14 against 19; at 1e-11 both
     * take 25) */
    const int itvd = solve(&v, 0, 0, Vd, 1e-8), itvp = solve(&v, 1, 0, Vp, 1e-8);
    fprintf(stderr, "voltage pads at 2 mm, 1e-8: %d deflated, %d plain\n", itvd, itvp);
    VP_CHECK(itvd > 0 && itvp > 0);
    VP_CHECK(itvd <= 0.8 * itvp);
    solve(&v, 0, 0, Vd, 1e-11), solve(&v, 1, 0, Vp, 1e-11);
    fprintf(stderr, "voltage pads at 2 mm, 1e-11: V0 %.9g V deflated, %.9g V plain\n", Vd[0], Vp[0]);
    VP_CHECK(fabs(Vd[0] - Vp[0]) <= 1e-7 * fabs(Vp[0]));
    vp_labels_free(&v);
    VP_TEST_END();
}
