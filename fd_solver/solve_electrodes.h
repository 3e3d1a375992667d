/* The electrodes' boundary terms and read-outs, shared by the native solve and the PETSc
 * backend's sub-boxes (fd_solver/solve_run.c): the Dirichlet or current faces of each pad, the
 * current a voltage electrode drives and the potential of a current electrode. Internal to
 * fd_solver. */
#ifndef VP_SOLVE_ELECTRODES_H
#define VP_SOLVE_ELECTRODES_H

#include "vp_fd_system.h"
#include "vp_solve.h"

/* Conductance (S) of electrode e's outer face i for conductivities sigma_of_id: its outer half
 * cell, between its cell's centre and the electrode: 2 sigma A / h of the cell's tissue
 * (outer_id), or, where the geometry gave the face pieces (outer_half: the body's true surface
 * nearer or farther than the face, another tissue between), A/h / sum_p len_p / sigma_p. */
double vp_electrode_outer_g(const vp_solution *sol, const float *sigma_of_id, int e, size_t i);
/* The tissues of that half cell (at most VP_GEOM_MAX_PIECES) and each one's share of its
 * resistance (summing to 1; its power splits so); returns their count. */
int vp_electrode_outer_shares(const vp_solution *sol, const float *sigma_of_id, int e, size_t i, uint16_t *tissue,
                              double *share);
/* Electrode e's outer_half from geometry geo where its outer faces are its contact faces (no
 * pad cells; a pad's faces keep the saline's half cell): d is a domain whose cell 0 is the whole
 * domain's cell `at` (the whole domain: at = 0), its off giving geo's voxel of each of its
 * cells. */
vp_status vp_electrode_outer_geometry(vp_solution *sol, int e, const vp_domain *d, const int at[3],
                                      const vp_geometry *geo);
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
/* The pieces of pad p's cells joined through faces (a pad one cell thick on a staircase skin
 * falls apart into pieces that touch only along edges): piece[i] of 0 .. m-1 for pad cell i,
 * contact_piece[i] the piece over contact face i (m where no pad cell is); returns m, or -1 when
 * out of memory. */
int vp_electrode_pad_pieces(const vp_grid *g, const vp_pad *p, int32_t *piece, int32_t *contact_piece);

#endif
