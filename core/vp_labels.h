/* The label volume: dense uint16 tissue ids over a grid, an optional second uint16 layer of atlas
 * regions (lobes, cortices), the tissue and region tables, named landmarks in RAS mm and a
 * provenance string. Id 0 in `labels` is outside the body; 0 in `regions` is "no region". */
#ifndef VP_LABELS_H
#define VP_LABELS_H

#include "vp_api.h"

#include <stdint.h>

#include "vp_error.h"
#include "vp_geometry.h"
#include "vp_grid.h"
#include "vp_tissue.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    char name[VP_NAME_MAX];
    double xyz_mm[3];
} vp_landmark;

typedef struct {
    vp_grid grid;
    uint16_t *labels;          /* vp_grid_count(&grid) ids, x fastest */
    uint16_t *regions;         /* NULL or vp_grid_count(&grid) region ids */
    vp_tissue_table tissues;
    vp_tissue_table regions_table; /* names and colours of region ids */
    vp_landmark *landmarks;
    int n_landmarks;
    char *provenance;          /* free text (who made it, from what); may be NULL */
    vp_geometry *geometry;     /* sub-voxel geometry on the same grid (level sets and rules), or NULL */
    const struct vp_body_mask *body; /* where labels is NULL: which cells are body (io/vp_labels_scan.h),
                                  for the scalp arcs of the positions; not owned, NULL elsewhere */
} vp_labels;

/* Refuses volumes that would not fit in memory (more than VP_LABELS_MAX_VOXELS, or fewer when
 * the environment sets VP_MAX_VOXELS: shared machines, the fuzz targets of tests/fuzz). */
#define VP_LABELS_MAX_VOXELS ((size_t)2000000000u)

VP_API void vp_labels_init(vp_labels *v);
/* Allocates zeroed labels (and regions when with_regions) for grid g. */
VP_API vp_status vp_labels_alloc(vp_labels *v, const vp_grid *g, int with_regions);
/* vp_labels_alloc with the arrays left unset, for a reader that writes every voxel itself (a
 * 1 mm volume's zeroing is a serial pass that pays every page's first touch; the reader's own
 * threaded copy pays it instead, in parallel). */
VP_API vp_status vp_labels_alloc_unset(vp_labels *v, const vp_grid *g, int with_regions);
VP_API void vp_labels_free(vp_labels *v);
/* Frees the voxel arrays (labels and regions, left NULL); the grid, the tables, the landmarks
 * and the geometry stay (a caller that has copied what it needs of the voxels). */
VP_API void vp_labels_free_voxels(vp_labels *v);
/* Takes ownership of g (a finished geometry on v's grid), replacing any earlier one; NULL
 * removes it. */
VP_API void vp_labels_set_geometry(vp_labels *v, vp_geometry *g);
/* Deep copy. */
VP_API vp_status vp_labels_copy(vp_labels *dst, const vp_labels *src);
/* Adds or replaces a landmark. */
VP_API vp_status vp_labels_set_landmark(vp_labels *v, const char *name, const double xyz_mm[3]);
VP_API const vp_landmark *vp_labels_find_landmark(const vp_labels *v, const char *name);
/* Replaces the provenance text. */
VP_API vp_status vp_labels_set_provenance(vp_labels *v, const char *text);
/* Fails naming `what` (usually a file) when a label id is not in the tissue table. */
VP_API vp_status vp_labels_check_ids(const vp_labels *v, const char *what);
/* Voxel count per id: counts[id] for id in 0..65535 (caller gives 65536 entries). */
VP_API void vp_labels_histogram(const uint16_t *ids, size_t n, uint64_t *counts);

#ifdef __cplusplus
}
#endif
#endif
