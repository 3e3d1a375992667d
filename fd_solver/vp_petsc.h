/* The PETSc backend of the solve (`voxphantom solve --backend petsc`, under mpirun): the same
 * linear problem as the native multigrid CG (vp_fd_problem of fd_solver/vp_mg.h: one set of
 * boundary terms) on a PETSc DMDA over the cropped grid, solved by a PETSc KSP. Built when CMake
 * finds PETSc (petsc_solve.c, petsc_dmda.c), as the module libvp_petsc.so that vp_petsc_init
 * loads (petsc_load.c, vp_petsc_module.h); before that, or without it, the process is rank 0 of 1
 * and vp_petsc_init says why the backend is absent. See docs/solver.md, "PETSc backend".
 *
 * Decomposition: the DMDA splits the box of conducting cells into one sub-box per rank; each
 * rank builds the native system of its sub-box only (widened by the sub-voxel window) with the
 * caller's builder, the one assembly of the native solver (vp_petsc_box), adds the boundary
 * terms of the cells it owns with the caller's code, and fills its own rows of the matrix from
 * those faces; cells outside the solve are not unknowns (or, with -vp_air identity and by
 * default for -pc_type mg, decoupled identity rows). The floating and pure-current parts, the
 * projection of b and its norm are reductions over the ranks (vp_fd_problem_setup_dist): no rank
 * holds the whole system during a solve.
 *
 * What a rank holds after a solve: its sub-box system (its own cells and a halo of
 * VP_SV_MAXW + 3 cells, clipped to the grid) and, per solution slot, the potential on its own
 * cells (a PETSc Vec in the operator's layout: NAN outside the solve). vp_petsc_values reads the
 * potential at a few cells on every rank (electrode faces), vp_petsc_combine superposes slots,
 * after the solves each rank receives the potential of its own box and a halo only
 * (vp_petsc_box_potential) into the system of that box: the field and metric code runs on it,
 * each rank on its own box with the sums reduced (vp_petsc_out.h); vp_petsc_gather copies a slot
 * into the storage order of a whole-grid system on rank 0, for the NIfTI/.vdb fields and figures
 * rank 0 writes. Rank 0 alone prints and writes results.json, regions.csv, figures and NIfTI/.vdb
 * fields; every rank writes its part of fields.h5. */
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
/* Rank 0's bytes to every rank (collective; nothing to do on one rank). */
vp_status vp_petsc_bcast(void *buf, size_t bytes);
/* Every rank's `bytes` bytes into all (rank r's at r * bytes) on rank 0 (collective). */
vp_status vp_petsc_gather_bytes(const void *mine, size_t bytes, void *all);
void vp_petsc_finalize(void);
/* The caller's problem, per rank: build(ctx, lo, hi, sys, box_lo) builds the native system,
 * without boundary conditions, of the grid's cells lo .. hi - 1 (clipped to the grid; box_lo: the
 * first cell it holds), with the faces the whole grid's system has there except within the
 * sub-voxel window of the sub-box's sides; *sys = NULL (VP_OK) when the sub-box holds no
 * conducting cell. links(ctx, sys, box_lo, box_n, own_lo, own_hi) gives that system (NULL: none)
 * the edge links of the whole grid's system with a cell in own_lo .. own_hi - 1, with their
 * native conductances (collective). bcs(ctx, sys, box_lo, box_n, own_lo, own_hi) adds to that system the boundary
 * conditions of the grid cells own_lo .. own_hi - 1 only (each cell's on the rank that owns it).
 * dims: the grid; lo, hi: the box of conducting cells of the grid (inclusive), the DMDA's box,
 * split so that every rank gets about as many conducting cells (planes). key: the sub-box
 * systems' identity (the conductivities): the same key keeps the system of the last solve. */
typedef struct {
    vp_status (*build)(const void *ctx, const int lo[3], const int hi[3], vp_fd_system **sys, int box_lo[3]);
    vp_status (*links)(const void *ctx, vp_fd_system *sys, const int box_lo[3], const int box_n[3], const int own_lo[3],
                       const int own_hi[3]);
    vp_status (*bcs)(const void *ctx, vp_fd_system *sys, const int box_lo[3], const int box_n[3], const int own_lo[3],
                     const int own_hi[3]);
    const void *ctx;
    int dims[3];  /* the grid's cells per axis */
    int lo[3], hi[3];
    const size_t *planes[3]; /* conducting cells per plane lo[a] .. hi[a] of each axis (NULL: even split) */
    uint64_t key;
} vp_petsc_box;

/* Solves the caller's problem with PETSc's KSP (collective): default -ksp_type cg -pc_type gamg,
 * tolerances o->tol (||r||/||b||, unpreconditioned norm) and o->max_iter, overridden by PETSc's
 * options; the potential (zero mean on every pure-current part, NAN outside the solve) stays
 * distributed in solution slot `slot` (0 .. 63). o->x0 is not supported (NULL). */
vp_status vp_petsc_solve_box(const vp_petsc_box *box, const vp_fd_solve_opts *o, int slot, vp_fd_stats *st);
/* The potential of slot at grid cells cell[0..n-1] (grid index of the caller's grid) on every
 * rank: NAN outside the solve (collective). */
vp_status vp_petsc_values(int slot, const size_t *cell, size_t n, double *v);
/* Slot dst = sum_j w[j] * slot j (j = 0 .. m - 1) + shift (collective). */
vp_status vp_petsc_combine(int dst, const double *w, int m, double shift);
/* Slot `slot` in the storage order of s, the whole grid's system on the receiving ranks (rank 0,
 * or every rank when all is 1; s and x are not read elsewhere); collective. */
vp_status vp_petsc_gather(int slot, const vp_fd_system *s, int all, double *x);
/* Frees the operator and the sub-box system, keeping slot `keep` (-1: none) and the DMDA. */
void vp_petsc_release(int keep);
/* The slot the output side keeps the solution in (the sensitivity re-solves use slots from 0). */
#define VP_PETSC_KEPT 63
/* This rank's box of the grid, cells lo .. hi - 1: the DMDA's part of the rank in grid cells
 * (the ranks' boxes split the box of conducting cells by conducting cells), widened to the
 * grid's sides on the outer ranks, so that the ranks' boxes partition the grid (a box may be
 * empty). After a solve. */
vp_status vp_petsc_own_box(int lo[3], int hi[3]);
/* Slot `slot` at the stored cells of s, a system of a box of the grid in grid coordinates (NULL:
 * none on this rank), in its storage order; each rank receives only those cells. Collective. */
vp_status vp_petsc_box_potential(int slot, const vp_fd_system *s, double *x);
/* The connected components (over all ranks, of the last solve's problem) of grid cells
 * cell[0..n-1] on every rank: -1 for a cell outside the conducting cells. Collective. */
vp_status vp_petsc_components(const size_t *cell, size_t n, int64_t *comp);

#ifdef __cplusplus
}
#endif
#endif
