/* The PETSc backend (vp_petsc.h): MPI and PETSc set-up, and the solve of the native system's
 * linear problem with a KSP. The matrix is filled from vp_fd_problem_setup's diagonal and
 * vp_fd_stencil's face conductances, the same numbers the native CG multiplies with, so both
 * backends solve one set of equations; only the Krylov method and the preconditioner differ. */
#include <fcntl.h>
#include <math.h>
#include <omp.h>
#include <petscksp.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "vp_log.h"
#include "vp_mg.h"
#include "vp_petsc.h"

static int g_init, g_rank, g_size = 1;

int vp_petsc_available(void) { return 1; }
int vp_petsc_rank(void) { return g_rank; }
int vp_petsc_size(void) { return g_size; }

vp_status vp_petsc_init(const char *options)
{
    if (g_init) return VP_OK;
    if (PetscInitializeNoArguments()) return vp_error_set(VP_ERR_INTERNAL, "PETSc: initialisation failed");
    g_init = 1;
    MPI_Comm_rank(PETSC_COMM_WORLD, &g_rank);
    MPI_Comm_size(PETSC_COMM_WORLD, &g_size);
    if (g_rank > 0) {
        /* the ranks run the same code on the same data: rank 0 speaks for all of them */
        int fd = open("/dev/null", O_WRONLY);
        if (fd >= 0) dup2(fd, STDOUT_FILENO), dup2(fd, STDERR_FILENO), close(fd);
    }
    if (options && *options && PetscOptionsInsertString(NULL, options))
        return vp_error_set(VP_ERR_ARG, "--petsc-options: PETSc cannot parse '%s'", options);
    PetscMemorySetGetMaximumUsage();
    if (!getenv("OMP_NUM_THREADS")) {
        /* ranks on one node share its cores: no more threads than cores in all */
        MPI_Comm node;
        int nl = 1;
        if (MPI_Comm_split_type(PETSC_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node) == MPI_SUCCESS) {
            MPI_Comm_size(node, &nl);
            MPI_Comm_free(&node);
        }
        int t = omp_get_num_procs() / nl;
        omp_set_num_threads(t > 1 ? t : 1);
    }
    return VP_OK;
}

vp_status vp_petsc_agree(vp_status st)
{
    if (!g_init) return st;
    int mine = (int)st, all = mine;
    MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_MAX, PETSC_COMM_WORLD);
    if (all && !mine) vp_error_set((vp_status)all, "another rank failed");
    return (vp_status)all;
}


/* Row gid[c] of A: the diagonal first, then the conducting neighbours; returns the count. */
static int row_entries(const vp_mg_level *L, const PetscInt *gid, size_t r, size_t t, PetscInt *cols, PetscScalar *vals)
{
    const size_t c = L->off[r] + t;
    size_t nb[6];
    float g[6];
    const int m = vp_fd_stencil(L, r, t, nb, g);
    double diag = L->dg[c];
    int k = 1;
    for (int q = 0; q < m; q++) {
        diag += g[q];
        if (g[q] > 0) cols[k] = gid[nb[q]], vals[k++] = -(double)g[q];
    }
    cols[0] = gid[c], vals[0] = diag;
    return k;
}

static double mpi_max(double v)
{
    double m = v;
    MPI_Allreduce(&v, &m, 1, MPI_DOUBLE, MPI_MAX, PETSC_COMM_WORLD);
    return m;
}

/* This rank's rows (storage cells c_lo .. c_hi-1, unknowns lo .. hi-1): with A NULL, counts
 * each row's entries in the diagonal and off-diagonal blocks; else sets them in A. */
static PetscErrorCode assemble_rows(const vp_mg_level *L, const PetscInt *gid, PetscInt lo, PetscInt hi, size_t c_lo,
                                    size_t c_hi, Mat A, PetscInt *d_nnz, PetscInt *o_nnz)
{
    PetscInt cols[7];
    PetscScalar vals[7];
    for (size_t r = 0; r < L->nrow; r++) {
        if (L->off[r + 1] <= c_lo || L->off[r] >= c_hi) continue;
        for (size_t t = 0, len = L->off[r + 1] - L->off[r]; t < len; t++) {
            const size_t c = L->off[r] + t;
            if (c < c_lo || c >= c_hi || gid[c] < 0) continue;
            const int k = row_entries(L, gid, r, t, cols, vals);
            if (A) PetscCall(MatSetValues(A, 1, cols, k, cols, vals, INSERT_VALUES));
            else
                for (int q = 0; q < k; q++) (cols[q] >= lo && cols[q] < hi ? d_nnz : o_nnz)[gid[c] - lo]++;
        }
    }
    return 0;
}

