/* The solver against the machine's memory bandwidth.
 *
 * 1. A STREAM triad a[i] = b[i] + s c[i] over three double arrays far larger than the caches,
 *    OpenMP static, first touch by the same threads; best (and median) of 10 passes, on all
 *    threads and on one, 24 bytes per element (STREAM's convention: write-allocate traffic not
 *    counted). The better of the two best passes is the reference bandwidth.
 * 2. The fastest of `reps` MG-PCG solves of a benchmark model (bench_model.h; a best window
 *    like the triad's, on a shared machine) and, per multigrid level, the bytes
 *    the cycle must move between memory and the cores, counted from the data structures
 *    (vp_mg.h) with the same convention as the triad: every array a kernel reads or writes is
 *    counted once per pass (neighbour rows are assumed to come from cache), plus the seconds the
 *    solver's own per-level timers measured, hence GB/s and the fraction of the triad's.
 *
 *   bench_bandwidth [model:res_mm] [reps]     (default head:2, 3)
 *
 * Bytes per stored cell of a level (g: 3 float face conductances, dg: float, b: double right-hand
 * side, z: float correction; Nc: cells of the next coarser level). A red-black sweep is one pass
 * (a wavefront: mg_smooth.c), the restriction rides on the last sweep before the coarse
 * correction and the prolongation on the first after it, reading from cache:
 *   sweep of red-black GS              read g, dg, b, z; write z              12+4+8+4+4 = 32
 *   first sweep from z = 0             read g, dg, b; write z                             28
 *   + restriction (last sweep before)  write bc                                      + 8 Nc
 *   + prolongation (first sweep after) read zc                                       + 4 Nc
 *   W-cycle second visit, on the last sweeps of both visits (mg_cycle.c):
 *                                      residual into b: write b                         + 8
 *                                      z += z2: read z; write z                         + 8
 *   CG iteration (fine level)          p . A p: read g, dg, p                             20
 *                                      x += a p, r -= a A p (A p recomputed), r.r:
 *                                        read g, dg, p, x, r; write x, r                  52
 *                                      p = z + beta p: read z, p; write p                 12
 * A visit of a level with nu >= 1 sweeps moves 28 + 32 (nu - 1) before and 32 nu after the
 * coarse correction, + 12 Nc. The fine level's CG time is the solve time less the levels'
 * timers. */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_model.h"
#include "vp_fd_system.h"
#include "vp_log.h"
#include "vp_openmp.h"
#include "vp_mg.h"

/* core/vp_openmp.h: idle OpenMP threads sleep on a shared machine, unless the user says otherwise */
VP_OPENMP_PASSIVE_DEFAULT

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* GB/s of the best pass; *median: of the median pass */
static double triad_gbs(size_t n, int threads, double *median)
{
    double *a = malloc(n * sizeof *a), *b = malloc(n * sizeof *b), *c = malloc(n * sizeof *c);
    if (!a || !b || !c) {
        free(a), free(b), free(c);
        return NAN;
    }
#pragma omp parallel for schedule(static) num_threads(threads)
    for (size_t i = 0; i < n; i++) a[i] = 0, b[i] = 1, c[i] = 2;
    double t[10];
    const double s = 3.0;
    for (int rep = 0; rep < 10; rep++) {
        double t0 = vp_time_now();
#pragma omp parallel for schedule(static) num_threads(threads)
        for (size_t i = 0; i < n; i++) a[i] = b[i] + s * c[i];
        t[rep] = vp_time_now() - t0;
    }
    volatile double sink = a[n / 2];
    (void)sink;
    free(a), free(b), free(c);
    qsort(t, 10, sizeof *t, cmp_double);
    *median = 24.0 * (double)n / (0.5 * (t[4] + t[5])) * 1e-9;
    return 24.0 * (double)n / t[0] * 1e-9;
}

