/* Benchmark of the finite-difference solver against hypre on the identical linear system (the
 * 7-point stencil read back with vp_fd_system_face, harmonic faces, relative residual 1e-8 in the
 * 2-norm): PFMG-PCG through the struct interface (Galerkin coarse grids RAP type 0, weighted
 * Jacobi, 1 pre + 1 post sweep, skip-relax off; cells of the conducting box outside the solve
 * get an identity row) and BoomerAMG-PCG through the IJ interface (the cells in the solve only;
 * HMIS coarsening, extended+i interpolation with at most 4 entries per row, strength 0.5,
 * symmetric hybrid Gauss-Seidel, one V-cycle). Models: the 4-shell sphere (80/83/89/95 mm) and
 * the procedural head phantom (vp_phantom_head), with 20 mm Dirichlet pads (1 V / 0 V) at the
 * vertex and the nasion.
 *
 * Debian's hypre has no OpenMP, so it runs on MPI ranks: run under `mpirun -n P --bind-to none`
 * (bench/solver/run.sh). Rank 0 runs ours on omp_get_max_threads() threads and on 1; hypre runs
 * on 1 rank and on all P (planes of the box split between the ranks by active cells). A rank not
 * taking part in a run sleeps in a polling barrier, so it takes no core from the others. Our
 * setup is the system assembly and the hierarchy; hypre's is its matrix assembly and solver
 * setup (filling the values is this benchmark's work). Memory: the peak resident size of each
 * run above the level before it, summed over the ranks (/proc/self/clear_refs, VmHWM). */
#include <HYPRE.h>
#include <HYPRE_IJ_mv.h>
#include <HYPRE_parcsr_ls.h>
#include <HYPRE_struct_ls.h>
#include <malloc.h>
#include <math.h>
#include <mpi.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_model.h"
#include "vp_fd_system.h"
#include "vp_log.h"
#include "vp_openmp.h"

/* core/vp_openmp.h: idle OpenMP threads sleep on a shared machine, unless the user says otherwise */
VP_OPENMP_PASSIVE_DEFAULT

/* hypre's memory per cell, measured on the 2 mm head (bench output, MB column): the struct
 * solver about 270 bytes per cell of the conducting box (970 per cell in the solve), BoomerAMG
 * about 521 per cell in the solve (the IJ matrix, the hierarchy and the Krylov vectors).
 * A run whose estimate exceeds VP_BENCH_MEM_MB (default 4096, the limit of a run on the shared
 * machine) is skipped with the estimate printed. */
#define PFMG_BYTES 270.0
#define AMG_BYTES 550.0

typedef struct {
    int it, ok;
    double setup, solve, rel, cpu, maxdiff;
    double peak_mb; /* summed over the ranks */
    size_t bytes, active;
} result;

static int rank, nranks;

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

static double peak_start(void)
{
    malloc_trim(0);
    FILE *f = fopen("/proc/self/clear_refs", "w");
    if (f) fputs("5", f), fclose(f);
    return status_mb("VmRSS:");
}

static double cpu_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* a barrier that sleeps: Open MPI's blocking barrier spins, and a spinning idle rank would take
 * the core our threads (or the other ranks) need */
static void sleepy_barrier(MPI_Comm comm)
{
    MPI_Request rq;
    MPI_Ibarrier(comm, &rq);
    int done = 0;
    const struct timespec ms = {0, 1000000};
    for (MPI_Test(&rq, &done, MPI_STATUS_IGNORE); !done; MPI_Test(&rq, &done, MPI_STATUS_IGNORE)) nanosleep(&ms, NULL);
}

static void bcast_big(void *buf, size_t bytes, int root)
{
    for (size_t o = 0; o < bytes; o += (size_t)1 << 30) {
        size_t n = bytes - o < ((size_t)1 << 30) ? bytes - o : ((size_t)1 << 30);
        MPI_Bcast((char *)buf + o, (int)n, MPI_BYTE, root, MPI_COMM_WORLD);
    }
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
    r->ok = 1;
    return 0;
}

