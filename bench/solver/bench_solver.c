/* Benchmark of the finite-difference solver against hypre's PFMG-preconditioned CG on the
 * identical linear system (struct interface, 7-point stencil from vp_fd_system_face, Galerkin
 * coarse grids RAP type 0, weighted Jacobi relaxation, skip-relax off, relative residual 1e-8 in
 * the 2-norm). Models: the 4-shell sphere (80/83/89/95 mm) and the procedural head phantom
 * (vp_phantom_head), with 20 mm Dirichlet pads (1 V / 0 V) at the vertex and the nasion.
 * Cells outside the solve get an identity row (diag 1, rhs 0) in hypre. hypre's setup time is
 * matrix assembly plus PCG/PFMG setup; our setup is system assembly plus hierarchy. */
#include <HYPRE_struct_ls.h>
#include <malloc.h>
#include <math.h>
#include <mpi.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_model.h"
#include "vp_fd_system.h"
#include "vp_log.h"

typedef struct {
    int it;
    double setup, solve, rel, cpu;
    size_t bytes, active;
    double peak_mb; /* peak resident memory above the level before the run */
} result;

/* Peak resident memory of a run: the kernel's high-water mark is reset (clear_refs 5) and read
 * back (VmHWM) against the resident size before the run, after the heap gave back what it could */
static double proc_mb(const char *file, const char *key)
{
    FILE *f = fopen(file, "r");
    char line[256];
    double kb = NAN;
    size_t n = strlen(key);
    while (f && fgets(line, sizeof line, f))
        if (!strncmp(line, key, n)) kb = atof(line + n);
    if (f) fclose(f);
    return kb / 1024;
}
static double status_mb(const char *key) { return proc_mb("/proc/self/status", key); }
static double meminfo_mb(const char *key) { return proc_mb("/proc/meminfo", key); }

static double peak_start(void)
{
    malloc_trim(0);
    FILE *f = fopen("/proc/self/clear_refs", "w");
    if (f) fputs("5", f), fclose(f);
    return status_mb("VmRSS:");
}

/* CPU seconds of the process: with one thread, the work done, whatever else runs on the machine */
static double cpu_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int run_ours(const bench_model *m, int threads, double *phi, result *r)
{
    omp_set_num_threads(threads);
    const int n[3] = {m->n[0], m->n[1], m->n[2]};
    const double hh[3] = {m->h, m->h, m->h};
    const double rss0 = peak_start();
    double t0 = vp_time_now(), c0 = cpu_now();
    vp_fd_system *s;
    if (vp_fd_system_create(&s, n, hh, m->sigma, VP_FACES_HARMONIC, NULL)) return -1;
    for (int q = 0; q < m->npad; q++) vp_fd_system_add_dirichlet(s, m->pad[q], 2 * m->sigma[m->pad[q]] * m->h, m->pad_v[q]);
    double t1 = vp_time_now();
    vp_fd_solve_opts o;
    vp_fd_solve_opts_default(&o);
    o.verbose = getenv("VP_BENCH_VERBOSE") != NULL;
    vp_fd_stats st;
    vp_status rc = vp_fd_solve(s, &o, phi, &st);
    r->cpu = cpu_now() - c0;
    r->peak_mb = status_mb("VmHWM:") - rss0;
    vp_fd_system_free(s);
    if (rc) {
        fprintf(stderr, "bench: ours: %s\n", vp_error_message());
        return -1;
    }
    r->it = st.iterations;
    r->rel = st.rel_residual;
    r->setup = (t1 - t0) + st.setup_s; /* assembly + hierarchy */
    r->solve = st.solve_s;
    r->bytes = st.bytes;
    r->active = st.n_active;
    return 0;
}

