/* The output side of the PETSc backend (fd_solver/petsc_metrics.c, petsc_output.c; without
 * the backend loaded, petsc_load.c: the native passes): the power pass and the metrics of a solution reduced over the MPI
 * ranks, each rank on its own box of the domain grid (fd_solver/vp_metrics_box.h says what a
 * rank must hold), the fields written in parallel with PETSc's HDF5 viewer, and the collective
 * helpers of the output folder. Collective: every rank calls them in the same order. See
 * docs/solver.md, "PETSc backend". */
#ifndef VP_PETSC_OUT_H
#define VP_PETSC_OUT_H

#include "vp_metrics_box.h"
#include "vp_solve.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The power pass and the metrics (vp_solve_finish's two stages) with each rank on its own box
 * of the domain grid (vp_petsc_own_box), from sol->sys and sol->phi of that box and a halo, and the sums, counts and grey-matter percentiles (an exact distributed
 * selection) reduced over the ranks. */
vp_status vp_petsc_power(vp_solution *sol);
vp_status vp_petsc_metrics(vp_solution *sol, const vp_labels *v);

/* For the files rank 0 writes from whole fields (NIfTI, .vdb, figures) after a solve on several
 * ranks: on rank 0 a view of sol with the whole grid's system and the potential gathered into
 * it (the other ranks send their parts; their view stays empty); with one rank, an empty view
 * (sol itself holds the whole grid). Collective. Free with vp_solve_whole_view_free. */
vp_status vp_solve_whole_view(const vp_solution *sol, vp_solution *view);
void vp_solve_whole_view_free(vp_solution *view);

/* x summed over the ranks, in place. */
void vp_petsc_sum(double *x, size_t n);
/* Rank 0's value of *x on every rank. */
void vp_petsc_bcast_long(long *x);

/* The fields VP_OUT_* `fields` of the field box (grid fg, whose cell (0,0,0) is domain cell lo)
 * into the HDF5 file path with PETSc's HDF5 viewer, each rank writing its part of a DMDA over
 * the box: datasets /phi, /magE (nz, ny, nx) and /E, /J (nz, ny, nx, 3), float32, NaN outside
 * the solve, with attributes units; the root group has the grid (dims, origin_mm, spacing_mm,
 * the voxel-to-RAS-mm affine). */
vp_status vp_petsc_write_fields_h5(const vp_solution *sol, const vp_grid *fg, const int lo[3], unsigned fields,
                                   const char *path);

/* One row of the chosen fields (solve_output.c, the code of every field writer): cells
 * i0 .. i0 + n - 1 of domain row (j, k) into out[f] (phi, E, J, magE: 1, 3, 3, 1 floats per
 * cell; NULL: not wanted); J, E: scratch of 3 n floats each. */
void vp_solve_fields_row(const vp_solution *sol, const vp_field_rows *fr, int j, int k, int i0, int n, float *const out[4],
                         float *J, float *E);

/* Test hook (tests/fd_solver/test_solve_petsc.py): with VP_TEST_KILL_RANK=R:IT in the
 * environment, rank R raises SIGKILL at Krylov iteration IT of its first solve. Not an option
 * users see. */
vp_status vp_petsc_test_hook(void *ksp);

#ifdef __cplusplus
}
#endif
#endif
