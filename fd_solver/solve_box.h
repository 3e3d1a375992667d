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
/* A key of the conductivity table and face scheme: the same key, the same sub-box systems. */
uint64_t vp_solve_sigma_key(const float *sigma_of_id, vp_face_scheme scheme);

#endif