/* the same system through hypre's struct interface, on the conducting cells' bounding box */
static int run_hypre(const bench_model *m, const double *phi_ours, result *r, double *maxdiff)
{
    const int n[3] = {m->n[0], m->n[1], m->n[2]};
    const double hh[3] = {m->h, m->h, m->h};
    vp_fd_system *s;
    if (vp_fd_system_create(&s, n, hh, m->sigma, VP_FACES_HARMONIC, NULL)) return -1;
    const size_t n0 = (size_t)n[0], n01 = n0 * (size_t)n[1], N = n01 * (size_t)n[2];
    int lo[3] = {n[0], n[1], n[2]}, hi[3] = {-1, -1, -1};
    for (size_t c = 0; c < N; c++)
        if (m->sigma[c] > 0) {
            int ijk[3] = {(int)(c % n0), (int)((c / n0) % (size_t)n[1]), (int)(c / n01)};
            for (int d = 0; d < 3; d++) {
                if (ijk[d] < lo[d]) lo[d] = ijk[d];
                if (ijk[d] > hi[d]) hi[d] = ijk[d];
            }
        }
    double *gd = calloc(N, sizeof *gd), *rhs = calloc(N, sizeof *rhs);
    for (int q = 0; q < m->npad; q++) {
        double g = 2 * m->sigma[m->pad[q]] * m->h;
        gd[m->pad[q]] += g;
        rhs[m->pad[q]] += g * m->pad_v[q];
    }
    const double rss0 = peak_start();
    double t0 = vp_time_now(), c0 = cpu_now();
    HYPRE_StructGrid grid;
    HYPRE_StructGridCreate(MPI_COMM_WORLD, 3, &grid);
    HYPRE_StructGridSetExtents(grid, lo, hi);
    HYPRE_StructGridAssemble(grid);
    HYPRE_StructStencil stencil;
    HYPRE_StructStencilCreate(3, 7, &stencil);
    int offs[7][3] = {{0, 0, 0}, {-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
    for (int e = 0; e < 7; e++) HYPRE_StructStencilSetElement(stencil, e, offs[e]);
    HYPRE_StructMatrix A;
    HYPRE_StructMatrixCreate(MPI_COMM_WORLD, grid, stencil, &A);
    HYPRE_StructMatrixInitialize(A);
    HYPRE_StructVector b, x;
    HYPRE_StructVectorCreate(MPI_COMM_WORLD, grid, &b);
    HYPRE_StructVectorCreate(MPI_COMM_WORLD, grid, &x);
    HYPRE_StructVectorInitialize(b);
    HYPRE_StructVectorInitialize(x);
    const int mx = hi[0] - lo[0] + 1, my = hi[1] - lo[1] + 1;
    double *vals = malloc((size_t)mx * my * 7 * sizeof *vals), *bv = malloc((size_t)mx * my * sizeof *bv),
           *xv = calloc((size_t)mx * my, sizeof *xv);
    int entries[7] = {0, 1, 2, 3, 4, 5, 6};
    for (int k = lo[2]; k <= hi[2]; k++) {
        size_t q = 0;
        for (int j = lo[1]; j <= hi[1]; j++)
            for (int i = lo[0]; i <= hi[0]; i++, q++) {
                size_t c = (size_t)i + n0 * (size_t)j + n01 * (size_t)k;
                double g[6] = {i > 0 ? vp_fd_system_face(s, 0, c - 1) : 0, vp_fd_system_face(s, 0, c),
                               j > 0 ? vp_fd_system_face(s, 1, c - n0) : 0, vp_fd_system_face(s, 1, c),
                               k > 0 ? vp_fd_system_face(s, 2, c - n01) : 0, vp_fd_system_face(s, 2, c)};
                double d = gd[c];
                for (int e = 0; e < 6; e++) d += g[e];
                double *v = vals + 7 * q;
                if (!(m->sigma[c] > 0) || isnan(phi_ours[c])) { /* outside the solve: identity row */
                    v[0] = 1;
                    for (int e = 1; e < 7; e++) v[e] = 0;
                    bv[q] = 0;
                } else {
                    v[0] = d;
                    for (int e = 0; e < 6; e++) v[e + 1] = -g[e];
                    bv[q] = rhs[c];
                }
            }
        int l[3] = {lo[0], lo[1], k}, u[3] = {hi[0], hi[1], k};
        HYPRE_StructMatrixSetBoxValues(A, l, u, 7, entries, vals);
        HYPRE_StructVectorSetBoxValues(b, l, u, bv);
        HYPRE_StructVectorSetBoxValues(x, l, u, xv);
    }
    /* hypre's time starts here: filling the values above is this benchmark's work, not hypre's */
    double t1 = vp_time_now(), c1 = cpu_now();
    (void)c0;
    HYPRE_StructMatrixAssemble(A);
    HYPRE_StructVectorAssemble(b);
    HYPRE_StructVectorAssemble(x);
    HYPRE_StructSolver pcg, pfmg;
    HYPRE_StructPCGCreate(MPI_COMM_WORLD, &pcg);
    HYPRE_StructPCGSetTol(pcg, 1e-8);
    HYPRE_StructPCGSetMaxIter(pcg, 1000);
    HYPRE_StructPCGSetTwoNorm(pcg, 1);
    HYPRE_StructPCGSetRelChange(pcg, 0);
    HYPRE_StructPCGSetLogging(pcg, 1);
    HYPRE_StructPFMGCreate(MPI_COMM_WORLD, &pfmg);
    HYPRE_StructPFMGSetMaxIter(pfmg, 1);
    HYPRE_StructPFMGSetTol(pfmg, 0.0);
    HYPRE_StructPFMGSetZeroGuess(pfmg);
    HYPRE_StructPFMGSetRAPType(pfmg, 0);
    HYPRE_StructPFMGSetRelaxType(pfmg, 1);
    HYPRE_StructPFMGSetNumPreRelax(pfmg, 1);
    HYPRE_StructPFMGSetNumPostRelax(pfmg, 1);
    HYPRE_StructPFMGSetSkipRelax(pfmg, 0);
    HYPRE_StructPCGSetPrecond(pcg, HYPRE_StructPFMGSolve, HYPRE_StructPFMGSetup, pfmg);
    HYPRE_StructPCGSetup(pcg, A, b, x);
    double t2 = vp_time_now();
    HYPRE_StructPCGSolve(pcg, A, b, x);
    double t3 = vp_time_now();
    r->cpu = cpu_now() - c1;
    r->peak_mb = status_mb("VmHWM:") - rss0;
    int it = 0;
    double rel = 0;
    HYPRE_StructPCGGetNumIterations(pcg, &it);
    HYPRE_StructPCGGetFinalRelativeResidualNorm(pcg, &rel);
    /* agreement with our potential */
    double md = 0;
    for (int k = lo[2]; k <= hi[2]; k++) {
        int l[3] = {lo[0], lo[1], k}, u[3] = {hi[0], hi[1], k};
        HYPRE_StructVectorGetBoxValues(x, l, u, xv);
        size_t q = 0;
        for (int j = lo[1]; j <= hi[1]; j++)
            for (int i = lo[0]; i <= hi[0]; i++, q++) {
                size_t c = (size_t)i + n0 * (size_t)j + n01 * (size_t)k;
                if (!isnan(phi_ours[c]) && fabs(xv[q] - phi_ours[c]) > md) md = fabs(xv[q] - phi_ours[c]);
            }
    }
    *maxdiff = md;
    r->it = it;
    r->rel = rel;
    r->setup = t2 - t1;
    (void)t0;
    r->solve = t3 - t2;
    r->bytes = 0;
    HYPRE_StructPCGDestroy(pcg);
    HYPRE_StructPFMGDestroy(pfmg);
    HYPRE_StructMatrixDestroy(A);
    HYPRE_StructVectorDestroy(b);
    HYPRE_StructVectorDestroy(x);
    HYPRE_StructStencilDestroy(stencil);
    HYPRE_StructGridDestroy(grid);
    free(vals), free(bv), free(xv), free(gd), free(rhs);
    vp_fd_system_free(s);
    return 0;
}

int main(int argc, char **argv)
{
    MPI_Init(&argc, &argv);
    const char *cases_default[] = {"shell:2", "shell:1", "head:2", "head:1", "head:0.75"};
    const char **cases = cases_default;
    int ncases = 5;
    if (argc > 1) {
        cases = (const char **)(argv + 1);
        ncases = argc - 1;
    }
    int threads = omp_get_max_threads();
    printf("# voxphantom FD solver vs hypre PFMG-PCG (identical system, rel. residual 1e-8)\n");
    printf("# ours: %d threads (and 1 thread); hypre %s: 1 process (Debian's build has no OpenMP)\n", threads,
           HYPRE_RELEASE_VERSION);
    printf("# total = setup (assembly + hierarchy) + solve, wall s; cpu1, cpuH: CPU s of the 1-thread runs\n");
    printf("# MB, MBH: peak resident memory of the run (ours 2 threads, hypre) above the level before it\n");
    printf("%-10s %10s | %4s %7s %7s %7s %6s %6s | %4s %7s %7s | %4s %7s %7s %7s %6s | %9s %9s %9s | %9s\n", "model",
           "active", "it", "setup_s", "solve_s", "total_s", "B/vox", "MB", "it1", "total1", "cpu1", "itH", "setupH",
           "solveH", "cpuH", "MBH", "ours/hyp", "ours1/hyp", "cpu1/cpuH", "max|dphi|");
    for (int q = 0; q < ncases; q++) {
        char kind[32];
        double res = 1;
        if (sscanf(cases[q], "%31[^:]:%lf", kind, &res) != 2) continue;
        bench_model m;
        if (bench_model_make(&m, kind, res)) {
            printf("%-10s skipped (no phantom or no pads)\n", cases[q]);
            continue;
        }
        size_t N = (size_t)m.n[0] * m.n[1] * m.n[2];
        double *phi = malloc(N * sizeof *phi);
        memset(phi, 0, N * sizeof *phi); /* the output array is the caller's, not the solver's memory */
        result a, a1, h;
        if (run_ours(&m, threads, phi, &a) || run_ours(&m, 1, phi, &a1)) {
            printf("%-10s failed\n", cases[q]);
            continue;
        }
        omp_set_num_threads(threads);
        double md = NAN;
        /* hypre's struct solver holds about 270 bytes per cell of the box (2 mm head: 1.9 GB for
         * 7.1 M cells); on a shared machine it runs only when that fits in the available memory */
        const double need_mb = 270.0 * (double)N / (1 << 20), avail_mb = meminfo_mb("MemAvailable:");
        int hyp = -1;
        if (getenv("VP_BENCH_NO_HYPRE")) {
        } else if (!(need_mb < 0.8 * avail_mb)) {
            printf("# %s: hypre skipped, needs about %.1f GB, %.1f GB available\n", cases[q], need_mb / 1024,
                   avail_mb / 1024);
        } else {
            hyp = run_hypre(&m, phi, &h, &md);
        }
        double to = a.setup + a.solve, t1 = a1.setup + a1.solve, th = hyp ? NAN : h.setup + h.solve;
        printf("%-10s %10zu | %4d %7.2f %7.2f %7.2f %6.1f %6.0f | %4d %7.2f %7.2f | %4d %7.2f %7.2f %7.2f %6.0f | "
               "%9.3f %9.3f %9.3f | %9.2e\n",
               cases[q], a.active, a.it, a.setup, a.solve, to, (double)a.bytes / a.active, a.peak_mb, a1.it, t1, a1.cpu,
               hyp ? -1 : h.it, hyp ? NAN : h.setup, hyp ? NAN : h.solve, hyp ? NAN : h.cpu, hyp ? NAN : h.peak_mb,
               to / th, t1 / th, hyp ? NAN : a1.cpu / h.cpu, md);
        fflush(stdout);
        free(phi);
        bench_model_free(&m);
    }
    MPI_Finalize();
    return 0;
}