int main(int argc, char **argv)
{
    const char *spec = argc > 1 ? argv[1] : "head:2";
    const int reps = argc > 2 ? atoi(argv[2]) : 3;
    char kind[32];
    double res = 2;
    if (sscanf(spec, "%31[^:]:%lf", kind, &res) != 2 || reps < 1) {
        fprintf(stderr, "usage: bench_bandwidth [model:res_mm] [reps]   (model shell or head; default head:2 3)\n");
        return 2;
    }
    const int threads = omp_get_max_threads();
    const size_t n = (size_t)1 << 25; /* 3 x 256 MiB */
    double med1, med;
    const double bwt = triad_gbs(n, threads, &med), bw1 = triad_gbs(n, 1, &med1);
    const double bw = bwt > bw1 ? bwt : bw1; /* the machine's bandwidth: the better of the two */
    printf("# STREAM triad, 3 x %zu MiB doubles, best (median) of 10: %.2f (%.2f) GB/s on %d threads, %.2f (%.2f) on 1;"
           " of_triad below: of %.2f GB/s\n",
           n * sizeof(double) >> 20, bwt, med, threads, bw1, med1, bw);

    bench_model m;
    if (bench_model_make(&m, kind, res)) return 1;
    const double hh[3] = {m.h, m.h, m.h};
    vp_fd_system *s;
    if (vp_fd_system_create(&s, m.n, hh, m.sigma, VP_FACES_HARMONIC, NULL)) {
        fprintf(stderr, "bench: %s\n", vp_error_message());
        return 1;
    }
    for (int q = 0; q < m.npad; q++) vp_fd_system_add_dirichlet(s, m.pad[q], 2 * m.sigma[m.pad[q]] * m.h, m.pad_v[q]);
    const size_t N = (size_t)m.n[0] * m.n[1] * m.n[2];
    double *phi = malloc(N * sizeof *phi);
    vp_fd_solve_opts o;
    vp_fd_solve_opts_default(&o);
    vp_fd_stats st = {0}, one;
    /* the first solve builds the hierarchy and touches the memory; the fastest of the next
     * `reps` is reported, with its per-level timers */
    vp_mg_level timers[VP_MG_MAX_LEVELS];
    st.solve_s = INFINITY;
    if (!phi || vp_fd_solve(s, &o, phi, &one)) {
        fprintf(stderr, "bench: %s\n", vp_error_message());
        return 1;
    }
    const vp_mg *mg = &s->mg;
    for (int rep = 0; rep < reps; rep++) {
        if (vp_fd_solve(s, &o, phi, &one)) {
            fprintf(stderr, "bench: %s\n", vp_error_message());
            return 1;
        }
        if (one.solve_s < st.solve_s) st = one, memcpy(timers, mg->lev, sizeof timers);
    }
    printf("# %s: %zu active voxels, %d levels, %d CG iterations, solve %.3f s wall (fastest of %d), %.3f s CPU (all "
           "threads), %.1f B per active voxel, true relative residual %.2e\n",
           spec, st.n_active, mg->nlev, st.iterations, st.solve_s, reps, st.cpu_solve_s,
           (double)st.bytes / (double)st.n_active, st.true_rel_residual);
    printf("%-5s %10s %7s %10s %9s %8s %8s %8s\n", "level", "cells", "visits", "B/cell/vis", "GB", "s", "GB/s",
           "of_triad");
    double t_levels = 0, gb_all = 0;
    for (int l = 0; l < mg->nlev; l++) {
        const vp_mg_level *L = &timers[l];
        const double nf = (double)L->ncell, nc = l + 1 < mg->nlev ? (double)timers[l + 1].ncell : 0;
        const double t = L->t_smooth + L->t_restrict + L->t_prolong + L->t_direct;
        t_levels += t;
        if (l == mg->nlev - 1) {
            printf("%-5d %10.0f %7ld %10s %9s %8.3f %8s %8s   (dense direct solve)\n", l, nf, L->n_visits, "-", "-", t,
                   "-", "-");
            continue;
        }
        const int nu = l ? mg->nu_coarse : mg->nu;
        const double visits = (double)L->n_visits;
        const double second = l ? visits / mg->gamma * (mg->gamma - 1) : 0; /* W-cycle second visits */
        double bytes = visits * (nu ? (28 + 32.0 * (nu - 1) + 32.0 * nu) * nf + 12 * nc /* sweeps, transfers */
                                    : 28 * nf + 8 * nc + 12 * nf + 4 * nc); /* (nu = 0: passes of their own) */
        bytes += second * (8 + 8) * nf; /* second visit: residual, z += z2 on the sweeps */
        const double gb = bytes * 1e-9;
        gb_all += gb;
        printf("%-5d %10.0f %7ld %10.1f %9.2f %8.3f %8.2f %8.2f\n", l, nf, L->n_visits, bytes / (visits * nf), gb, t,
               gb / t, gb / t / bw);
    }
    const double nf = (double)timers[0].ncell, its = st.iterations;
    const double t_cg = st.solve_s - t_levels;
    /* the initial z and p = z, and per iteration A p, the updates, p = z + beta p (none after the last) */
    const double cg_gb = (its * (20 + 52) + (its - 1) * 12) * nf * 1e-9;
    gb_all += cg_gb;
    printf("%-5s %10.0f %7.0f %10.1f %9.2f %8.3f %8.2f %8.2f\n", "CG", nf, its, 84.0, cg_gb, t_cg, cg_gb / t_cg,
           cg_gb / t_cg / bw);
    printf("%-5s %10s %7s %10.1f %9.2f %8.3f %8.2f %8.2f   (per CG iteration: %.3f s, %.2f GB)\n", "all", "", "",
           gb_all * 1e9 / (its * nf), gb_all, st.solve_s, gb_all / st.solve_s, gb_all / st.solve_s / bw,
           st.solve_s / its, gb_all / its);
    vp_fd_system_free(s);
    free(phi);
    bench_model_free(&m);
    return 0;
}
