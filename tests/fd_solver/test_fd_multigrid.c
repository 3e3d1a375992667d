/* The multigrid preconditioner on a 1e4-contrast head-like shell model with an air cavity (dry
 * skin 0.0002, skull 0.01, CSF 2, brain 0.3 S/m): CG converges to 1e-8 in a bounded number of
 * iterations that hardly changes with resolution; the preconditioner is symmetric and positive
 * (x'My = y'Mx) as CG requires; multigrid and Jacobi-CG agree on the solution; the smoother and
 * residual kernels (float arithmetic, segment loops) and CG's curvature and update kernels match a
 * plain double-precision reference. */
#include <stdlib.h>
#include <string.h>

#include "test_fd_models.h"
#include "vp_fd_system.h"
#include "vp_mg.h"
#include "vp_test.h"

static vp_fd_system *build(int n, float **sig_out)
{
    float *sig = vp_test_shell_model(n, 0.0002, 1);
    const int nn[3] = {n, n, n};
    const double h = 0.19 / n, hh[3] = {h, h, h};
    vp_fd_system *s = NULL;
    VP_CHECK_OK(vp_fd_system_create(&s, nn, hh, sig, VP_FACES_HARMONIC, NULL));
    size_t cells[4096];
    size_t qa = vp_test_surface_cell(sig, n, 0, 0.3, 1), qc = vp_test_surface_cell(sig, n, 0.2, -0.3, -1);
    int ma = vp_test_pad_cells(sig, n, qa, n / 16.0 + 1, cells, 2048);
    int mc = vp_test_pad_cells(sig, n, qc, n / 16.0 + 1, cells + ma, 2048);
    VP_CHECK(ma > 4 && mc > 4);
    for (int q = 0; q < ma + mc; q++)
        VP_CHECK_OK(vp_fd_system_add_dirichlet(s, cells[q], 2 * sig[cells[q]] * h, q < ma ? 1.0 : 0.0));
    *sig_out = sig;
    return s;
}

/* build(n) solved once with the default options: the hierarchy the checks below read */
static vp_fd_system *build_solved(int n, float **sig_out, double **phi_out, vp_fd_solve_opts *o)
{
    vp_fd_system *s = build(n, sig_out);
    vp_fd_solve_opts_default(o);
    *phi_out = malloc((size_t)n * n * n * sizeof **phi_out);
    VP_CHECK_OK(vp_fd_solve(s, o, *phi_out, NULL));
    return s;
}

static int solve_iterations(int n, int with_ref, double *phi_out_diff)
{
    float *sig;
    vp_fd_system *s = build(n, &sig);
    vp_fd_solve_opts o;
    vp_fd_solve_opts_default(&o);
    size_t N = (size_t)n * n * n;
    double *phi = malloc(N * sizeof *phi), *phj = malloc(N * sizeof *phj);
    vp_fd_stats st, sj;
    VP_CHECK_OK(vp_fd_solve(s, &o, phi, &st));
    VP_CHECK(st.converged && st.rel_residual <= 1e-8);
    VP_CHECK(st.levels >= 3);
    fprintf(stderr, "n=%d: %zu active, %d levels, %d iterations, %.1f bytes per active cell\n", n, st.n_active,
            st.levels, st.iterations, (double)st.bytes / (double)st.n_active);
    *phi_out_diff = 0;
    if (!with_ref) goto out;
    /* reference: Jacobi-preconditioned CG to a tighter tolerance */
    o.jacobi = 1;
    o.max_iter = 20000;
    o.tol = 1e-9;
    VP_CHECK_OK(vp_fd_solve(s, &o, phj, &sj));
    double dmax = 0;
    for (size_t c = 0; c < N; c++) {
        VP_CHECK(isnan(phi[c]) == isnan(phj[c]));
        if (!isnan(phi[c]) && fabs(phi[c] - phj[c]) > dmax) dmax = fabs(phi[c] - phj[c]);
    }
    *phi_out_diff = dmax;
    VP_CHECK(sj.iterations > st.iterations);
out:
    vp_fd_system_free(s);
    free(sig), free(phi), free(phj);
    return st.iterations;
}

/* x'My = y'Mx (to single-precision rounding: float vectors) and x'Mx > 0 for two random vectors
 * on the hierarchy the last solve of s built */
