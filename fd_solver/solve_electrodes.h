/* The electrodes' boundary terms and read-outs, shared by the native solve and the PETSc
 * backend's sub-boxes (fd_solver/solve_run.c): the Dirichlet or current faces of each pad, the
 * current a voltage electrode drives and the potential of a current electrode. Internal to
 * fd_solver. */
#ifndef VP_SOLVE_ELECTRODES_H
#define VP_SOLVE_ELECTRODES_H

#include "vp_fd_system.h"
#include "vp_solve.h"

/* Conductance (S) of the half cell between a cell centre (tissue id) and its face along the
 * face's axis. */
double vp_electrode_half_cell_g(const vp_grid *g, const float *sigma_of_id, uint16_t id, const vp_bc_face *f);
/* Area (m^2) of pad p's outer faces. */
double vp_electrode_face_area(const vp_grid *g, const vp_pad *p);
/* Boundary terms of every electrode (val[e]: volts or amps) on the system of the box lo .. lo +
 * n - 1 for its cells own_lo .. own_hi - 1; vp_electrode_apply_bcs: the whole grid, after
 * clearing the old ones. */
vp_status vp_electrode_apply_bcs_box(const vp_solution *sol, vp_fd_system *sys, const float *sigma_of_id, const double *val,
                                     const int lo[3], const int n[3], const int own_lo[3], const int own_hi[3]);
vp_status vp_electrode_apply_bcs(const vp_solution *sol, vp_fd_system *sys, const float *sigma_of_id, const double *val);
/* The potential at electrode e's outer face cells (po[i] for face i) from phi (storage order of
 * sol->sys) or, phi NULL, from PETSc solution slot `slot`; vp_electrode_outer_alloc: room for
 * any electrode's. */
vp_status vp_electrode_outer_phi(const vp_solution *sol, int e, const double *phi, int slot, double *po);
vp_status vp_electrode_outer_alloc(const vp_solution *sol, double **po);
/* Current (A) into the body from voltage electrode e at volts; po from vp_electrode_outer_phi. */
double vp_electrode_current(const vp_solution *sol, const float *sigma_of_id, int e, double volts, const double *po);
/* Potential (V) of current electrode e (po from vp_electrode_outer_phi). */
double vp_electrode_mean_phi(const vp_solution *sol, const float *sigma_of_id, int e, const double *po);

#endif
