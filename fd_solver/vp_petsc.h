/* The PETSc backend of the solve (`voxphantom solve --backend petsc`, under mpirun): the same
 * linear problem as the native multigrid CG (vp_fd_problem of fd_solver/vp_mg.h: one assembly,
 * one set of boundary terms), handed to a PETSc KSP as a distributed AIJ matrix. Built when
 * CMake finds PETSc (petsc_solve.c); otherwise petsc_none.c says so. See docs/solver.md,
 * "PETSc backend".
 *
 * Decomposition: every rank reads the labels and builds the native system (labels and faces
 * cost tens of bytes per voxel, the solver's hierarchy is not built); the unknowns, the cells
 * in the solve in storage order, are split into contiguous row blocks, each rank assembles and
 * solves its block, and the solution is gathered to every rank, which then runs the same
 * electrode and metric code. Only rank 0 writes outputs and prints. */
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
/* vp_fd_solve_x with PETSc's KSP (collective: every rank calls it with the same system):
 * default -ksp_type cg -pc_type gamg, tolerances o->tol (||r||/||b||, unpreconditioned norm)
 * and o->max_iter, overridden by PETSc's options; x in storage order on every rank. */
vp_status vp_petsc_solve_x(vp_fd_system *s, const vp_fd_solve_opts *o, double *x, vp_fd_stats *st);

#ifdef __cplusplus
}
#endif
#endif
