/* Closed triangle meshes to a label grid: the inside of each mesh by exact scanline ray parity
 * along x (a symbolic perturbation settles rays through nodes and edges, so every voxel centre
 * is classified consistently), overlaps resolved by tissue priority and, at equal priority, by
 * the smaller enclosed volume (nested surfaces: the inner one wins). */
#ifndef VP_VOXELIZE_H
#define VP_VOXELIZE_H

#include "vp_api.h"

#include "vp_geometry.h"
#include "vp_grid.h"
#include "vp_mesh.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    const vp_mesh *mesh; /* closed (no boundary or non-manifold edges) */
    uint16_t id;         /* tissue id written inside */
    int priority;        /* higher wins where meshes overlap */
    const char *what;    /* file name for error messages */
    const char *name;    /* name of its level set (the tissue's), or NULL: "mesh" */
} vp_vox_input;

/* Inside mask (1 = voxel centre inside) of one closed mesh over grid g; rejects a mesh with
 * holes or non-manifold edges with an error naming `what`. */
VP_API vp_status vp_mesh_inside_mask(const vp_mesh *m, const vp_grid *g, uint8_t *mask, const char *what);

/* Labels (vp_grid_count(g) ids, zero outside every mesh) from n meshes. */
VP_API vp_status vp_voxelize_meshes(const vp_vox_input *in, int n, const vp_grid *g, uint16_t *labels);

/* The same, and with geo a new geometry on g (*geo, NULL on failure): one narrow-band signed
 * distance per mesh (mm, negative inside, |value| clamped at the band, 2 voxels) whose sign is
 * the mesh's ray parity at every voxel centre, and one rule per mesh, "its tissue where its
 * field < 0", in the reverse of the painting order, so that the geometry's tissue at every centre
 * is the label there. At most VP_GEOM_MAX_FIELDS meshes. */
VP_API vp_status vp_voxelize_meshes_geometry(const vp_vox_input *in, int n, const vp_grid *g, uint16_t *labels,
                                             vp_geometry **geo);

/* Adds to geo (whose band_mm is the clamp) the field `name` of mesh m: the exact distance to its
 * triangles within the band, sign negative where inside[] (its parity mask on g) is set, +-band
 * beyond; *index receives the field's number. */
VP_API vp_status vp_mesh_sdf_field(const vp_mesh *m, const vp_grid *g, const uint8_t *inside, vp_geometry *geo,
                                   const char *name, int *index);

/* A grid of res_mm voxels covering the meshes with one voxel of margin, voxel centres at
 * (k + 1/2) res_mm like the built-in phantoms. */
VP_API vp_status vp_voxelize_grid_for(const vp_mesh *const *meshes, int n, double res_mm, vp_grid *g);

/* Number of boundary and non-manifold edges of m (0 and 0 for a closed surface). */
VP_API vp_status vp_mesh_open_edges(const vp_mesh *m, int64_t *boundary, int64_t *nonmanifold);

#ifdef __cplusplus
}
#endif
#endif