/* The null space of A on the pure-current parts: one normalised indicator per part. */
static PetscErrorCode set_null_space(Mat A, const vp_fd_problem *P, const PetscInt *gid, PetscInt lo, size_t c_lo,
                                     size_t c_hi)
{
    Vec *v;
    MatNullSpace ns;
    PetscCall(PetscMalloc1(P->n_neumann, &v));
    for (int q = 0; q < P->n_neumann; q++) {
        PetscCall(MatCreateVecs(A, &v[q], NULL));
        PetscCall(VecSet(v[q], 0));
    }
    PetscScalar **a;
    PetscCall(PetscMalloc1(P->n_neumann, &a));
    for (int q = 0; q < P->n_neumann; q++) PetscCall(VecGetArray(v[q], &a[q]));
    for (size_t c = c_lo; c < c_hi; c++)
        if (gid[c] >= 0 && P->part[c] >= 0) a[P->part[c]][gid[c] - lo] = 1.0 / sqrt(P->part_count[P->part[c]]);
    for (int q = 0; q < P->n_neumann; q++) PetscCall(VecRestoreArray(v[q], &a[q]));
    PetscCall(MatNullSpaceCreate(PETSC_COMM_WORLD, PETSC_FALSE, P->n_neumann, v, &ns));
    PetscCall(MatSetNullSpace(A, ns));
    PetscCall(MatNullSpaceDestroy(&ns));
    for (int q = 0; q < P->n_neumann; q++) PetscCall(VecDestroy(&v[q]));
    PetscCall(PetscFree(v));
    PetscCall(PetscFree(a));
    return 0;
}

/* The operator of the last solve: matrix, KSP (its preconditioner set up) and numbering, kept
 * while the system's spans, faces, diagonal and tolerances are unchanged, so that the basis
 * solves of a montage, which differ only in b, set up the preconditioner once (as the native
 * solver keeps its hierarchy). */
typedef struct {
    int valid;
    uint64_t sig;
    Mat A;
    KSP ksp;
    PetscInt *gid; /* storage index -> unknown, -1 outside the solve */
    PetscInt lo, hi; /* this rank's unknowns */
    size_t c_lo, c_hi; /* and their storage indices */
} petsc_op;
static petsc_op g_op;

static void op_free(petsc_op *op)
{
    if (!op->valid) return;
    KSPDestroy(&op->ksp);
    MatDestroy(&op->A);
    PetscFree(op->gid);
    memset(op, 0, sizeof *op);
}

static uint64_t hash_words(uint64_t h, const void *p, size_t bytes)
{
    const unsigned char *b = p;
    for (size_t i = 0; i + 4 <= bytes; i += 4) {
        uint32_t u;
        memcpy(&u, b + i, 4);
        h = (h ^ u) * 1099511628211ull;
    }
    return h ^ bytes;
}

static uint64_t op_signature(const vp_fd_system *s, const vp_fd_solve_opts *o)
{
    const vp_mg_level *L = &s->fine;
    const size_t n = L->ncell;
    uint64_t h = 1469598103934665603ull;
    h = hash_words(h, L->off, (L->nrow + 1) * sizeof *L->off);
    h = hash_words(h, L->a, L->nrow * sizeof *L->a);
    for (int d = 0; d < 3; d++) h = hash_words(h, L->g[d], (n + 2) * sizeof(float));
    h = hash_words(h, L->dg, (n + 2) * sizeof(float));
    const double tol = o->tol;
    const int it = o->max_iter;
    h = hash_words(h, &tol, sizeof tol);
    return hash_words(h, &it, sizeof it);
}

