/* For the PETSc backend's decomposition (fd_solver/solve_run.c, vp_petsc_box): the box of the
 * domain's conducting cells, which the whole grid's system stores, and how its cells spread over
 * it. Internal to fd_solver. */
#ifndef VP_SOLVE_BOX_H
#define VP_SOLVE_BOX_H

#include <stddef.h>
#include <stdint.h>

#include "vp_petsc.h"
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
/* solve_run.c's assembly: the native system of the cells lo .. lo + n - 1 of dom (geo: its
 * geometry or NULL; cache: geo's face cache or NULL; linked, nlinked: the keys of the faces round
 * the edge links in dom's cells, vp_face_geom.linked; layers, nlayers: dom's layer candidates,
 * vp_face_geom.layers), NULL for a sub-box without a conducting
 * cell; and the electrode faces' storage indices in sol->sys (0 where not stored or without a
 * system), for solve_petsc_out.c. */
vp_status vp_solve_build_system_box(const vp_domain *dom, const vp_geometry *geo, const struct vp_face_cache *cache,
                                    const uint64_t *linked, size_t nlinked, const struct vp_face_layer *layers,
                                    size_t nlayers, const float *sigma_of_id, vp_face_scheme scheme, const int lo[3],
                                    const int n[3], vp_fd_system **sys);
vp_status vp_solve_index_electrodes(vp_solution *sol);
/* solve_links.c: the native solve's edge links: those of the whole domain into sol->links, from
 * its geometry (values still held), with the keys of the faces round them for its face cache
 * (*keys malloc'd: vp_face_links_faces); and on sys, a system of the whole domain, with the
 * conductances of sigma (nothing without sol->links). */
vp_status vp_solve_domain_links(vp_solution *sol, uint64_t **keys, size_t *nkeys);
vp_status vp_solve_set_links(const vp_solution *sol, vp_fd_system *sys, const float *sigma);
/* The domain and geometry that hold the domain cells lo .. lo + n - 1 (the whole
 * domain, or with the labels read by box this rank's box of it: vp_solve_part_box), those cells
 * at *dom's cells q .. q + n - 1. */
vp_status vp_solve_cells_domain(vp_solution *sol, const int lo[3], const int n[3], const vp_domain **dom,
                                const vp_geometry **geo, int q[3]);
/* The system of the domain cells lo .. lo + n - 1 for conductivities sigma (NULL for a sub-box
 * without a conducting cell; with the labels read by box, from the rank's box taken by
 * vp_solve_part_box, which stays held) and its edge links, in box cell indices, not yet on it
 * (none without sub-voxel faces from a geometry, as natively); the faces round the links keep
 * no deficit, as the native face cache's. With link_faces, their keys (in the cells of the
 * domain that holds the box, vp_solve_cells_domain's: malloc'd, NULL when none) into it. */
vp_status vp_solve_system_box(vp_solution *sol, const float *sigma, vp_face_scheme scheme, const int lo[3], const int n[3],
                              vp_fd_system **sys, struct vp_face_links *links, uint64_t **link_faces, size_t *n_link_faces);
/* Of the links l of sys, the system vp_solve_system_box made of lo .. lo + n - 1 (not yet
 * regridded; NULL: none on this rank), those with a cell in own_lo .. own_hi - 1 set on it with
 * the whole grid's conductances for sigma (the unit of their largest over the ranks: collective,
 * every rank calls it); l is consumed; with kept, the list in the domain's grid indices into
 * *kept (malloc'd: the power pass's and the fields' sol->links). */
vp_status vp_solve_set_box_links(vp_solution *sol, const float *sigma, vp_fd_system *sys, struct vp_face_links *l,
                                 const int lo[3], const int n[3], const int own_lo[3], const int own_hi[3],
                                 struct vp_face_links **kept);
/* The PETSc backend's callbacks for the solves: each rank's sub-box system, its links (held in
 * *held between the two calls; the caller frees it after the solve) and its own cells' boundary
 * conditions val. */
typedef struct {
    vp_solution *sol; /* not const: a box read keeps its box in sol->part */
    const float *sigma_of_id;
    vp_face_scheme scheme;
    const double *val;
    struct vp_face_links *held;
} vp_solve_box_ctx;
/* box's callbacks, context and grid (its box, planes and key left 0). */
void vp_solve_petsc_box_init(vp_petsc_box *box, const vp_solve_box_ctx *ctx);
/* The links of sol->sys, an output system (no solve on it), as the solve had them: on between two
 * cells of the solve (sol->phi finite) without a voltage electrode's Dirichlet term (its outer
 * cells; sol's electrodes indexed in sol->sys). */
vp_status vp_solve_links_solved(vp_solution *sol);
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
