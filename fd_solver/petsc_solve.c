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

/* The operator of the last solve (vp_petsc_op: DMDA, sub-box system, matrix, KSP with its
 * preconditioner set up), kept while the sub-box system and its Dirichlet terms are unchanged, so
 * that the basis solves of a montage, which differ only in b, set up the preconditioner once (as
 * the native solver keeps its hierarchy); and the solutions, DMDA global vectors. */
static vp_petsc_op g_op;
#define VP_PETSC_SLOTS 64
static Vec g_slot[VP_PETSC_SLOTS];

static PetscErrorCode solve_ksp(const vp_petsc_box *box, const vp_fd_solve_opts *o, int slot, vp_fd_stats *st,
                                vp_status *vst)
{
    const double t0 = vp_time_now(), c0 = vp_fd_cpu_now();
    PetscLogDouble mem0, mem1;
    PetscCall(PetscMemoryGetCurrentUsage(&mem0));
    PetscCall(vp_petsc_op_problem(box, &g_op, vst));
    if (*vst) return 0;
    int reuse;
    PetscCall(vp_petsc_op_matrix(&g_op, o, &reuse));
    const vp_petsc_op *op = &g_op;
    const vp_fd_problem *P = &op->P;
    Vec x, b, r;
    PetscCall(vp_petsc_op_vec(op, &x));
    PetscCall(VecDuplicate(x, &b));
    PetscCall(vp_petsc_op_rhs(op, b));
    PetscCall(VecSet(x, 0));
    PetscCall(KSPSetInitialGuessNonzero(op->ksp, PETSC_FALSE));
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
    /* the potential stays distributed: the slot's DMDA vector */
    PetscCall(VecDestroy(&g_slot[slot]));
    PetscCall(vp_petsc_op_output(op, x, &g_slot[slot]));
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
    PetscInt most = op->n_mine, least = op->n_mine;
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &most, 1, MPIU_INT, MPI_MAX, PETSC_COMM_WORLD));
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &least, 1, MPIU_INT, MPI_MIN, PETSC_COMM_WORLD));
    /* the largest sub-box system (bytes of the rank's own problem data) */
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
           "the solve (%s; %d to %d per rank), %s/%s (%d levels%s), %d iterations to relative residual %.2e (true %.2e, reason %d); "
           "setup %.2f s, solve %.2f s; halo %d values (%.1f kB) per product on the largest rank",
           g_size, (int)op->M[0], (int)op->M[1], (int)op->M[2], (int)op->xm[0], (int)op->xm[1], (int)op->xm[2],
           op->sub_cells[0], op->sub_cells[1], op->sub_cells[2], (int)op->n_solve,
           (int)(op->M[0] * op->M[1] * op->M[2]), op->eliminate ? "the unknowns" : "the others identity rows", (int)least,
           (int)most, kt, pt,
           (int)levels, reuse ? ", kept" : "", (int)its, st->rel_residual, st->true_rel_residual, (int)reason,
           st->setup_s, st->solve_s, (int)ghosts, ghosts * 8e-3);
    if ((size_t)op->n_solve != P->n_active)
        SETERRQ(PETSC_COMM_WORLD, PETSC_ERR_PLIB, "%d rows in the solve, the problem has %zu", (int)op->n_solve,
                P->n_active);
    PetscCall(VecDestroy(&r));
    PetscCall(VecDestroy(&x));
    PetscCall(VecDestroy(&b));
    return 0;
}

static vp_status check_slot(int slot)
{
    if (!g_init) return vp_error_set(VP_ERR_INTERNAL, "PETSc backend used before vp_petsc_init");
    if (slot < 0 || slot >= VP_PETSC_SLOTS) return vp_error_set(VP_ERR_INTERNAL, "PETSc: no solution slot %d", slot);
    return VP_OK;
}

/* check_slot, and the slot holds a potential */
static vp_status filled_slot(int slot)
{
    vp_status rc = check_slot(slot);
    if (!rc && !g_slot[slot]) rc = vp_error_set(VP_ERR_INTERNAL, "PETSc: solution slot %d is empty", slot);
    return rc;
}

