/* Resampling a label volume to another voxel size without ever blending ids: coarsening takes
 * the majority id of the fine voxels whose centres fall in each coarse voxel (ties go to the
 * tissue of higher priority, then the lower id), refining takes the nearest voxel. Regions are
 * resampled the same way; the tissue and region tables, landmarks and provenance are carried. */
#ifndef VP_RESAMPLE_H
#define VP_RESAMPLE_H

#include "vp_api.h"

#include "vp_labels.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Resamples `in` to isotropic voxels of res_mm. The new grid covers the same box as the old one
 * (its number of voxels per axis is the rounded ratio of extent to res_mm, at least 1) and is
 * centred on it. `out` is initialised here; free it with vp_labels_free. */
VP_API vp_status vp_labels_resample(const vp_labels *in, double res_mm, vp_labels *out);

/* The same with a spacing triple (x, y, z in mm). */
VP_API vp_status vp_labels_resample_spacing(const vp_labels *in, const double spacing_mm[3], vp_labels *out);

#ifdef __cplusplus
}
#endif
#endif
