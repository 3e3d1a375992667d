/* The PETSc backend's operator (petsc_dmda.c, used by petsc_solve.c): the DMDA over the cropped
 * grid, the matrix of this rank's rows assembled from its sub-box system, and the KSP on it.
 * Internal to fd_solver/petsc_*.c; the contract is vp_petsc.h. */
#ifndef VP_PETSC_OP_H
#define VP_PETSC_OP_H

#include <petscdmda.h>
#include <petscksp.h>

#include "vp_mg.h"
#include "vp_petsc.h"

typedef struct {
    int valid;
    uint64_t sig;      /* the whole system and tolerances it was built for */
    DM da;             /* M[0] x M[1] x M[2] cells, cell (i,j,k) is grid cell clo + (i,j,k) */
    Mat A;
    KSP ksp;
    int clo[3];
    PetscInt M[3];
    PetscInt xs[3], xm[3]; /* this rank's cells: xs .. xs + xm - 1 */
    size_t nloc;       /* xm[0] * xm[1] * xm[2] */
    size_t *sidx;      /* per owned cell (DMDA local order, i fastest): storage index in the whole
                          system, 0 when not stored */
    int eliminate;     /* 1: only the cells in the solve are unknowns (-vp_air eliminate); 0: the
                          DMDA's cells, the others identity rows (-vp_air identity) */
    PetscInt *row_of;  /* per owned cell: its row among this rank's rows, -1 when not an unknown */
    PetscInt n_solve;  /* cells in the solve, all ranks */
    int sub_cells[3];  /* the sub-box system's box (cells), for the log */
} vp_petsc_op;

/* The DMDA, this rank's sub-box system and rows, the null space of P's pure-current parts and
 * the KSP (CG + GAMG unless PETSc's options say otherwise), set up. Collective. */
PetscErrorCode vp_petsc_op_build(const vp_fd_system *s, const vp_petsc_box *box, const vp_fd_problem *P,
                                 const vp_fd_solve_opts *o, vp_petsc_op *op);
void vp_petsc_op_free(vp_petsc_op *op);
/* A vector of the operator's rows. */
PetscErrorCode vp_petsc_op_vec(const vp_petsc_op *op, Vec *v);
/* b (and the initial guess x from o->x0, when given) on this rank's rows, from P. */
PetscErrorCode vp_petsc_op_rhs(const vp_petsc_op *op, const vp_fd_problem *P, const double *x0, Vec b, Vec x);
/* The DMDA vector x gathered to every rank, in the whole system's storage order (xs, n + 2). */
PetscErrorCode vp_petsc_op_gather(const vp_petsc_op *op, const vp_fd_system *s, Vec x, double *xs);

#endif
