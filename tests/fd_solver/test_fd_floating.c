/* Floating body parts (components without any boundary condition) are left out (NAN) and
 * counted; components are labelled; bad input is refused with a message: NaN or negative
 * conductivity, conditions on non-conducting cells, no condition at all, and a run that does not
 * converge within max_iter returns VP_ERR_NUMERIC. */
#include <stdlib.h>
#include <string.h>

#include "vp_fd_system.h"
#include "vp_test.h"

#define NX 20
#define NY 6
#define NZ 5

static size_t idx(int i, int j, int k) { return (size_t)i + NX * ((size_t)j + NY * (size_t)k); }

int main(void)
{
    float sig[NX * NY * NZ];
    memset(sig, 0, sizeof sig);
    /* block 1: i 1..8, block 2: i 11..17 (air between), single cell at (19,0,0) */
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++) {
            for (int i = 1; i <= 8; i++) sig[idx(i, j, k)] = 0.3f;
            for (int i = 11; i <= 17; i++) sig[idx(i, j, k)] = 1.0f;
        }
    sig[idx(19, 0, 0)] = 2.0f;
    const int n[3] = {NX, NY, NZ};
    const double h[3] = {1e-3, 1e-3, 1e-3};
    vp_fd_system *s = NULL;
    VP_CHECK_OK(vp_fd_system_create(&s, n, h, sig, VP_FACES_HARMONIC, NULL));
    if (!s) VP_TEST_END();
    int32_t comp[NX * NY * NZ];
    VP_CHECK(vp_fd_system_components(s, comp) == 3);
    VP_CHECK(comp[idx(0, 0, 0)] == 0 && comp[idx(9, 2, 2)] == 0);
    VP_CHECK(comp[idx(1, 0, 0)] > 0 && comp[idx(1, 0, 0)] == comp[idx(8, 5, 4)]);
    VP_CHECK(comp[idx(11, 0, 0)] > 0 && comp[idx(11, 0, 0)] == comp[idx(17, 5, 4)]);
    VP_CHECK(comp[idx(1, 0, 0)] != comp[idx(11, 0, 0)] && comp[idx(19, 0, 0)] != comp[idx(11, 0, 0)]);
    /* vp_fd_solve with no condition at all */
    double phi[NX * NY * NZ];
    vp_fd_solve_opts o;
    vp_fd_solve_opts_default(&o);
    VP_CHECK(vp_fd_solve(s, &o, phi, NULL) == VP_ERR_ARG);
    /* electrodes on block 1 only */
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++) {
            VP_CHECK_OK(vp_fd_system_add_dirichlet(s, idx(1, j, k), 2 * 0.3 * 1e-3, 1.0));
            VP_CHECK_OK(vp_fd_system_add_dirichlet(s, idx(8, j, k), 2 * 0.3 * 1e-3, 0.0));
        }
    vp_fd_stats st;
    VP_CHECK_OK(vp_fd_solve(s, &o, phi, &st));
    VP_CHECK(st.n_floating == (size_t)7 * NY * NZ + 1);
    VP_CHECK(st.n_floating_parts == 2);
    VP_CHECK(st.n_active == (size_t)8 * NY * NZ);
    VP_CHECK(isnan(phi[idx(12, 3, 3)]) && isnan(phi[idx(19, 0, 0)]) && isnan(phi[idx(0, 0, 0)]));
    VP_CHECK(phi[idx(1, 0, 0)] > phi[idx(8, 0, 0)]);
    VP_CHECK_NEAR(phi[idx(1, 0, 0)] + phi[idx(8, 0, 0)], 1.0, 1e-7); /* symmetric potentials */
    /* a run that cannot reach tol in max_iter */
    o.max_iter = 1;
    o.tol = 1e-14;
    o.jacobi = 1;
    VP_CHECK(vp_fd_solve(s, &o, phi, &st) == VP_ERR_NUMERIC);
    VP_CHECK(!st.converged);
    fprintf(stderr, "expected error: %s\n", vp_error_message());
    /* conditions on an air cell or outside the grid */
    VP_CHECK(vp_fd_system_add_dirichlet(s, idx(9, 0, 0), 1e-3, 1.0) == VP_ERR_ARG);
    VP_CHECK(vp_fd_system_add_current(s, (size_t)NX * NY * NZ, 1e-3) == VP_ERR_ARG);
    VP_CHECK(vp_fd_system_add_dirichlet(s, idx(1, 0, 0), -1.0, 1.0) == VP_ERR_ARG);
    VP_CHECK(vp_fd_system_add_current(s, idx(1, 0, 0), NAN) == VP_ERR_ARG);
    vp_fd_system_free(s);
    /* NaN and negative conductivities, and no conducting cell */
    vp_fd_system *t = NULL;
    sig[idx(3, 3, 3)] = NAN;
    VP_CHECK(vp_fd_system_create(&t, n, h, sig, VP_FACES_HARMONIC, NULL) == VP_ERR_ARG && !t);
    fprintf(stderr, "expected error: %s\n", vp_error_message());
    VP_CHECK(strstr(vp_error_message(), "(3,3,3)") != NULL);
    sig[idx(3, 3, 3)] = -0.1f;
    VP_CHECK(vp_fd_system_create(&t, n, h, sig, VP_FACES_HARMONIC, NULL) == VP_ERR_ARG && !t);
    memset(sig, 0, sizeof sig);
    VP_CHECK(vp_fd_system_create(&t, n, h, sig, VP_FACES_HARMONIC, NULL) == VP_ERR_ARG && !t);
    VP_TEST_END();
}
