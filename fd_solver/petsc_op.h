/* The PETSc backend's operator (petsc_dmda.c, used by petsc_solve.c): the DMDA over the box of
 * conducting cells, this rank's sub-box system and problem (its own cells' boundary terms, the
 * parts reduced over the ranks), the matrix of its rows and the KSP on it. Internal to
 * fd_solver/petsc_*.c; the contract is vp_petsc.h. */
#ifndef VP_PETSC_OP_H
#define VP_PETSC_OP_H

#include <petscdmda.h>
#include <petscksp.h>

#include "vp_mg.h"
#include "vp_petsc.h"

typedef struct {
    /* the decomposition: fixed for a box */
    DM da;             /* M[0] x M[1] x M[2] cells, cell (i,j,k) is grid cell clo + (i,j,k) */
    int dims[3], clo[3], chi[3];
    PetscInt M[3];
    PetscInt xs[3], xm[3]; /* this rank's cells: xs .. xs + xm - 1 */
    size_t nloc;       /* xm[0] * xm[1] * xm[2] */
    /* the sub-box system of this rank's cells (NULL: none of them conducts), for box key `key` */
    vp_fd_system *sub;
    int has_sub;
    uint64_t key;
    int box_lo[3];
    size_t *sidx;      /* per owned cell (DMDA local order, i fastest): storage index in sub, 0 when
                          not stored */
    uint8_t *own;      /* per storage index of sub: 1 for this rank's cells */
    vp_fd_problem P;   /* the problem of the last solve (sub's dg: its Dirichlet part) */
    int has_P;
    /* the matrix and the solver, kept while sub, its dg and the tolerances are unchanged */
    int valid;
    uint64_t sig;
    Mat A;
    KSP ksp;
    int eliminate;     /* 1: only the cells in the solve are unknowns (-vp_air eliminate); 0: the
                          DMDA's cells, the others identity rows (-vp_air identity) */
    PetscInt *row_of;  /* per owned cell: its row among this rank's rows, -1 when not an unknown */
    PetscInt n_solve;  /* cells in the solve, all ranks */
    PetscInt n_mine;   /* of them this rank's */
    int sub_cells[3];  /* the sub-box system's box (cells), for the log */
} vp_petsc_op;

/* The DMDA over box's cells and this rank's sub-box system (kept while box->key is unchanged),
 * its own cells' boundary conditions and the problem reduced over the ranks. Collective. */
PetscErrorCode vp_petsc_op_problem(const vp_petsc_box *box, vp_petsc_op *op, vp_status *st);
/* The matrix of this rank's rows, the null space of the pure-current parts and the KSP (CG +
 * GAMG unless PETSc's options say otherwise), set up; kept when nothing changed (*reused = 1).
 * Collective. */
PetscErrorCode vp_petsc_op_matrix(vp_petsc_op *op, const vp_fd_solve_opts *o, int *reused);
/* Frees the matrix and the solver (matrix_only) or everything. */
void vp_petsc_op_free(vp_petsc_op *op, int matrix_only);
/* A vector of the operator's rows. */
PetscErrorCode vp_petsc_op_vec(const vp_petsc_op *op, Vec *v);
/* b on this rank's rows, from the problem. */
PetscErrorCode vp_petsc_op_rhs(const vp_petsc_op *op, Vec b);
/* The solution x of the rows as a DMDA global vector (*g, created): zero mean on every
 * pure-current part, NAN outside the solve (vp_fd_problem_output). Collective. */
PetscErrorCode vp_petsc_op_output(const vp_petsc_op *op, Vec x, Vec *g);
/* The DMDA global vector g in the storage order of the whole system s, on rank 0 or (all) on every
 * rank. Collective. */
PetscErrorCode vp_petsc_op_gather(const vp_petsc_op *op, Vec g, const vp_fd_system *s, int all, double *xs);
/* g at grid cells cell[0..n-1] on every rank (NAN outside the DMDA). Collective. */
PetscErrorCode vp_petsc_op_values(const vp_petsc_op *op, Vec g, const size_t *cell, size_t n, double *v);

#endif
