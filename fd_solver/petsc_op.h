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
    DM dab;            /* the same cells and split with a box stencil: halo exchanges that reach
                          the edge neighbours (petsc_links.c) */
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
    int32_t *gcomp;    /* per owned cell (DMDA local order): its connected component over all ranks
                          in the last problem set-up (merge_parts), -1 when not conducting */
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

/* 1 when DMDA cell t is this rank's. */
static inline int vp_petsc_op_owns(const vp_petsc_op *op, const PetscInt t[3])
{
    for (int a = 0; a < 3; a++)
        if (t[a] < op->xs[a] || t[a] >= op->xs[a] + op->xm[a]) return 0;
    return 1;
}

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
/* petsc_box.c: the output side. The grid cells of process p = 0 .. np - 1 along axis a: start[p] .. start[p + 1] - 1, the DMDA's
 * split of its box in grid cells, the first process's range widened to the grid's first cell and
 * the last's to its last (clipped to the grid: a range may be empty); start has np + 1 entries
 * (malloc'd). *me: this rank's process along a. Every cell of the grid lies in one range. */
PetscErrorCode vp_petsc_op_axis(const vp_petsc_op *op, int a, int *np, int **start, int *me);
/* g at the stored cells of s (a system of a box of the grid, in grid coordinates; NULL: none)
 * into xs in s's storage order (NAN outside the DMDA and the solve), each rank receiving only
 * those cells (a VecScatter of them). Collective. */
PetscErrorCode vp_petsc_op_box_values(const vp_petsc_op *op, Vec g, const vp_fd_system *s, double *xs);
/* The connected component over all ranks (the last problem set-up's) of grid cells
 * cell[0..n-1] on every rank, -1 for a cell that is not a conducting cell of the DMDA.
 * Collective. */
PetscErrorCode vp_petsc_op_components(const vp_petsc_op *op, const size_t *cell, size_t n, int64_t *comp);
/* A DMDA's global (PETSc) numbering, by rank, each rank's cells i fastest: per axis the first
 * DMDA cell of every process (np[a] + 1 starts), and the first number of every rank. */
typedef struct {
    PetscInt np[3];
    PetscInt *s[3];
    PetscInt *first;
} vp_petsc_numbering;
PetscErrorCode vp_petsc_numbering_init(DM da, vp_petsc_numbering *N);
void vp_petsc_numbering_free(vp_petsc_numbering *N);
/* The global number of DMDA cell t. */
PetscInt vp_petsc_numbering_at(const vp_petsc_numbering *N, const PetscInt t[3]);
/* petsc_links.c: the edge links across the ranks. op->dab made from op->da. */
PetscErrorCode vp_petsc_links_dmda(vp_petsc_op *op);
/* own[l] of every owned cell (DMDA local order) to the other ranks; *ghost (PetscMalloc'd) the
 * values over the ghosted box gxs .. gxs + gxm - 1 of op->dab, edge and corner ghosts included.
 * Collective. */
PetscErrorCode vp_petsc_links_exchange(const vp_petsc_op *op, const PetscScalar *own, PetscScalar **ghost, PetscInt gxs[3],
                                       PetscInt gxm[3]);
/* vp_fd_problem_dist.halo of op (ctx). */
vp_status vp_petsc_links_halo(void *ctx, const float *dg, float *out);
/* The off-diagonal entries of the links that are on in the last problem (sub->fine.link_g > 0),
 * per owned cell l (DMDA local order) of one: the other cell's DMDA coordinates t and v = -g;
 * sorted by l, *e PetscMalloc'd (NULL when none). */
typedef struct {
    size_t l;
    PetscInt t[3];
    PetscScalar v;
} vp_petsc_link_entry;
PetscErrorCode vp_petsc_links_entries(const vp_petsc_op *op, vp_petsc_link_entry **e, size_t *n);
/* The operator of the backend's last solve (petsc_solve.c), for the output side. */
const vp_petsc_op *vp_petsc_op_current(void);

#endif