static void check_m_symmetric(vp_fd_system *s, unsigned seed, const char *what)
{
    vp_mg *mg = &s->mg;
    const size_t m = mg->lev[0].ncell + 2;
    double *x = calloc(m, sizeof *x), *y = calloc(m, sizeof *y);
    float *Mx = calloc(m, sizeof *Mx), *My = calloc(m, sizeof *My);
    srand(seed);
    for (size_t c = 1; c + 1 < m; c++)
        if (mg->lev[0].dg[c] >= 0) {
            x[c] = rand() / (double)RAND_MAX - 0.5;
            y[c] = rand() / (double)RAND_MAX - 0.5;
        }
    vp_mg_precondition(mg, x, Mx);
    vp_mg_precondition(mg, y, My);
    double xMy = 0, yMx = 0, xMx = 0, nx = 0, nM = 0;
    for (size_t c = 0; c < m; c++) {
        xMy += x[c] * My[c];
        yMx += y[c] * Mx[c];
        xMx += x[c] * Mx[c];
        nx += x[c] * x[c];
        nM += (double)Mx[c] * Mx[c];
    }
    fprintf(stderr, "symmetry (%s): x'My = %.9g, y'Mx = %.9g, x'Mx = %.6g\n", what, xMy, yMx, xMx);
    VP_CHECK_NEAR(xMy, yMx, 1e-5 * sqrt(nx * nM));
    VP_CHECK(xMx > 0);
    free(x), free(y), free(Mx), free(My);
}

/* the W-cycle and the V-cycle are symmetric */
static void check_symmetry(int n)
{
    float *sig;
    double *phi;
    vp_fd_solve_opts o;
    vp_fd_system *s = build_solved(n, &sig, &phi, &o);
    check_m_symmetric(s, 7, "W-cycle");
    o.mg_gamma = 1;
    VP_CHECK_OK(vp_fd_solve(s, &o, phi, NULL));
    check_m_symmetric(s, 7, "V-cycle");
    vp_fd_system_free(s);
    free(sig), free(phi);
}

/* The same with edge links (vp_fd_system_set_links) between every 7th pair of conducting cells
 * that are edge neighbours in the x-z plane: the cycle's link terms (fd_solver/mg_links.c) keep M
 * symmetric and positive, and the multigrid solve agrees with Jacobi-preconditioned CG, whose
 * operator alone sees the links. */
static void check_links(int n)
{
    float *sig;
    vp_fd_system *s = build(n, &sig);
    const size_t N = (size_t)n * n * n, nx = (size_t)n, nxy = nx * n;
    size_t *a = malloc(N * sizeof *a), *c = malloc(N * sizeof *c), nl = 0;
    float *g = malloc(N * sizeof *g);
    for (size_t x = 0; x + nxy + 1 < N; x += 7)
        if (sig[x] > 0 && sig[x + nxy + 1] > 0 && x % nx + 1 < nx)
            a[nl] = x, c[nl] = x + nxy + 1, g[nl] = 2e-3f * (sig[x] + sig[x + nxy + 1]), nl++;
    VP_CHECK(nl > 100);
    VP_CHECK_OK(vp_fd_system_set_links(s, nl, a, c, g));
    vp_fd_solve_opts o;
    vp_fd_solve_opts_default(&o);
    o.tol = 1e-11;
    double *phi = malloc(N * sizeof *phi), *phj = malloc(N * sizeof *phj);
    vp_fd_stats st, sj;
    VP_CHECK_OK(vp_fd_solve(s, &o, phi, &st));
    fprintf(stderr, "links (%zu): %d iterations\n", nl, st.iterations);
    check_m_symmetric(s, 11, "edge links");
    o.jacobi = 1;
    o.max_iter = 20000;
    VP_CHECK_OK(vp_fd_solve(s, &o, phj, &sj));
    double dmax = 0, pmax = 0;
    for (size_t q = 0; q < N; q++)
        if (!isnan(phi[q])) dmax = fmax(dmax, fabs(phi[q] - phj[q])), pmax = fmax(pmax, fabs(phj[q]));
    fprintf(stderr, "links: multigrid against Jacobi-CG %.3g (of %.3g)\n", dmax, pmax);
    VP_CHECK(dmax <= 1e-7 * pmax);
    vp_fd_system_free(s);
    free(sig), free(phi), free(phj), free(a), free(c), free(g);
}

/* 7-point stencil of cell (i,j,k) in double, from the face tables (reference for the kernels) */
static void ref_cell(const vp_mg_level *L, const float *z, int i, int j, int k, double *diag, double *offd)
{
    const size_t c = vp_mg_level_index(L, i, j, k);
    *diag = L->dg[c];
    *offd = 0;
    for (int a = 0; a < 3; a++) {
        int p[3] = {i, j, k}, q[3] = {i, j, k};
        p[a]++, q[a]--;
        size_t cp = vp_mg_level_index(L, p[0], p[1], p[2]), cm = vp_mg_level_index(L, q[0], q[1], q[2]);
        *diag += L->g[a][c];
        if (cp) *offd += L->g[a][c] * (double)z[cp];
        if (cm) *diag += L->g[a][cm], *offd += L->g[a][cm] * (double)z[cm];
    }
}