vp_status vp_petsc_solve_box(const vp_petsc_box *box, const vp_fd_solve_opts *o, int slot, vp_fd_stats *st)
{
    vp_status rc = check_slot(slot);
    if (rc) return rc;
    vp_fd_solve_opts def;
    if (!o) vp_fd_solve_opts_default(&def), o = &def;
    if (o->x0) return vp_error_set(VP_ERR_ARG, "--backend petsc: a warm start (initial guess) is not supported");
    vp_fd_stats local;
    if (!st) st = &local;
    if (solve_ksp(box, o, slot, st, &rc) && !rc)
        rc = vp_error_set(VP_ERR_NUMERIC, "PETSc: the solve failed (PETSc's message above)");
    return rc;
}

vp_status vp_petsc_values(int slot, const size_t *cell, size_t n, double *v)
{
    vp_status rc = filled_slot(slot);
    if (!rc && vp_petsc_op_values(&g_op, g_slot[slot], cell, n, v)) rc = vp_error_set(VP_ERR_MEM, "PETSc: reading the potential failed");
    return rc;
}

vp_status vp_petsc_combine(int dst, const double *w, int m, double shift)
{
    vp_status rc = check_slot(dst);
    for (int j = 0; !rc && j < m; j++)
        rc = filled_slot(j);
    if (rc) return rc;
    Vec y;
    if (VecDuplicate(g_slot[0], &y) || VecSet(y, 0)) return vp_error_set(VP_ERR_MEM, "PETSc: out of memory for a potential");
    for (int j = 0; j < m; j++) VecAXPY(y, w[j], g_slot[j]);
    if (shift != 0) VecShift(y, shift);
    VecDestroy(&g_slot[dst]);
    g_slot[dst] = y;
    return VP_OK;
}

vp_status vp_petsc_gather(int slot, const vp_fd_system *s, int all, double *x)
{
    vp_status rc = filled_slot(slot);
    if (!rc && vp_petsc_op_gather(&g_op, g_slot[slot], s, all, x)) rc = vp_error_set(VP_ERR_MEM, "PETSc: gathering the potential failed");
    return rc;
}

void vp_petsc_release(int keep)
{
    if (!g_init) return;
    for (int j = 0; j < VP_PETSC_SLOTS; j++)
        if (j != keep) VecDestroy(&g_slot[j]);
    /* the matrix, the preconditioner and the sub-box system; the DMDA stays for the kept slot */
    if (g_op.has_P) vp_fd_problem_free(&g_op.P), g_op.has_P = 0;
    vp_petsc_op_free(&g_op, 1);
    vp_fd_system_free(g_op.sub), g_op.sub = NULL, g_op.has_sub = 0;
}

const vp_petsc_op *vp_petsc_op_current(void)
{
    return &g_op;
}

vp_status vp_petsc_own_box(int lo[3], int hi[3])
{
    if (!g_init || !g_op.da) return vp_error_set(VP_ERR_INTERNAL, "PETSc: no decomposition before a solve");
    for (int a = 0; a < 3; a++) {
        int np, me, *start;
        if (vp_petsc_op_axis(&g_op, a, &np, &start, &me)) return vp_error_set(VP_ERR_MEM, "PETSc: out of memory");
        lo[a] = start[me], hi[a] = start[me + 1];
        free(start);
    }
    return VP_OK;
}

vp_status vp_petsc_box_potential(int slot, const vp_fd_system *s, double *x)
{
    vp_status rc = filled_slot(slot);
    if (!rc && vp_petsc_op_box_values(&g_op, g_slot[slot], s, x))
        rc = vp_error_set(VP_ERR_MEM, "PETSc: receiving the potential of the rank's box failed");
    return rc;
}

vp_status vp_petsc_components(const size_t *cell, size_t n, int64_t *comp)
{
    if (!g_init || !g_op.da) return vp_error_set(VP_ERR_INTERNAL, "PETSc: no decomposition before a solve");
    if (vp_petsc_op_components(&g_op, cell, n, comp)) return vp_error_set(VP_ERR_MEM, "PETSc: reading the parts failed");
    return VP_OK;
}

void vp_petsc_finalize(void)
{
    if (g_init) {
        for (int j = 0; j < VP_PETSC_SLOTS; j++) VecDestroy(&g_slot[j]);
        vp_petsc_op_free(&g_op, 0), PetscFinalize();
    }
    g_init = 0;
}
