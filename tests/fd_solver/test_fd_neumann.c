/* Pure-current problem (current injection only, no Dirichlet term): the solver removes the
 * constant from the right-hand side, converges, and returns the zero-mean potential, which
 * satisfies Kirchhoff's current law at the injection cells. Unbalanced currents are refused. */
#include <stdlib.h>

#include "test_fd_models.h"
#include "vp_fd_system.h"
#include "vp_test.h"

int main(void)
{
    const int n = 48;
    float *sig = vp_test_shell_model(n, 0.0002, 1);
    const int nn[3] = {n, n, n};
    const double h = 0.19 / n, hh[3] = {h, h, h};
    vp_fd_system *s = NULL;
    VP_CHECK_OK(vp_fd_system_create(&s, nn, hh, sig, VP_FACES_HARMONIC, NULL));
    if (!s) VP_TEST_END();
    size_t cells[4096];
    size_t qa = vp_test_surface_cell(sig, n, 0, 0.3, 1), qc = vp_test_surface_cell(sig, n, 0.2, -0.3, -1);
    int ma = vp_test_pad_cells(sig, n, qa, 4, cells, 2048);
    int mc = vp_test_pad_cells(sig, n, qc, 4, cells + ma, 2048);
    const double I = 2e-3;
    for (int q = 0; q < ma + mc; q++) VP_CHECK_OK(vp_fd_system_add_current(s, cells[q], q < ma ? I / ma : -I / mc));
    vp_fd_solve_opts o;
    vp_fd_solve_opts_default(&o);
    o.tol = 1e-10;
    const size_t N = (size_t)n * n * n;
    double *phi = malloc(N * sizeof *phi);
    vp_fd_stats st;
    VP_CHECK_OK(vp_fd_solve(s, &o, phi, &st));
    VP_CHECK(st.converged);
    VP_CHECK(st.iterations <= 40);
    fprintf(stderr, "pure Neumann: %d iterations, residual %.2e\n", st.iterations, st.rel_residual);
    double sum = 0, amax = 0;
    size_t cnt = 0;
    for (size_t c = 0; c < N; c++)
        if (!isnan(phi[c])) {
            sum += phi[c];
            cnt++;
            if (fabs(phi[c]) > amax) amax = fabs(phi[c]);
        }
    VP_CHECK(cnt == st.n_active);
    VP_CHECK(amax > 0);
    VP_CHECK_NEAR(sum / cnt, 0.0, 1e-12 * amax);
    /* KCL: net current leaving every pad cell through its faces equals its injected current */
    const size_t stride[3] = {1, (size_t)n, (size_t)n * n};
    double out_a = 0;
    for (int q = 0; q < ma; q++) {
        size_t c = cells[q];
        for (int d = 0; d < 3; d++) {
            double gp = vp_fd_system_face(s, d, c), gm = c >= stride[d] ? vp_fd_system_face(s, d, c - stride[d]) : 0;
            if (gp > 0) out_a += gp * (phi[c] - phi[c + stride[d]]);
            if (gm > 0) out_a += gm * (phi[c] - phi[c - stride[d]]);
        }
    }
    /* pad cells are neighbours of each other: internal currents cancel in the sum */
    VP_CHECK_REL(out_a, I, 1e-6);
    /* unbalanced currents into a part without a voltage electrode: an error */
    vp_fd_system_clear_bc(s);
    VP_CHECK_OK(vp_fd_system_add_current(s, cells[0], I));
    VP_CHECK_OK(vp_fd_system_add_current(s, cells[ma], -0.5 * I));
    VP_CHECK(vp_fd_solve(s, &o, phi, &st) == VP_ERR_ARG);
    fprintf(stderr, "expected error: %s\n", vp_error_message());
    vp_fd_system_free(s);
    free(sig), free(phi);
    VP_TEST_END();
}