/* one forward red-black sweep and the residual on level l against the double reference */
static void check_kernels(const vp_mg_level *L)
{
    const size_t m = L->ncell + 2;
    double *b = calloc(m, sizeof *b), *w = calloc(m, sizeof *w);
    float *z = calloc(m, sizeof *z), *zr = calloc(m, sizeof *zr);
    srand(11);
    for (size_t c = 1; c + 1 < m; c++)
        if (L->dg[c] >= 0) {
            b[c] = 1e-3 * (rand() / (double)RAND_MAX - 0.5);
            z[c] = zr[c] = (float)(rand() / (double)RAND_MAX - 0.5);
        }
    vp_mg_smooth(L, b, z, 1);
    double zmax = 0, err = 0;
    for (int colour = 0; colour < 2; colour++)
        for (int k = 0; k < L->n[2]; k++)
            for (int j = 0; j < L->n[1]; j++)
                for (int i = 0; i < L->n[0]; i++) {
                    size_t c = vp_mg_level_index(L, i, j, k);
                    if (!c || ((i + j + k) & 1) != colour) continue;
                    double d, o;
                    ref_cell(L, zr, i, j, k, &d, &o);
                    zr[c] = (L->dg[c] >= 0 && d > 0) ? (float)((b[c] + o) / d) : 0.0f;
                }
    for (size_t c = 1; c + 1 < m; c++) {
        zmax = fmax(zmax, fabs(zr[c]));
        err = fmax(err, fabs((double)z[c] - zr[c]));
    }
    fprintf(stderr, "smoother vs double reference: max diff %.3g of max |z| %.3g\n", err, zmax);
    VP_CHECK(zmax > 0);
    VP_CHECK(err <= 1e-5 * zmax);
    vp_mg_residual(L, b, zr, w);
    double rmax = 0, rerr = 0;
    for (int k = 0; k < L->n[2]; k++)
        for (int j = 0; j < L->n[1]; j++)
            for (int i = 0; i < L->n[0]; i++) {
                size_t c = vp_mg_level_index(L, i, j, k);
                if (!c) continue;
                double d, o;
                ref_cell(L, zr, i, j, k, &d, &o);
                double ref = L->dg[c] >= 0 ? b[c] - (d * zr[c] - o) : 0.0;
                rmax = fmax(rmax, fabs(ref));
                rerr = fmax(rerr, fabs(w[c] - ref));
            }
    fprintf(stderr, "residual vs double reference: max diff %.3g of max |r| %.3g\n", rerr, rmax);
    VP_CHECK(rmax > 0);
    VP_CHECK(rerr <= 1e-4 * rmax);
    free(b), free(w), free(z), free(zr);
}

/* CG's kernels on level l: p . A p from the faces (float terms) and the update x += alpha p,
 * r -= alpha A p (A p in double) against the double reference */
static void check_cg_kernels(const vp_mg_level *L)
{
    const size_t m = L->ncell + 2;
    double *x = calloc(m, sizeof *x), *r = calloc(m, sizeof *r), *x0 = calloc(m, sizeof *x0), *r0 = calloc(m, sizeof *r0);
    float *p = calloc(m, sizeof *p);
    srand(17);
    for (size_t c = 1; c + 1 < m; c++)
        if (L->dg[c] >= 0) {
            /* a smooth field plus noise: A p cancels strongly, as in CG's late iterations */
            p[c] = (float)(1.0 + 1e-3 * (rand() / (double)RAND_MAX - 0.5));
            x[c] = x0[c] = rand() / (double)RAND_MAX;
            r[c] = r0[c] = 1e-3 * (rand() / (double)RAND_MAX - 0.5);
        }
    const double alpha = 0.37;
    const double e = vp_mg_energy(L, p), rr = vp_mg_cg_update(L, p, alpha, x, r);
    double eref = 0, rrref = 0, xerr = 0, rerr = 0, apmax = 0;
    for (int k = 0; k < L->n[2]; k++)
        for (int j = 0; j < L->n[1]; j++)
            for (int i = 0; i < L->n[0]; i++) {
                size_t c = vp_mg_level_index(L, i, j, k);
                if (!c) continue;
                double d, o;
                ref_cell(L, p, i, j, k, &d, &o);
                const double ap = L->dg[c] >= 0 ? d * p[c] - o : 0.0, rn = r0[c] - alpha * ap;
                eref += ap * p[c];
                rrref += rn * rn;
                apmax = fmax(apmax, fabs(ap));
                xerr = fmax(xerr, fabs(x[c] - (x0[c] + alpha * p[c])));
                rerr = fmax(rerr, fabs(r[c] - rn));
            }
    fprintf(stderr, "p.Ap from the faces %.12g, reference %.12g; update: max |dx| %.3g, max |dr| %.3g of max |Ap| %.3g\n",
            e, eref, xerr, rerr, apmax);
    VP_CHECK(eref > 0);
    VP_CHECK_REL(e, eref, 1e-6);
    VP_CHECK(xerr <= 1e-15);
    /* the recursive residual must follow the true one: A p to double rounding of its terms */
    VP_CHECK(rerr <= 1e-12 * apmax);
    VP_CHECK_REL(rr, rrref, 1e-10);
    free(x), free(r), free(x0), free(r0), free(p);
}