/* What every rank holds for the hypre runs of one case: the model, our system (for its faces),
 * the cells in the solve (from our solution on rank 0; 2 = a pad cell), the conducting box and
 * its planes' owners for each rank count, the pads' Dirichlet conductances and right-hand side. */
typedef struct {
    bench_model m;
    vp_fd_system *s;
    uint8_t *in;       /* cell in the solve */
    size_t *pc;        /* pad cells, sorted, each once */
    double *pg, *pr;   /* their Dirichlet conductance and right-hand side */
    int npc;
    int lo[3], hi[3];  /* box of the conducting cells */
    size_t n0, n01, N;
    int *kfirst;       /* [P + 1] first plane of each rank, for the current rank count P */
    int64_t *row0;     /* [nz + 1] number of cells in the solve before each plane */
} hsys;

static int cmp_size(const void *a, const void *b)
{
    size_t x = *(const size_t *)a, y = *(const size_t *)b;
    return (x > y) - (x < y);
}

/* Dirichlet conductance of cell c, and its right-hand side in *rhs */
static double pad_bc(const hsys *H, size_t c, double *rhs)
{
    *rhs = 0;
    if (H->in[c] != 2) return 0;
    const size_t *p = bsearch(&c, H->pc, (size_t)H->npc, sizeof *H->pc, cmp_size);
    *rhs = H->pr[p - H->pc];
    return H->pg[p - H->pc];
}

/* planes split into P contiguous ranges of about equal numbers of cells in the solve */
static void split_planes(hsys *H, int P)
{
    const int64_t tot = H->row0[H->hi[2] + 1] - H->row0[H->lo[2]];
    int k = H->lo[2];
    H->kfirst[0] = k;
    for (int p = 1; p < P; p++) {
        const int64_t want = H->row0[H->lo[2]] + tot * p / P;
        while (k <= H->hi[2] && H->row0[k] < want) k++;
        H->kfirst[p] = k;
    }
    H->kfirst[P] = H->hi[2] + 1;
}

static double face(const hsys *H, int axis, int i, int j, int k, int side)
{
    const int ijk[3] = {i, j, k};
    const size_t st[3] = {1, H->n0, H->n01};
    size_t c = (size_t)i + H->n0 * (size_t)j + H->n01 * (size_t)k;
    if (side < 0) {
        if (ijk[axis] == 0) return 0;
        c -= st[axis];
    }
    return vp_fd_system_face(H->s, axis, c);
}

/* hypre's potential of plane k (box row layout) arrives on rank 0, which compares it with ours */
static double plane_diff(const hsys *H, int k, const double *xv, const double *phi)
{
    double md = 0;
    size_t q = 0;
    for (int j = H->lo[1]; j <= H->hi[1]; j++)
        for (int i = H->lo[0]; i <= H->hi[0]; i++, q++) {
            size_t c = (size_t)i + H->n0 * (size_t)j + H->n01 * (size_t)k;
            if (H->in[c] && fabs(xv[q] - phi[c]) > md) md = fabs(xv[q] - phi[c]);
        }
    return md;
}

static void finish(MPI_Comm comm, result *r, double cpu, double mb)
{
    MPI_Reduce(&cpu, &r->cpu, 1, MPI_DOUBLE, MPI_SUM, 0, comm);
    MPI_Reduce(&mb, &r->peak_mb, 1, MPI_DOUBLE, MPI_SUM, 0, comm);
    r->ok = 1;
}

