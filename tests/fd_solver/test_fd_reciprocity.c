/* Reciprocity at the system level: the transfer resistance from current pair (A,B) to the
 * voltage between (C,D) equals that from (C,D) to (A,B), within 1e-6 relative, on a
 * heterogeneous shell model with an air cavity: the discrete operator is symmetric. Also with a
 * grounded (Dirichlet) electrode E, the transfer impedance matrix stays symmetric. */
#include <stdlib.h>

#include "test_fd_models.h"
#include "vp_fd_system.h"
#include "vp_test.h"

static double transfer(vp_fd_system *s, size_t a, size_t b, size_t c, size_t d, size_t N)
{
    vp_fd_system_clear_bc(s);
    VP_CHECK_OK(vp_fd_system_add_current(s, a, 1e-3));
    VP_CHECK_OK(vp_fd_system_add_current(s, b, -1e-3));
    vp_fd_solve_opts o;
    vp_fd_solve_opts_default(&o);
    o.tol = 1e-11;
    double *phi = malloc(N * sizeof *phi);
    VP_CHECK_OK(vp_fd_solve(s, &o, phi, NULL));
    double r = (phi[c] - phi[d]) / 1e-3;
    free(phi);
    return r;
}

static double transfer_grounded(vp_fd_system *s, size_t e, double ge, size_t a, size_t c, size_t N)
{
    vp_fd_system_clear_bc(s);
    VP_CHECK_OK(vp_fd_system_add_dirichlet(s, e, ge, 0.0));
    VP_CHECK_OK(vp_fd_system_add_current(s, a, 1e-3));
    vp_fd_solve_opts o;
    vp_fd_solve_opts_default(&o);
    o.tol = 1e-11;
    double *phi = malloc(N * sizeof *phi);
    VP_CHECK_OK(vp_fd_solve(s, &o, phi, NULL));
    double r = phi[c] / 1e-3;
    free(phi);
    return r;
}

int main(void)
{
    const int n = 48;
    float *sig = vp_test_shell_model(n, 0.43, 1);
    const int nn[3] = {n, n, n};
    const double h = 0.19 / n, hh[3] = {h, h, h};
    const size_t N = (size_t)n * n * n;
    vp_fd_system *s = NULL;
    VP_CHECK_OK(vp_fd_system_create(&s, nn, hh, sig, VP_FACES_HARMONIC, NULL));
    if (!s) VP_TEST_END();
    size_t A = vp_test_surface_cell(sig, n, 0, 0.3, 1), B = vp_test_surface_cell(sig, n, 0.2, -0.3, -1);
    size_t C = vp_test_surface_cell(sig, n, 1, 0.1, 0.2), D = vp_test_surface_cell(sig, n, -0.8, 0.5, -0.1);
    size_t E = vp_test_surface_cell(sig, n, 0.1, -1, 0.3);
    double r1 = transfer(s, A, B, C, D, N), r2 = transfer(s, C, D, A, B, N);
    fprintf(stderr, "R(AB->CD) = %.10g ohm, R(CD->AB) = %.10g ohm\n", r1, r2);
    VP_CHECK(fabs(r1) > 1e-3);
    VP_CHECK_REL(r1, r2, 1e-6);
    double g1 = transfer_grounded(s, E, 2 * 0.43 * h, A, C, N), g2 = transfer_grounded(s, E, 2 * 0.43 * h, C, A, N);
    fprintf(stderr, "grounded: Z(A,C) = %.10g ohm, Z(C,A) = %.10g ohm\n", g1, g2);
    VP_CHECK(fabs(g1) > 1e-3);
    VP_CHECK_REL(g1, g2, 1e-6);
    vp_fd_system_free(s);
    free(sig);
    VP_TEST_END();
}
