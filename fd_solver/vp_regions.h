/* Regions of a label volume for the region metrics (Eq. 5.1 averages and the rest): a user's
 * region map (an atlas registered to the subject, on the same or another grid) resampled onto
 * the volume by nearest neighbour, and, for volumes without one, the default regions grey
 * matter, white matter and the whole brain from the tissue classes. See docs/positions.md,
 * "Regions". */
#ifndef VP_REGIONS_H
#define VP_REGIONS_H

#include "vp_error.h"
#include "vp_labels.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What a tissue is, from its name as the common conventions write it (grey_matter, Gray-Matter,
 * GM, "grey matter", cortex, white_matter, WM, CSF, ventricles, cerebellum, brainstem, ...;
 * case, spaces, '-' and '_' ignored). */
typedef enum {
    VP_CLASS_OTHER = 0,
    VP_CLASS_GM,
    VP_CLASS_WM,
    VP_CLASS_CSF,
    VP_CLASS_BRAIN_OTHER /* other brain tissue: cerebellum, brainstem, deep grey nuclei, glia, "brain" */
} vp_tissue_class;

vp_tissue_class vp_tissue_class_of(const char *name);
/* The first row of table t whose name has class c; NULL when none. */
const vp_tissue *vp_tissue_find_class(const vp_tissue_table *t, vp_tissue_class c);

/* The default regions of a volume without a regions layer, in this order. */
#define VP_DEFAULT_REGIONS 3
extern const char *const vp_default_region_names[VP_DEFAULT_REGIONS]; /* grey_matter, white_matter, brain */
/* 1 when tissue `name` belongs to default region r (0 grey matter, 1 white matter, 2 the whole
 * brain: grey, white and other brain tissue, without CSF). */
int vp_default_region_has(int r, const char *name);

/* Reads a region table: rows "id name [r g b ...]" separated by tabs or commas, a FreeSurfer
 * colour LUT (whitespace-separated "id name r g b a"), an ITK-SNAP label description file
 * ("IDX R G B A VIS MSH \"LABEL\"") or voxphantom's tissue TSV; '#' comments and a header row
 * allowed; id 0 ignored. Replaces *t. */
vp_status vp_region_table_read(const char *path, vp_tissue_table *t);

/* Puts the region map in regions_path (any label format vp_labels_read reads, on any grid with
 * the same orientation as v's file labels_path) onto v's grid by nearest neighbour, as v's regions
 * layer and table (replacing any). The table comes from table_path, else from the file (or its
 * sidecars; generic names otherwise). Refused, naming the file: voxel axes rotated against those
 * of labels_path (another orientation), region ids missing from the table, a map that does not
 * overlap v, one whose regions fall outside v's body for more than 10% of their voxels, or (when
 * v has brain tissues) on the brain or CSF for less than half of them: a brain atlas turned or
 * flipped against the head. */
vp_status vp_regions_apply(vp_labels *v, const char *labels_path, const char *regions_path, const char *table_path);

#ifdef __cplusplus
}
#endif
#endif
