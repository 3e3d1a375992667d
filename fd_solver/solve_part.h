/* The solve's label volume read box by box (the PETSc backend on several ranks with
 * vp_solve_config.source, fd_solver/solve_part.c): no rank reads the whole volume. Rank 0 places
 * the domain and the pads from a streamed pass over the file and boxes of it, the ranks count
 * the box of conducting cells and its planes (the DMDA's split) on slabs of it
 * (solve_part_place.c); every rank then reads only the box of the domain its sub-box system and,
 * after the solves, its output system need, which it keeps for the field and metric code
 * (vp_solve_domain_view). Internal to fd_solver. */
#ifndef VP_SOLVE_PART_H
#define VP_SOLVE_PART_H

#include "vp_solve.h"

/* Every cell of dom (the domain, or a box of it) takes the tissue at its centre from geo: dom's
 * cell c is geo's cell c + dom->off (a box read's geometry starts at the box). */
void vp_solve_geometry_tissues(const vp_geometry *geo, vp_domain *dom);

/* 1 when c reads by box here: a source, the PETSc backend, several ranks. */
int vp_solve_part_wanted(const vp_solve_config *c);
/* solve_part_place.c: the domain, the positions and the pads placed without the whole volume (v:
 * the volume's tables and grid spacing, as a box read gives them; every rank): rank 0 takes the
 * body's box and a body mask from the source's streamed pass (c->source->scan), resolves the
 * positions on the mask and builds each pad on a box of the file around it (vp_pad_window);
 * every rank learns the domain's grid and the pads (vp_solve_part_share); then the ranks count
 * the conducting cells of every plane from slabs of the domain read by box, summed over the
 * ranks (the DMDA's split). No rank holds the domain's labels (dom.labels NULL) afterwards: each
 * reads boxes of it from the source. Collective. */
vp_status vp_solve_part_place(vp_solution *sol, const vp_labels *v, const vp_solve_config *c);
/* The box read's state (sol->part), made or updated: the volume's grid vdims, the domain's
 * margin, whether the faces take the geometry (use_geo) and the volume has regions. */
vp_status vp_solve_part_open(vp_solution *sol, const vp_solve_config *c, const int vdims[3], int margin, int use_geo,
                             int has_regions);
/* After rank 0 placed the domain and the pads (st: how that went; its sol->part opened): every
 * rank learns st, the domain's grid, the box read's state and the pads from rank 0. Collective. */
vp_status vp_solve_part_share(vp_solution *sol, const vp_solve_config *c, vp_status st);
/* The conducting box lo .. hi and its planes (taken: hi[a] - lo[a] + 1 entries each). */
void vp_solve_part_set_conducting(vp_solution *sol, const int lo[3], const int hi[3], size_t *planes[3]);
/* Drops the box held (the next vp_solve_part_box reads). */
void vp_solve_part_drop(vp_solution *sol);
/* After the placement (collective): its reads kept apart from the solves' and logged by rank 0
 * for every rank (-v), and the box dropped. */
void vp_solve_part_placed(vp_solution *sol);
/* The domain's cells lo .. lo + n - 1 (clipped to the grid) as a domain of their own (*dom, its
 * cell 0 at domain cell plo, pads painted, the geometry's tissues applied; *geo its geometry or
 * NULL): read from the source unless the box held already
 * covers them. Once the DMDA is known a read also covers the rank's output box
 * (vp_solve_output_box) and is held until vp_solve_part_keep: one read serves the sub-box system
 * of the solves and the output system after them. */
vp_status vp_solve_part_box(vp_solution *sol, const int lo[3], const int n[3], const vp_domain **dom,
                            const vp_geometry **geo, int plo[3]);
/* The box of conducting cells and its planes (vp_solve_conducting_box) as rank 0 found them. */
void vp_solve_part_conducting(const vp_solution *sol, int lo[3], int hi[3], size_t *planes[3]);
/* After the solves, before the output box (collective): rank 0 logs every rank's read (-v). */
void vp_solve_part_log_reads(const vp_solution *sol);
/* The box last taken by vp_solve_part_box (the output system's: the rank's own box and its
 * halo) becomes the box the field and metric code reads after the solves
 * (vp_solve_domain_view); rank 0 logs every rank's (-v). Collective. */
void vp_solve_part_keep(vp_solution *sol);
/* The domain as the field and metric code reads it after the solves: the whole domain (*lo 0),
 * or with the labels read by box this rank's box of it (its cell 0 at domain cell lo; no labels
 * where the rank owns no cell), with the geometry its faces are composed from (*geo; NULL: the
 * faces come from the labels). */
const vp_domain *vp_solve_domain_view(const vp_solution *sol, const vp_geometry **geo, int lo[3]);
/* Rank 0, labels read by box: the whole domain built again from the whole file, read again
 * (labels, regions, the geometry's tissues, the pads; *geo the file's geometry or NULL), for the
 * whole view of the files it writes from whole fields (NIfTI, .vdb, figures); freed by
 * vp_solve_part_whole_free. */
vp_status vp_solve_part_whole_domain(const vp_solution *sol, const vp_domain **dom, const vp_geometry **geo);
void vp_solve_part_whole_free(struct vp_solve_part *p);
/* Labels read by box, after the solves: the lowest plane k0 .. k1 of the domain holding a cell
 * whose label is marked in is (65536 entries), over every rank's own box: -1 none; -2 before the
 * solves (no rank holds a box: nothing asked of the others). Collective after the solves. */
int vp_solve_part_lowest(const vp_solution *sol, const uint8_t *is, int k0, int k1);
void vp_solve_part_free(struct vp_solve_part *p);

#endif