/* The matrix of P on this rank's rows and its KSP, set up (g_op). */
static PetscErrorCode op_build(const vp_fd_system *s, const vp_fd_problem *P, const vp_fd_solve_opts *o, petsc_op *op)
{
    const MPI_Comm comm = PETSC_COMM_WORLD;
    const vp_mg_level *L = &s->fine;
    const size_t n = L->ncell;
    /* the unknowns: the cells in the solve, numbered in storage order, split in contiguous blocks */
    PetscInt N = 0, nloc = PETSC_DECIDE, hi;
    if (P->n_active >= (size_t)PETSC_MAX_INT)
        SETERRQ(comm, PETSC_ERR_SUP, "%zu unknowns need PETSc with 64-bit indices", P->n_active);
    PetscCall(PetscMalloc1(n + 2, &op->gid));
    PetscInt *gid = op->gid;
    gid[0] = gid[n + 1] = -1;
    for (size_t c = 1; c <= n; c++) gid[c] = L->dg[c] >= 0 ? N++ : -1;
    PetscCall(PetscSplitOwnership(comm, &nloc, &N));
    PetscCallMPI(MPI_Scan(&nloc, &hi, 1, MPIU_INT, MPI_SUM, comm));
    const PetscInt lo = hi - nloc;
    size_t c_lo = 1, c_hi = n + 1; /* this rank's rows: storage indices c_lo .. c_hi - 1 */
    while (c_lo <= n && !(gid[c_lo] >= lo)) c_lo++;
    for (size_t c = c_lo; c <= n; c++)
        if (gid[c] >= hi) {
            c_hi = c;
            break;
        }
    op->lo = lo, op->hi = hi, op->c_lo = c_lo, op->c_hi = c_hi;
    PetscInt *d_nnz, *o_nnz;
    PetscCall(PetscCalloc2(nloc, &d_nnz, nloc, &o_nnz));
    PetscCall(assemble_rows(L, gid, lo, hi, c_lo, c_hi, NULL, d_nnz, o_nnz));
    PetscCall(MatCreateAIJ(comm, nloc, nloc, N, N, 0, d_nnz, 0, o_nnz, &op->A));
    PetscCall(PetscFree2(d_nnz, o_nnz));
    PetscCall(MatSetOption(op->A, MAT_SYMMETRIC, PETSC_TRUE));
    PetscCall(assemble_rows(L, gid, lo, hi, c_lo, c_hi, op->A, NULL, NULL));
    PetscCall(MatAssemblyBegin(op->A, MAT_FINAL_ASSEMBLY));
    PetscCall(MatAssemblyEnd(op->A, MAT_FINAL_ASSEMBLY));
    if (P->n_neumann) PetscCall(set_null_space(op->A, P, gid, lo, c_lo, c_hi));
    /* the solver: CG + GAMG unless PETSc's options say otherwise; the native stopping test */
    PC pc;
    PetscCall(KSPCreate(comm, &op->ksp));
    PetscCall(KSPSetOperators(op->ksp, op->A, op->A));
    PetscCall(KSPSetType(op->ksp, KSPCG));
    PetscCall(KSPGetPC(op->ksp, &pc));
    PetscCall(PCSetType(pc, PCGAMG));
    PetscCall(KSPSetNormType(op->ksp, KSP_NORM_UNPRECONDITIONED));
    PetscCall(KSPSetTolerances(op->ksp, o->tol > 0 ? o->tol : 1e-8, PETSC_DEFAULT, PETSC_DEFAULT,
                               o->max_iter > 0 ? o->max_iter : 200));
    PetscCall(KSPSetFromOptions(op->ksp));
    PetscCall(KSPSetUp(op->ksp));
    op->valid = 1;
    return 0;
}

/* Solves P with the operator of s (built, or kept from the last solve) and gathers the solution
 * into xs (storage order, every rank). */