/* What rides on a W-cycle visit's last sweep against the separate passes, bit for bit: the
 * residual written over b in place and the sum add += z. n > 40 makes the fine level large
 * enough for the parallel wavefront (its blocks' edge planes). */
static void check_post_sweep(int n)
{
    float *sig;
    double *phi;
    vp_fd_solve_opts o;
    vp_fd_system *s = build_solved(n, &sig, &phi, &o);
    const vp_mg_level *L = &s->mg.lev[0];
    const size_t m = L->ncell + 2;
    double *b1 = calloc(m, sizeof *b1), *b2 = calloc(m, sizeof *b2);
    float *z1 = calloc(m, sizeof *z1), *z2 = calloc(m, sizeof *z2), *a1 = calloc(m, sizeof *a1),
          *a2 = calloc(m, sizeof *a2);
    srand(11);
    for (size_t c = 1; c + 1 < m; c++)
        if (L->dg[c] >= 0) {
            b1[c] = b2[c] = rand() / (double)RAND_MAX - 0.5;
            z1[c] = z2[c] = (float)(rand() / (double)RAND_MAX - 0.5);
            a1[c] = a2[c] = (float)(rand() / (double)RAND_MAX);
        }
    const vp_mg_post post = {.res = b1, .add = a1};
    vp_mg_smooth_post(L, b1, z1, 0, &post);
    vp_mg_smooth(L, b2, z2, 0);
    vp_mg_residual(L, b2, z2, b2);
    for (size_t c = 1; c + 1 < m; c++) a2[c] += z2[c];
    int same = 1;
    double rmax = 0;
    for (size_t c = 0; c < m; c++) same &= z1[c] == z2[c] && b1[c] == b2[c] && a1[c] == a2[c], rmax = fmax(rmax, fabs(b1[c]));
    fprintf(stderr, "sweep with residual and sum (%zu cells): same as the separate passes %d, max |r| %.3g\n",
            L->ncell, same, rmax);
    VP_CHECK(same);
    VP_CHECK(rmax > 0);
    free(b1), free(b2), free(z1), free(z2), free(a1), free(a2);
    vp_fd_system_free(s);
    free(sig), free(phi);
}

static void check_all_kernels(int n)
{
    float *sig;
    double *phi;
    vp_fd_solve_opts o;
    vp_fd_system *s = build_solved(n, &sig, &phi, &o);
    for (int l = 0; l < 2 && l < s->mg.nlev; l++) check_kernels(&s->mg.lev[l]);
    check_cg_kernels(&s->mg.lev[0]);
    /* the fused r.z of the cycle's last sweep against the unfused cycle and an explicit dot */
    const size_t m = s->mg.lev[0].ncell + 2;
    double *r = calloc(m, sizeof *r);
    float *z1 = calloc(m, sizeof *z1), *z2 = calloc(m, sizeof *z2);
    srand(5);
    for (size_t c = 1; c + 1 < m; c++)
        if (s->mg.lev[0].dg[c] >= 0) r[c] = rand() / (double)RAND_MAX - 0.5;
    vp_mg_precondition(&s->mg, r, z1);
    double fused = vp_mg_precondition_dot(&s->mg, r, z2), ref = 0;
    int same = 1;
    for (size_t c = 0; c < m; c++) ref += r[c] * z1[c], same &= z1[c] == z2[c];
    fprintf(stderr, "fused r.z %.12g, explicit %.12g\n", fused, ref);
    VP_CHECK(same);
    VP_CHECK(ref > 0);
    VP_CHECK_REL(fused, ref, 1e-12);
    free(r), free(z1), free(z2);
    vp_fd_system_free(s);
    free(sig), free(phi);
}

int main(void)
{
    double d1, d2;
    int it1 = solve_iterations(40, 1, &d1);
    int it2 = solve_iterations(80, 0, &d2);
    VP_CHECK(it1 <= 30 && it2 <= 30);
    VP_CHECK(abs(it1 - it2) <= 5);
    /* both solvers reach a relative residual of 1e-8: potentials agree to well below 1e-4 V */
    VP_CHECK(d1 < 1e-4);
    fprintf(stderr, "max |phi_mg - phi_jacobi|: %.3g V\n", d1);
    (void)d2;
    check_symmetry(40);
    check_links(40);
    check_all_kernels(40);
    check_post_sweep(40);
    check_post_sweep(56);
    VP_TEST_END();
}
