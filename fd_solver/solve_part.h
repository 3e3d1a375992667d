/* The solve's label volume read box by box (the PETSc backend on several ranks with
 * vp_solve_config.source, fd_solver/solve_part.c): rank 0, which holds the whole volume, places
 * the domain and the pads and finds the box of conducting cells and its planes (the DMDA's
 * split); every rank receives those and reads only the box of the domain its sub-box system
 * needs. Internal to fd_solver. */
#ifndef VP_SOLVE_PART_H
#define VP_SOLVE_PART_H

#include "vp_solve.h"

/* Every cell of dom (the domain, or a box of it) takes the tissue at its centre from geo: dom's
 * cell c is geo's cell c + dom->off (a box read's geometry starts at the box). */
void vp_solve_geometry_tissues(const vp_geometry *geo, vp_domain *dom);

/* 1 when c reads by box here: a source, the PETSc backend, several ranks. */
int vp_solve_part_wanted(const vp_solve_config *c);
/* After rank 0 placed the domain and the pads on the whole volume v (st: how that went):
 * every rank learns st, and the domain's grid, the pads and the conducting box from rank 0;
 * afterwards no rank holds the domain's labels (dom.labels NULL) until vp_solve_part_whole.
 * use_geo: the faces come from the volume's geometry. Collective. */
vp_status vp_solve_part_share(vp_solution *sol, const vp_labels *v, const vp_solve_config *c, int margin, int use_geo,
                              vp_status st);
/* The domain's cells lo .. lo + n - 1 (clipped to the grid) as a domain of their own (*dom, its
 * cell 0 at domain cell plo, pads painted, the geometry's tissues applied; *geo its geometry or
 * NULL): read from the source (from the whole volume on rank 0) unless the box held already
 * covers them. */
vp_status vp_solve_part_box(vp_solution *sol, const int lo[3], const int n[3], const vp_domain **dom,
                            const vp_geometry **geo, int plo[3]);
/* Frees the box held (its sub-box system is built: the system keeps what it needs). */
void vp_solve_part_drop(vp_solution *sol);
/* The box of conducting cells and its planes (vp_solve_conducting_box) as rank 0 found them. */
void vp_solve_part_conducting(const vp_solution *sol, int lo[3], int hi[3], size_t *planes[3]);
/* After the solves: rank 0 logs every rank's read (-v), then every rank builds the whole
 * domain again (rank 0 from its volume, the others from a whole read) for the code that still
 * reads the whole grid after the solves (the fields and metrics). Collective. */
vp_status vp_solve_part_whole(vp_solution *sol);
void vp_solve_part_free(struct vp_solve_part *p);

#endif
