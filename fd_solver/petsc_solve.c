/* The PETSc backend (vp_petsc.h): MPI and PETSc set-up, and the solve of the native system's
 * linear problem with a KSP on the distributed operator of petsc_dmda.c, whose rows carry
 * vp_fd_problem_setup's diagonal and the face conductances of the native assembly, so both
 * backends solve one set of equations; only the Krylov method and the preconditioner differ. */
#include <fcntl.h>
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "vp_log.h"
#include "vp_petsc_out.h"
#include "petsc_op.h"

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


static double mpi_max(double v)
{
    double m = v;
    MPI_Allreduce(&v, &m, 1, MPI_DOUBLE, MPI_MAX, PETSC_COMM_WORLD);
    return m;
}

/* The operator of the last solve (vp_petsc_op: DMDA, matrix, KSP with its preconditioner set
 * up), kept while the system's spans, faces, diagonal and tolerances are unchanged, so that the
 * basis solves of a montage, which differ only in b, set up the preconditioner once (as the
 * native solver keeps its hierarchy). */
static vp_petsc_op g_op;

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

/* Solves P with the operator of s (built, or kept from the last solve) and gathers the solution
 * into xs (storage order, every rank). */
static PetscErrorCode solve_ksp(vp_fd_system *s, const vp_petsc_box *box, const vp_fd_problem *P,
                                const vp_fd_solve_opts *o, double *xs, vp_fd_stats *st, double t0, double c0)
{
    PetscLogDouble mem0, mem1;
    PetscCall(PetscMemoryGetCurrentUsage(&mem0));
    const uint64_t sig = op_signature(s, o);
    const int reuse = g_op.valid && g_op.sig == sig;
    if (!reuse) {
        vp_petsc_op_free(&g_op);
        PetscCall(vp_petsc_op_build(s, box, P, o, &g_op));
        g_op.sig = sig;
    }
    const vp_petsc_op *op = &g_op;
    Vec x, b, r;
    PetscCall(vp_petsc_op_vec(op, &x));
    PetscCall(VecDuplicate(x, &b));
    PetscCall(vp_petsc_op_rhs(op, P, o->x0, b, x));
    PetscCall(KSPSetInitialGuessNonzero(op->ksp, o->x0 ? PETSC_TRUE : PETSC_FALSE));
    if (vp_petsc_test_hook(op->ksp)) SETERRQ(PETSC_COMM_SELF, PETSC_ERR_LIB, "VP_TEST_KILL_RANK: no monitor");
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
    PetscCall(vp_petsc_op_gather(op, s, x, xs));
    const double t_solve = vp_time_now() - t1, c_solve = vp_fd_cpu_now() - c1;
    PetscCall(PetscMemoryGetCurrentUsage(&mem1));
    /* halo: the values a rank receives per MatMult (the off-diagonal block's columns), largest rank */
    PetscInt ghosts = 0;
    if (g_size > 1) {
        Mat Ad, Ao;
        const PetscInt *colmap;
        PetscCall(MatMPIAIJGetSeqAIJ(op->A, &Ad, &Ao, &colmap));
        PetscCall(MatGetSize(Ao, NULL, &ghosts));
    }
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &ghosts, 1, MPIU_INT, MPI_MAX, PETSC_COMM_WORLD));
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
           "petsc: %d rank(s), DMDA %dx%dx%d (rank 0: %dx%dx%d cells, sub-box system %dx%dx%d), %d of its %d cells in "
           "the solve (%s), %s/%s (%d levels%s), %d iterations to relative residual %.2e (true %.2e, reason %d); "
           "setup %.2f s, solve %.2f s; halo %d values (%.1f kB) per product on the largest rank",
           g_size, (int)op->M[0], (int)op->M[1], (int)op->M[2], (int)op->xm[0], (int)op->xm[1], (int)op->xm[2],
           op->sub_cells[0], op->sub_cells[1], op->sub_cells[2], (int)op->n_solve,
           (int)(op->M[0] * op->M[1] * op->M[2]), op->eliminate ? "the unknowns" : "the others identity rows", kt, pt,
           (int)levels, reuse ? ", kept" : "", (int)its, st->rel_residual, st->true_rel_residual, (int)reason,
           st->setup_s, st->solve_s, (int)ghosts, ghosts * 8e-3);
    if ((size_t)op->n_solve != P->n_active)
        SETERRQ(PETSC_COMM_WORLD, PETSC_ERR_PLIB, "%d rows in the solve, the system has %zu", (int)op->n_solve,
                P->n_active);
    PetscCall(VecDestroy(&r));
    PetscCall(VecDestroy(&x));
    PetscCall(VecDestroy(&b));
    return 0;
}

vp_status vp_petsc_solve_x(vp_fd_system *s, const vp_petsc_box *box, const vp_fd_solve_opts *o, double *x,
                           vp_fd_stats *st)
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
    if (!rc && solve_ksp(s, box, &P, o, xs, st, t0, c0))
        rc = vp_error_set(VP_ERR_NUMERIC, "PETSc: the solve failed (PETSc's message above)");
    if (!rc) vp_fd_problem_output(s, &P, xs, x);
    free(xs);
    vp_fd_problem_free(&P);
    return rc;
}

void vp_petsc_finalize(void)
{
    if (g_init) vp_petsc_op_free(&g_op), PetscFinalize();
    g_init = 0;
}