static PetscErrorCode solve_ksp(vp_fd_system *s, const vp_fd_problem *P, const vp_fd_solve_opts *o, double *xs,
                                vp_fd_stats *st, double t0, double c0)
{
    const size_t n = s->fine.ncell;
    PetscLogDouble mem0, mem1;
    PetscCall(PetscMemoryGetCurrentUsage(&mem0));
    const uint64_t sig = op_signature(s, o);
    const int reuse = g_op.valid && g_op.sig == sig;
    if (!reuse) {
        op_free(&g_op);
        PetscCall(op_build(s, P, o, &g_op));
        g_op.sig = sig;
    }
    const petsc_op *op = &g_op;
    const PetscInt *gid = op->gid, lo = op->lo;
    Vec x, b, r;
    PetscScalar *xa, *ba;
    PetscCall(MatCreateVecs(op->A, &x, &b));
    PetscCall(VecGetArray(b, &ba));
    PetscCall(VecGetArray(x, &xa));
    for (size_t c = op->c_lo; c < op->c_hi; c++)
        if (gid[c] >= 0) ba[gid[c] - lo] = P->b[c], xa[gid[c] - lo] = o->x0 && isfinite(o->x0[c]) ? o->x0[c] : 0;
    PetscCall(VecRestoreArray(b, &ba));
    PetscCall(VecRestoreArray(x, &xa));
    PetscCall(KSPSetInitialGuessNonzero(op->ksp, o->x0 ? PETSC_TRUE : PETSC_FALSE));
    const double t_setup = vp_time_now() - t0, c_setup = vp_fd_cpu_now() - c0;
    const double t1 = vp_time_now(), c1 = vp_fd_cpu_now();
    PetscCall(KSPSolve(op->ksp, b, x));
    KSPConvergedReason reason;
    PetscInt its, levels = 0;
    PetscReal rnorm, tnorm;
    PetscBool is_mg;
    PC pc;
    PetscCall(KSPGetPC(op->ksp, &pc));
    PetscCall(KSPGetConvergedReason(op->ksp, &reason));
    PetscCall(KSPGetIterationNumber(op->ksp, &its));
    PetscCall(KSPGetResidualNorm(op->ksp, &rnorm));
    PetscCall(PetscObjectTypeCompareAny((PetscObject)pc, &is_mg, PCMG, PCGAMG, ""));
    if (is_mg) PetscCall(PCMGGetLevels(pc, &levels));
    /* the true residual ||b - A x|| */
    PetscCall(VecDuplicate(b, &r));
    PetscCall(MatMult(op->A, x, r));
    PetscCall(VecAYPX(r, -1.0, b));
    PetscCall(VecNorm(r, NORM_2, &tnorm));
    /* every rank gets the whole solution: the electrode and metric code runs on each */
    VecScatter sc;
    Vec xall;
    const PetscScalar *xr;
    PetscCall(VecScatterCreateToAll(x, &sc, &xall));
    PetscCall(VecScatterBegin(sc, x, xall, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecScatterEnd(sc, x, xall, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecGetArrayRead(xall, &xr));
    for (size_t c = 0; c < n + 2; c++) xs[c] = gid[c] >= 0 ? xr[gid[c]] : 0;
    PetscCall(VecRestoreArrayRead(xall, &xr));
    const double t_solve = vp_time_now() - t1, c_solve = vp_fd_cpu_now() - c1;
    PetscCall(PetscMemoryGetCurrentUsage(&mem1));
    KSPType kt;
    PCType pt;
    PetscCall(KSPGetType(op->ksp, &kt));
    PetscCall(PCGetType(pc, &pt));
    memset(st, 0, sizeof *st);
    st->iterations = (int)its;
    st->rel_residual = P->bnorm > 0 ? rnorm / P->bnorm : 0;
    st->true_rel_residual = P->bnorm > 0 ? tnorm / P->bnorm : 0;
    st->converged = reason > 0;
    st->levels = (int)levels;
    st->n_active = P->n_active;
    st->n_floating = P->n_float;
    st->n_floating_parts = P->n_float_parts;
    st->setup_s = mpi_max(t_setup), st->solve_s = mpi_max(t_solve);
    st->cpu_setup_s = c_setup, st->cpu_solve_s = c_solve;
    st->bytes = (size_t)mpi_max(mem1 - mem0); /* the largest rank's growth over the solve */
    vp_log(o->verbose ? VP_LOG_INFO : VP_LOG_DEBUG,
           "petsc: %d rank(s), %zu unknowns, %s/%s (%d levels%s), %d iterations to relative residual %.2e (true %.2e, "
           "reason %d); setup %.2f s, solve %.2f s",
           g_size, P->n_active, kt, pt, (int)levels, reuse ? ", kept" : "", (int)its, st->rel_residual,
           st->true_rel_residual, (int)reason, st->setup_s, st->solve_s);
    PetscCall(VecScatterDestroy(&sc));
    PetscCall(VecDestroy(&xall));
    PetscCall(VecDestroy(&r));
    PetscCall(VecDestroy(&x));
    PetscCall(VecDestroy(&b));
    return 0;
}

vp_status vp_petsc_solve_x(vp_fd_system *s, const vp_fd_solve_opts *o, double *x, vp_fd_stats *st)
{
    if (!g_init) return vp_error_set(VP_ERR_INTERNAL, "PETSc backend used before vp_petsc_init");
    vp_fd_solve_opts def;
    if (!o) vp_fd_solve_opts_default(&def), o = &def;
    vp_fd_stats local;
    if (!st) st = &local;
    const double t0 = vp_time_now(), c0 = vp_fd_cpu_now();
    vp_fd_problem P;
    vp_status rc = vp_petsc_agree(vp_fd_problem_setup(s, &P));
    if (rc) return rc;
    double *xs = vp_malloc_huge((P.n + 2) * sizeof *xs);
    rc = vp_petsc_agree(xs ? VP_OK : vp_error_set(VP_ERR_MEM, "solver: out of memory for %zu cells", P.n));
    if (!rc && solve_ksp(s, &P, o, xs, st, t0, c0))
        rc = vp_error_set(VP_ERR_NUMERIC, "PETSc: the solve failed (PETSc's message above)");
    if (!rc) vp_fd_problem_output(s, &P, xs, x);
    free(xs);
    vp_fd_problem_free(&P);
    return rc;
}

void vp_petsc_finalize(void)
{
    op_free(&g_op);
    if (g_init) PetscFinalize();
    g_init = 0;
}
