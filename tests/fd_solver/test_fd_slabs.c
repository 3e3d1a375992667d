/* Series and parallel conductor slabs with Dirichlet conditions on two faces: the harmonic-mean
 * face conductances make the discrete system a network of exact series resistors, so potentials
 * and currents must match the closed-form resistor values to 1e-6 relative. */
#include <stdlib.h>
#include <string.h>

#include "vp_fd_system.h"
#include "vp_test.h"

#define NX 12
#define NY 5
#define NZ 4

static const double H[3] = {1e-3, 2e-3, 1.5e-3};

static size_t idx(int i, int j, int k) { return (size_t)i + NX * ((size_t)j + NY * (size_t)k); }

/* sigma(i, j): series along x (layer = i / 4) or parallel (layer = j) */
static double layer_sigma(int series, int i, int j)
{
    static const double s[5] = {1.0, 0.0002, 2.0, 0.3, 0.01};
    return series ? s[i / 4] : s[j];
}

static void run(int series, int jacobi, int with_air)
{
    float *sigma = malloc(sizeof(float) * NX * NY * NZ);
    /* with_air: a non-conducting border all around (the crop must remove it, Neumann there) */
    const int ox = with_air ? 2 : 0;
    const int nx = NX, ny = NY, nz = NZ;
    for (int k = 0; k < nz; k++)
        for (int j = 0; j < ny; j++)
            for (int i = 0; i < nx; i++) sigma[idx(i, j, k)] = 0;
    const int lx = NX - 2 * ox; /* conducting length in x */
    (void)lx;
    for (int k = 0; k < nz; k++)
        for (int j = 0; j < ny; j++)
            for (int i = ox; i < nx - ox; i++) sigma[idx(i, j, k)] = (float)layer_sigma(series, (i - ox) * 12 / (nx - 2 * ox), j);
    const int n[3] = {NX, NY, NZ};
    vp_fd_system *s = NULL;
    VP_CHECK_OK(vp_fd_system_create(&s, n, H, sigma, VP_FACES_HARMONIC, NULL));
    if (!s) return;
    const double A = H[1] * H[2], V = 1.0;
    const int i0 = ox, i1 = nx - ox - 1;
    for (int k = 0; k < nz; k++)
        for (int j = 0; j < ny; j++) {
            VP_CHECK_OK(vp_fd_system_add_dirichlet(s, idx(i0, j, k), 2 * sigma[idx(i0, j, k)] * A / H[0], V));
            VP_CHECK_OK(vp_fd_system_add_dirichlet(s, idx(i1, j, k), 2 * sigma[idx(i1, j, k)] * A / H[0], 0.0));
        }
    vp_fd_solve_opts o;
    vp_fd_solve_opts_default(&o);
    o.tol = 1e-12;
    o.jacobi = jacobi;
    o.max_iter = 2000;
    double *phi = malloc(sizeof(double) * NX * NY * NZ);
    vp_fd_stats st;
    VP_CHECK_OK(vp_fd_solve(s, &o, phi, &st));
    VP_CHECK(st.converged);
    VP_CHECK(st.n_active == (size_t)(nx - 2 * ox) * NY * NZ);
    double I_total = 0, I_cut = 0, I_exact = 0;
    for (int k = 0; k < nz; k++)
        for (int j = 0; j < ny; j++) {
            /* row resistance: every cell contributes h / (sigma A) (two half cells) */
            double R = 0;
            for (int i = i0; i <= i1; i++) R += H[0] / (sigma[idx(i, j, k)] * A);
            double I = V / R;
            I_exact += I;
            double acc = H[0] / (2 * sigma[idx(i0, j, k)] * A); /* from the electrode to centre i0 */
            for (int i = i0; i <= i1; i++) {
                double expect = V - I * acc;
                VP_CHECK_NEAR(phi[idx(i, j, k)], expect, 1e-6 * V);
                if (i < i1) acc += H[0] / (2 * sigma[idx(i, j, k)] * A) + H[0] / (2 * sigma[idx(i + 1, j, k)] * A);
            }
            I_total += 2 * sigma[idx(i0, j, k)] * A / H[0] * (V - phi[idx(i0, j, k)]);
            int ic = (i0 + i1) / 2; /* current through a cross-section in the middle */
            I_cut += vp_fd_system_face(s, 0, idx(ic, j, k)) * (phi[idx(ic, j, k)] - phi[idx(ic + 1, j, k)]);
        }
    VP_CHECK_REL(I_total, I_exact, 1e-6);
    VP_CHECK_REL(I_cut, I_exact, 1e-6);
    if (ox) VP_CHECK(isnan(phi[idx(0, 0, 0)]));
    /* the face conductance is the harmonic mean: g = A/h * 2 s1 s2 / (s1 + s2) */
    double s1 = sigma[idx(i0 + 3, 1, 1)], s2 = sigma[idx(i0 + 4, 1, 1)];
    VP_CHECK_REL(vp_fd_system_face(s, 0, idx(i0 + 3, 1, 1)), A / H[0] * 2 * s1 * s2 / (s1 + s2), 1e-6);
    double dg = vp_fd_system_face_dsigma(s, 0, idx(i0 + 3, 1, 1), 0);
    VP_CHECK_REL(dg, A / H[0] * 2 * s2 * s2 / ((s1 + s2) * (s1 + s2)), 1e-6);
    vp_fd_system_free(s);
    free(sigma);
    free(phi);
}

int main(void)
{
    for (int series = 0; series < 2; series++)
        for (int jac = 0; jac < 2; jac++)
            for (int air = 0; air < 2; air++) run(series, jac, air);
    VP_TEST_END();
}
