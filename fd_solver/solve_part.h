/* The solve's label volume read box by box (the PETSc backend on several ranks with
 * vp_solve_config.source, fd_solver/solve_part.c): rank 0, which reads the whole volume, places
 * the domain and the pads and finds the box of conducting cells and its planes (the DMDA's
 * split), then frees both; every rank, rank 0 included, receives those and reads only the box of
 * the domain its sub-box system and, after the solves, its output system need, which it keeps
 * for the field and metric code (vp_solve_domain_view). Internal to fd_solver. */
#ifndef VP_SOLVE_PART_H
#define VP_SOLVE_PART_H

#include "vp_solve.h"

/* Every cell of dom (the domain, or a box of it) takes the tissue at its centre from geo: dom's
 * cell c is geo's cell c + dom->off (a box read's geometry starts at the box). */
void vp_solve_geometry_tissues(const vp_geometry *geo, vp_domain *dom);

/* 1 when c reads by box here: a source, the PETSc backend, several ranks. */
int vp_solve_part_wanted(const vp_solve_config *c);
/* After rank 0 placed the domain and the pads on the whole volume v (st: how that went; v's
 * grid only is read here): every rank learns st, and the domain's grid, the pads and the
 * conducting box from rank 0; afterwards no rank holds the domain's labels (dom.labels NULL):
 * each holds boxes of it only, read from the source.
 * use_geo: the faces come from the volume's geometry. Collective. */
vp_status vp_solve_part_share(vp_solution *sol, const vp_labels *v, const vp_solve_config *c, int margin, int use_geo,
                              vp_status st);
/* The domain's cells lo .. lo + n - 1 (clipped to the grid) as a domain of their own (*dom, its
 * cell 0 at domain cell plo, pads painted, the geometry's tissues applied; *geo its geometry or
 * NULL): read from the source (from the whole volume on rank 0) unless the box held already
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
