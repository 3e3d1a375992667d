/* The PETSc backend of the solve (`voxphantom solve --backend petsc`, under mpirun): the same
 * linear problem as the native multigrid CG (vp_fd_problem of fd_solver/vp_mg.h: one set of
 * boundary terms) on a PETSc DMDA over the cropped grid, solved by a PETSc KSP. Built when CMake
 * finds PETSc (petsc_solve.c, petsc_dmda.c); otherwise petsc_none.c says so. See
 * docs/solver.md, "PETSc backend".
 *
 * Decomposition: the DMDA splits the box of conducting cells into one sub-box per rank; each
 * rank builds the native system of its sub-box (widened by the sub-voxel window) with the
 * caller's builder, the one assembly of the native solver (vp_petsc_box), and fills its own
 * rows of the matrix from those faces; cells outside the solve are not unknowns (or, with
 * -vp_air identity and by default for -pc_type mg, decoupled identity rows). The
 * boundary terms and the solve's parts still come from the whole system, which every rank
 * holds, and the solution is gathered to every rank, which then runs the same electrode and
 * metric code. Only rank 0 writes outputs and prints. */
#ifndef VP_PETSC_H
#define VP_PETSC_H

#include "vp_fd_system.h"

#ifdef __cplusplus
extern "C" {
#endif

/* 1 when this build has the PETSc backend. */
int vp_petsc_available(void);
/* Initialises MPI and PETSc once (PETSc options from PETSC_OPTIONS and from `options`, a string
 * such as "-ksp_type cg -pc_type hypre", may be NULL); ranks other than 0 then write nothing to
 * stdout/stderr. Without an explicit OMP_NUM_THREADS, each rank's OpenMP threads are the
 * node's cores over the ranks on the node. */
vp_status vp_petsc_init(const char *options);
/* This process's rank and the number of ranks (0 and 1 before vp_petsc_init). */
int vp_petsc_rank(void);
int vp_petsc_size(void);
/* Largest status over the ranks: every rank learns whether any failed (collective). */
vp_status vp_petsc_agree(vp_status st);
void vp_petsc_finalize(void);
/* The caller's system builder for a sub-box: build(ctx, lo, hi, sys, box_lo) builds the native
 * system, without boundary conditions, of the grid's cells lo .. hi - 1 (clipped to the grid;
 * box_lo: the first cell it holds), with the faces the whole grid's system has there except
 * within the sub-voxel window of the sub-box's sides; *sys = NULL (VP_OK) when the sub-box holds
 * no conducting cell. */
typedef struct {
    vp_status (*build)(const void *ctx, const int lo[3], const int hi[3], vp_fd_system **sys, int box_lo[3]);
    const void *ctx;
} vp_petsc_box;

/* vp_fd_solve_x with PETSc's KSP (collective: every rank calls it with the same system):
 * default -ksp_type cg -pc_type gamg, tolerances o->tol (||r||/||b||, unpreconditioned norm)
 * and o->max_iter, overridden by PETSc's options; x in storage order on every rank. s: the
 * whole system with its boundary conditions, box: its builder for sub-boxes. */
vp_status vp_petsc_solve_x(vp_fd_system *s, const vp_petsc_box *box, const vp_fd_solve_opts *o, double *x,
                           vp_fd_stats *st);

#ifdef __cplusplus
}
#endif
#endif
