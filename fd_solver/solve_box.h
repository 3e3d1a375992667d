/* For the PETSc backend's decomposition (fd_solver/solve_run.c, vp_petsc_box): the box of the
 * domain's conducting cells, which the whole grid's system stores, and how its cells spread over
 * it. Internal to fd_solver. */
#ifndef VP_SOLVE_BOX_H
#define VP_SOLVE_BOX_H

#include <stddef.h>
#include <stdint.h>

#include "vp_solve.h"

/* lo .. hi (inclusive): the box of cells with sigma_of_id[label] > 0; with planes (may be NULL),
 * also the conducting cells of every plane of that box along each axis (planes[a]: hi[a] - lo[a]
 * + 1 entries, malloc'd; all NULL without memory). */
void vp_solve_conducting_box(const vp_solution *sol, const float *sigma_of_id, int lo[3], int hi[3], size_t *planes[3]);
/* s, the system of the grid's cells lo .. lo + n - 1, re-addressed to the whole grid of dims
 * cells: its cells, spans and storage unchanged, but every query (vp_fd_system_index,
 * vp_fd_system_row_span, vp_fd_system_box, ...) takes and gives grid coordinates, and cells
 * outside the box are not stored. The field and metric code then reads a rank's box system as
 * it reads the whole grid's (the output side of the PETSc backend). No solve on it afterwards. */
void vp_solve_box_regrid(vp_fd_system *s, const int lo[3], const int dims[3]);
/* solve_run.c's assembly (the native system of the domain cells lo .. lo + n - 1, NULL for a
 * sub-box without a conducting cell) and the electrode faces' storage indices in sol->sys (0
 * where not stored or without a system), for solve_petsc_out.c; with the labels read by box
 * (no whole domain), the system of the rank's box taken by vp_solve_part_box, which stays held. */
vp_status vp_solve_system_box(vp_solution *sol, const int lo[3], const int n[3], vp_fd_system **sys);
vp_status vp_solve_index_electrodes(vp_solution *sol);
/* After the PETSc solves (solve_petsc_out.c): the native connectivity check on the components
 * of the last solve joined over the ranks; each rank's system of its own box (vp_petsc_own_box)
 * and a halo of VP_SV_MAXW + 3 cells, in grid coordinates (NULL when none of those cells
 * conducts), into sol->sys, with its potential from slot VP_PETSC_KEPT into sol->phi. Collective. */
vp_status vp_solve_petsc_connectivity(const vp_solution *sol);
/* This rank's own box (vp_petsc_own_box: lo .. hi - 1) and the box of the grid its output system
 * spans, that box widened by the output halo and clipped to the grid (wlo .. wlo + wn - 1); *empty
 * 1 where the rank owns no cell. Known once the DMDA is (the first solve's sub-box system). */
vp_status vp_solve_output_box(const vp_solution *sol, int lo[3], int hi[3], int wlo[3], int wn[3], int *empty);
vp_status vp_solve_petsc_box_output(vp_solution *sol);
/* solve_run.c: every electrode's position on v (sol->el[e].position_mm) and the domain's margin,
 * the cells the thickest pad needs beyond the body. */
vp_status vp_solve_positions(const vp_labels *v, const vp_solve_config *c, vp_solution *sol, int *margin);
/* A key of the conductivity table and face scheme: the same key, the same sub-box systems. */
uint64_t vp_solve_sigma_key(const float *sigma_of_id, vp_face_scheme scheme);

#endif