static void run_pfmg(hsys *H, MPI_Comm comm, int P, const double *phi, result *r)
{
    split_planes(H, P);
    const int k0 = H->kfirst[rank], k1 = H->kfirst[rank + 1] - 1;
    const int mx = H->hi[0] - H->lo[0] + 1, my = H->hi[1] - H->lo[1] + 1;
    const int lo[3] = {H->lo[0], H->lo[1], k0}, hi[3] = {H->hi[0], H->hi[1], k1};
    const double rss0 = peak_start();
    HYPRE_StructGrid grid;
    HYPRE_StructGridCreate(comm, 3, &grid);
    if (k0 <= k1) HYPRE_StructGridSetExtents(grid, (int *)lo, (int *)hi);
    HYPRE_StructGridAssemble(grid);
    HYPRE_StructStencil stencil;
    HYPRE_StructStencilCreate(3, 7, &stencil);
    int offs[7][3] = {{0, 0, 0}, {-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
    for (int e = 0; e < 7; e++) HYPRE_StructStencilSetElement(stencil, e, offs[e]);
    HYPRE_StructMatrix A;
    HYPRE_StructMatrixCreate(comm, grid, stencil, &A);
    HYPRE_StructMatrixInitialize(A);
    HYPRE_StructVector b, x;
    HYPRE_StructVectorCreate(comm, grid, &b);
    HYPRE_StructVectorCreate(comm, grid, &x);
    HYPRE_StructVectorInitialize(b);
    HYPRE_StructVectorInitialize(x);
    double *vals = malloc((size_t)mx * my * 7 * sizeof *vals), *bv = malloc((size_t)mx * my * sizeof *bv),
           *xv = calloc((size_t)mx * my, sizeof *xv);
    int entries[7] = {0, 1, 2, 3, 4, 5, 6};
    for (int k = k0; k <= k1; k++) {
        size_t q = 0;
        for (int j = H->lo[1]; j <= H->hi[1]; j++)
            for (int i = H->lo[0]; i <= H->hi[0]; i++, q++) {
                size_t c = (size_t)i + H->n0 * (size_t)j + H->n01 * (size_t)k;
                double *v = vals + 7 * q;
                if (!H->in[c]) { /* outside the solve: identity row */
                    v[0] = 1;
                    for (int e = 1; e < 7; e++) v[e] = 0;
                    bv[q] = 0;
                    continue;
                }
                double d = pad_bc(H, c, &bv[q]);
                for (int e = 0; e < 6; e++) {
                    v[e + 1] = -face(H, e / 2, i, j, k, e % 2 ? 1 : -1);
                    d -= v[e + 1];
                }
                v[0] = d;
            }
        int l[3] = {H->lo[0], H->lo[1], k}, u[3] = {H->hi[0], H->hi[1], k};
        HYPRE_StructMatrixSetBoxValues(A, l, u, 7, entries, vals);
        HYPRE_StructVectorSetBoxValues(b, l, u, bv);
        HYPRE_StructVectorSetBoxValues(x, l, u, xv);
    }
    MPI_Barrier(comm);
    double t1 = vp_time_now(), c1 = cpu_now();
    HYPRE_StructMatrixAssemble(A);
    HYPRE_StructVectorAssemble(b);
    HYPRE_StructVectorAssemble(x);
    HYPRE_StructSolver pcg, pfmg;
    HYPRE_StructPCGCreate(comm, &pcg);
    HYPRE_StructPCGSetTol(pcg, 1e-8);
    HYPRE_StructPCGSetMaxIter(pcg, 1000);
    HYPRE_StructPCGSetTwoNorm(pcg, 1);
    HYPRE_StructPCGSetRelChange(pcg, 0);
    HYPRE_StructPCGSetLogging(pcg, 1);
    HYPRE_StructPFMGCreate(comm, &pfmg);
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
    MPI_Barrier(comm);
    double t2 = vp_time_now();
    HYPRE_StructPCGSolve(pcg, A, b, x);
    MPI_Barrier(comm);
    double t3 = vp_time_now();
    finish(comm, r, cpu_now() - c1, status_mb("VmHWM:") - rss0);
    HYPRE_StructPCGGetNumIterations(pcg, &r->it);
    HYPRE_StructPCGGetFinalRelativeResidualNorm(pcg, &r->rel);
    r->setup = t2 - t1, r->solve = t3 - t2, r->maxdiff = 0;
    for (int k = H->lo[2]; k <= H->hi[2]; k++) { /* planes to rank 0, in order */
        int owner = 0;
        while (H->kfirst[owner + 1] <= k) owner++;
        int l[3] = {H->lo[0], H->lo[1], k}, u[3] = {H->hi[0], H->hi[1], k};
        if (owner == rank) HYPRE_StructVectorGetBoxValues(x, l, u, xv);
        if (owner != 0 && owner == rank) MPI_Send(xv, mx * my, MPI_DOUBLE, 0, k, comm);
        if (owner != 0 && rank == 0) MPI_Recv(xv, mx * my, MPI_DOUBLE, owner, k, comm, MPI_STATUS_IGNORE);
        if (rank == 0) r->maxdiff = fmax(r->maxdiff, plane_diff(H, k, xv, phi));
    }
    HYPRE_StructPCGDestroy(pcg);
    HYPRE_StructPFMGDestroy(pfmg);
    HYPRE_StructMatrixDestroy(A);
    HYPRE_StructVectorDestroy(b);
    HYPRE_StructVectorDestroy(x);
    HYPRE_StructStencilDestroy(stencil);
    HYPRE_StructGridDestroy(grid);
    free(vals), free(bv), free(xv);
}

/* row numbers within plane k (box row layout), -1 outside the solve */
static void plane_rows(const hsys *H, int k, int *rowpl)
{
    int q = 0, n = 0;
    for (int j = H->lo[1]; j <= H->hi[1]; j++)
        for (int i = H->lo[0]; i <= H->hi[0]; i++, q++)
            rowpl[q] = H->in[(size_t)i + H->n0 * (size_t)j + H->n01 * (size_t)k] ? n++ : -1;
}

static void run_amg(hsys *H, MPI_Comm comm, int P, const double *phi, result *r)
{
    split_planes(H, P);
    const int k0 = H->kfirst[rank], k1 = H->kfirst[rank + 1] - 1;
    const int ilo = (int)H->row0[k0], ihi = (int)H->row0[k1 + 1] - 1;
    const int mx = H->hi[0] - H->lo[0] + 1, my = H->hi[1] - H->lo[1] + 1;
    const size_t npl = (size_t)mx * my;
    int *rp[3] = {malloc(npl * sizeof(int)), malloc(npl * sizeof(int)), malloc(npl * sizeof(int))};
    const double rss0 = peak_start();
    HYPRE_IJMatrix A;
    HYPRE_IJMatrixCreate(comm, ilo, ihi, ilo, ihi, &A);
    HYPRE_IJMatrixSetObjectType(A, HYPRE_PARCSR);
    HYPRE_IJMatrixInitialize(A);
    HYPRE_IJVector b, x;
    HYPRE_IJVectorCreate(comm, ilo, ihi, &b);
    HYPRE_IJVectorCreate(comm, ilo, ihi, &x);
    HYPRE_IJVectorSetObjectType(b, HYPRE_PARCSR);
    HYPRE_IJVectorSetObjectType(x, HYPRE_PARCSR);
    HYPRE_IJVectorInitialize(b);
    HYPRE_IJVectorInitialize(x);
    int *cols = malloc(npl * 7 * sizeof *cols), *ncol = malloc(npl * sizeof *ncol), *rows = malloc(npl * sizeof *rows);
    double *vals = malloc(npl * 7 * sizeof *vals), *bv = malloc(npl * sizeof *bv), *xv = calloc(npl, sizeof *xv);
    /* rp[0], rp[1], rp[2]: row numbers in planes k - 1, k, k + 1 */
    if (k0 > H->lo[2]) plane_rows(H, k0 - 1, rp[0]);
    if (k0 <= k1) plane_rows(H, k0, rp[1]);
    for (int k = k0; k <= k1; k++) {
        if (k < H->hi[2]) plane_rows(H, k + 1, rp[2]);
        int nr = 0, nv = 0;
        size_t q = 0;
        for (int j = H->lo[1]; j <= H->hi[1]; j++)
            for (int i = H->lo[0]; i <= H->hi[0]; i++, q++) {
                if (rp[1][q] < 0) continue;
                size_t c = (size_t)i + H->n0 * (size_t)j + H->n01 * (size_t)k;
                const int nb[6] = {i > H->lo[0] ? rp[1][q - 1] : -1, i < H->hi[0] ? rp[1][q + 1] : -1,
                                   j > H->lo[1] ? rp[1][q - mx] : -1, j < H->hi[1] ? rp[1][q + mx] : -1,
                                   k > H->lo[2] ? rp[0][q] : -1, k < H->hi[2] ? rp[2][q] : -1};
                const int base = nv;
                double d = pad_bc(H, c, &bv[nr]);
                cols[nv++] = (int)H->row0[k] + rp[1][q];
                for (int e = 0; e < 6; e++) {
                    double g = face(H, e / 2, i, j, k, e % 2 ? 1 : -1);
                    d += g; /* a face to a cell outside the solve has g = 0 (air) or is a floating part's */
                    if (nb[e] < 0 || g == 0) continue;
                    const int kk = k + (e == 4 ? -1 : e == 5 ? 1 : 0);
                    cols[nv] = (int)H->row0[kk] + nb[e];
                    vals[nv++] = -g;
                }
                vals[base] = d;
                rows[nr] = cols[base];
                ncol[nr++] = nv - base;
            }
        if (nr) {
            HYPRE_IJMatrixSetValues(A, nr, ncol, rows, cols, vals);
            HYPRE_IJVectorSetValues(b, nr, rows, bv);
            for (int q2 = 0; q2 < nr; q2++) xv[q2] = 0;
            HYPRE_IJVectorSetValues(x, nr, rows, xv);
        }
        int *t = rp[0];
        rp[0] = rp[1], rp[1] = rp[2], rp[2] = t;
    }
    free(cols), free(ncol), free(vals);
    MPI_Barrier(comm);
    double t1 = vp_time_now(), c1 = cpu_now();
    HYPRE_IJMatrixAssemble(A);
    HYPRE_IJVectorAssemble(b);
    HYPRE_IJVectorAssemble(x);
    HYPRE_ParCSRMatrix pA;
    HYPRE_ParVector pb, px;
    HYPRE_IJMatrixGetObject(A, (void **)&pA);
    HYPRE_IJVectorGetObject(b, (void **)&pb);
    HYPRE_IJVectorGetObject(x, (void **)&px);
    HYPRE_Solver pcg, amg;
    HYPRE_ParCSRPCGCreate(comm, &pcg);
    HYPRE_PCGSetTol(pcg, 1e-8);
    HYPRE_PCGSetMaxIter(pcg, 1000);
    HYPRE_PCGSetTwoNorm(pcg, 1);
    HYPRE_PCGSetLogging(pcg, 1);
    HYPRE_BoomerAMGCreate(&amg);
    HYPRE_BoomerAMGSetPrintLevel(amg, 0);
    HYPRE_BoomerAMGSetCoarsenType(amg, 10);  /* HMIS */
    HYPRE_BoomerAMGSetInterpType(amg, 6);    /* extended+i */
    HYPRE_BoomerAMGSetPMaxElmts(amg, 4);
    HYPRE_BoomerAMGSetStrongThreshold(amg, 0.5); /* the 3-D value of the hypre manual */
    HYPRE_BoomerAMGSetRelaxType(amg, 6);     /* symmetric hybrid Gauss-Seidel: a symmetric cycle */
    HYPRE_BoomerAMGSetNumSweeps(amg, 1);
    HYPRE_BoomerAMGSetMaxIter(amg, 1);
    HYPRE_BoomerAMGSetTol(amg, 0.0);
    HYPRE_PCGSetPrecond(pcg, (HYPRE_PtrToSolverFcn)HYPRE_BoomerAMGSolve, (HYPRE_PtrToSolverFcn)HYPRE_BoomerAMGSetup, amg);
    HYPRE_ParCSRPCGSetup(pcg, pA, pb, px);
    MPI_Barrier(comm);
    double t2 = vp_time_now();
    HYPRE_ParCSRPCGSolve(pcg, pA, pb, px);
    MPI_Barrier(comm);
    double t3 = vp_time_now();
    finish(comm, r, cpu_now() - c1, status_mb("VmHWM:") - rss0);
    HYPRE_PCGGetNumIterations(pcg, &r->it);
    HYPRE_PCGGetFinalRelativeResidualNorm(pcg, &r->rel);
    r->setup = t2 - t1, r->solve = t3 - t2, r->maxdiff = 0;
    for (int k = H->lo[2]; k <= H->hi[2]; k++) { /* planes to rank 0, in order */
        int owner = 0;
        while (H->kfirst[owner + 1] <= k) owner++;
        int nr = (int)(H->row0[k + 1] - H->row0[k]);
        if (owner == rank && nr) {
            for (int q = 0; q < nr; q++) rows[q] = (int)H->row0[k] + q;
            HYPRE_IJVectorGetValues(x, nr, rows, bv);
        }
        if (owner != 0 && owner == rank) MPI_Send(bv, nr, MPI_DOUBLE, 0, k, comm);
        if (owner != 0 && rank == 0) MPI_Recv(bv, nr, MPI_DOUBLE, owner, k, comm, MPI_STATUS_IGNORE);
        if (rank != 0) continue;
        plane_rows(H, k, rp[0]);
        for (size_t q = 0; q < npl; q++) xv[q] = rp[0][q] >= 0 ? bv[rp[0][q]] : 0;
        r->maxdiff = fmax(r->maxdiff, plane_diff(H, k, xv, phi));
    }
    HYPRE_ParCSRPCGDestroy(pcg);
    HYPRE_BoomerAMGDestroy(amg);
    HYPRE_IJMatrixDestroy(A);
    HYPRE_IJVectorDestroy(b);
    HYPRE_IJVectorDestroy(x);
    free(rows), free(bv), free(xv);
    for (int q = 0; q < 3; q++) free(rp[q]);
}

/* every rank: the model (rank 0 has it already), our system, the cells in the solve from rank 0 */
static int hsys_make(hsys *H, const char *kind, double res, const uint8_t *in0)
{
    if (rank && bench_model_make(&H->m, kind, res)) return -1;
    const bench_model *m = &H->m;
    const int n[3] = {m->n[0], m->n[1], m->n[2]};
    const double hh[3] = {m->h, m->h, m->h};
    H->n0 = (size_t)n[0], H->n01 = H->n0 * (size_t)n[1], H->N = H->n01 * (size_t)n[2];
    if (vp_fd_system_create(&H->s, n, hh, m->sigma, VP_FACES_HARMONIC, NULL)) return -1;
    H->in = malloc(H->N);
    if (rank == 0) memcpy(H->in, in0, H->N);
    bcast_big(H->in, H->N, 0);
    H->pc = malloc((size_t)m->npad * sizeof *H->pc + 1);
    for (int q = 0; q < m->npad; q++) H->pc[q] = m->pad[q];
    qsort(H->pc, (size_t)m->npad, sizeof *H->pc, cmp_size);
    for (int q = 0; q < m->npad; q++)
        if (!H->npc || H->pc[H->npc - 1] != H->pc[q]) H->pc[H->npc++] = H->pc[q];
    H->pg = calloc((size_t)H->npc + 1, sizeof *H->pg), H->pr = calloc((size_t)H->npc + 1, sizeof *H->pr);
    for (int q = 0; q < m->npad; q++) { /* the terms of a cell in several pads add up, as in the solver */
        size_t *p = bsearch(&m->pad[q], H->pc, (size_t)H->npc, sizeof *H->pc, cmp_size);
        double g = 2 * m->sigma[m->pad[q]] * m->h;
        H->pg[p - H->pc] += g;
        H->pr[p - H->pc] += g * m->pad_v[q];
        if (H->in[m->pad[q]]) H->in[m->pad[q]] = 2;
    }
    for (int d = 0; d < 3; d++) H->lo[d] = n[d], H->hi[d] = -1;
    for (size_t c = 0; c < H->N; c++)
        if (m->sigma[c] > 0) {
            int ijk[3] = {(int)(c % H->n0), (int)((c / H->n0) % (size_t)n[1]), (int)(c / H->n01)};
            for (int d = 0; d < 3; d++) {
                if (ijk[d] < H->lo[d]) H->lo[d] = ijk[d];
                if (ijk[d] > H->hi[d]) H->hi[d] = ijk[d];
            }
        }
    H->row0 = calloc((size_t)n[2] + 1, sizeof *H->row0);
    for (int k = 0; k < n[2]; k++) {
        int64_t cnt = 0;
        for (size_t c = H->n01 * (size_t)k; c < H->n01 * (size_t)(k + 1); c++) cnt += H->in[c] != 0;
        H->row0[k + 1] = H->row0[k] + cnt;
    }
    H->kfirst = malloc(((size_t)nranks + 1) * sizeof *H->kfirst);
    return 0;
}

static void hsys_free(hsys *H)
{
    vp_fd_system_free(H->s);
    free(H->in), free(H->pc), free(H->pg), free(H->pr), free(H->row0), free(H->kfirst);
    bench_model_free(&H->m);
}

static void print_row(const char *model, size_t active, const char *solver, int P, const result *r, const result *ours)
{
    if (!r->ok) return;
    double tot = r->setup + r->solve, to = ours && ours->ok ? ours->setup + ours->solve : NAN;
    printf("%-10s %10zu | %-13s %2d | %4d %8.2f %8.2f %8.2f %8.2f %7.0f %7.1f | %8.2f %8.2f | %9.2e\n", model, active,
           solver, P, r->it, r->setup, r->solve, tot, r->cpu, r->peak_mb,
           r->bytes ? (double)r->bytes / (double)active : r->peak_mb * 1048576.0 / (double)active,
           ours ? tot / to : 1.0, ours && ours->ok ? r->cpu / ours->cpu : 1.0, r->maxdiff);
}

int main(int argc, char **argv)
{
    MPI_Init(&argc, &argv);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &nranks);
    const char *cases_default[] = {"head:2", "head:1", "head:0.75"};
    const char **cases = cases_default;
    int ncases = 3;
    if (argc > 1) {
        cases = (const char **)(argv + 1);
        ncases = argc - 1;
    }
    const double cap_mb = getenv("VP_BENCH_MEM_MB") ? atof(getenv("VP_BENCH_MEM_MB")) : 4096;
    const int threads = omp_get_max_threads();
    if (rank == 0) {
        printf("# voxphantom MG-PCG vs hypre %s PFMG-PCG and BoomerAMG-PCG, identical system, rel. residual 1e-8\n",
               HYPRE_RELEASE_VERSION);
        printf("# P: our OpenMP threads or hypre's MPI ranks (Debian's hypre has no OpenMP); wall s; cpu: CPU s, all "
               "ranks; MB: peak resident memory of the run, all ranks; B/act: ours vp_fd_stats.bytes, hypre MB, per "
               "cell in the solve; x_ours: total (cpu) over ours at the same P\n");
        printf("# hypre runs where its estimated memory fits in %.0f MB (VP_BENCH_MEM_MB); load average %s", cap_mb,
               "at start: ");
        FILE *f = fopen("/proc/loadavg", "r");
        char la[64] = "";
        if (f && fgets(la, sizeof la, f)) printf("%.15s\n", la);
        if (f) fclose(f);
        printf("%-10s %10s | %-13s %2s | %4s %8s %8s %8s %8s %7s %7s | %8s %8s | %9s\n", "model", "active", "solver", "P",
               "it", "setup_s", "solve_s", "total_s", "cpu_s", "MB", "B/act", "x_ours", "cpu_x", "max|dphi|");
        fflush(stdout);
    }
    for (int q = 0; q < ncases; q++) {
        char kind[32];
        double res = 1;
        if (sscanf(cases[q], "%31[^:]:%lf", kind, &res) != 2) continue;
        hsys H;
        memset(&H, 0, sizeof H);
        result ours[2] = {{0}}, pf[2] = {{0}}, amg[2] = {{0}};
        int go[2] = {0, 0}; /* pfmg, amg */
        double need[2] = {0, 0};
        double *phi = NULL;
        uint8_t *in = NULL;
        size_t active = 0;
        if (rank == 0) {
            if (bench_model_make(&H.m, kind, res)) {
                printf("%-10s skipped (no phantom or no pads)\n", cases[q]);
            } else {
                size_t N = (size_t)H.m.n[0] * H.m.n[1] * H.m.n[2];
                phi = calloc(N, sizeof *phi); /* the output array is the caller's, not the solver's memory */
                if (run_ours(&H.m, threads, phi, &ours[0]) || run_ours(&H.m, 1, phi, &ours[1])) {
                    printf("%-10s failed\n", cases[q]);
                } else {
                    in = malloc(N);
                    for (size_t c = 0; c < N; c++) in[c] = !isnan(phi[c]);
                    active = ours[0].active;
                    /* the box of the conducting cells bounds the struct grid; every rank holds a copy
                     * of the model, our system and the masks besides hypre */
                    size_t box = 0;
                    {
                        int lo[3] = {H.m.n[0], H.m.n[1], H.m.n[2]}, hi[3] = {-1, -1, -1};
                        for (size_t c = 0; c < N; c++)
                            if (H.m.sigma[c] > 0) {
                                int ijk[3] = {(int)(c % (size_t)H.m.n[0]), (int)((c / (size_t)H.m.n[0]) % (size_t)H.m.n[1]),
                                              (int)(c / ((size_t)H.m.n[0] * H.m.n[1]))};
                                for (int d = 0; d < 3; d++) {
                                    if (ijk[d] < lo[d]) lo[d] = ijk[d];
                                    if (ijk[d] > hi[d]) hi[d] = ijk[d];
                                }
                            }
                        box = (size_t)(hi[0] - lo[0] + 1) * (size_t)(hi[1] - lo[1] + 1) * (size_t)(hi[2] - lo[2] + 1);
                    }
                    const double copies = nranks * ((double)N * 5 + (double)active * 24) / 1048576.0;
                    need[0] = PFMG_BYTES * (double)box / 1048576.0 + copies;
                    need[1] = AMG_BYTES * (double)active / 1048576.0 + copies;
                    for (int s = 0; s < 2; s++) go[s] = !getenv("VP_BENCH_NO_HYPRE") && need[s] <= cap_mb;
                }
            }
            print_row(cases[q], active, "ours MG-PCG", threads, &ours[0], NULL);
            print_row(cases[q], active, "ours MG-PCG", 1, &ours[1], NULL);
            for (int s = 0; s < 2; s++)
                if (ours[0].ok && !go[s])
                    printf("%-10s %10zu | %-13s    | skipped: needs about %.1f GB (%d ranks), over %.1f GB\n", cases[q],
                           active, s ? "BoomerAMG-PCG" : "PFMG-PCG", need[s] / 1024, nranks, cap_mb / 1024);
            fflush(stdout);
        }
        sleepy_barrier(MPI_COMM_WORLD);
        MPI_Bcast(go, 2, MPI_INT, 0, MPI_COMM_WORLD);
        if (go[0] || go[1]) {
            if (hsys_make(&H, kind, res, in)) MPI_Abort(MPI_COMM_WORLD, 1);
            for (int s = 0; s < 2; s++)
                for (int pi = 0; go[s] && pi < 2; pi++) {
                    const int P = pi ? nranks : 1;
                    if (pi && nranks == 1) continue;
                    MPI_Comm comm;
                    MPI_Comm_split(MPI_COMM_WORLD, rank < P ? 0 : MPI_UNDEFINED, rank, &comm);
                    if (rank < P) {
                        if (s == 0) run_pfmg(&H, comm, P, phi, &pf[pi]);
                        else run_amg(&H, comm, P, phi, &amg[pi]);
                        MPI_Comm_free(&comm);
                    }
                    sleepy_barrier(MPI_COMM_WORLD);
                    if (rank == 0) {
                        const result *o = P == threads ? &ours[0] : P == 1 ? &ours[1] : NULL;
                        print_row(cases[q], active, s ? "BoomerAMG-PCG" : "PFMG-PCG", P, s ? &amg[pi] : &pf[pi], o);
                        fflush(stdout);
                    }
                }
            hsys_free(&H);
        } else if (rank == 0) {
            bench_model_free(&H.m);
        }
        free(phi), free(in);
    }
    MPI_Finalize();
    return 0;
}
