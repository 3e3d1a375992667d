/* Resampling a label volume to another voxel size without ever blending ids: coarsening takes
 * the majority id of the fine voxels whose centres fall in each coarse voxel (ties go to the
 * tissue of higher priority, then the lower id), refining takes the nearest voxel. Regions are
 * resampled the same way; the tissue and region tables, landmarks and provenance are carried.
 * The sub-voxel geometry is dropped: vp_labels_resample_geometry carries it instead. */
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

/* The same grid, for a volume with a sub-voxel geometry (in->geometry; an error without one),
 * resampled through it: the geometry on the new grid (vp_geometry_resample: every field
 * interpolated trilinearly at the new centres), the labels its rules' tissues at the new centres
 * with its shells closed (vp_geom_shell), each region voxel the majority region of the old voxels
 * of its tissue in its box (the box widened by one old voxel where none is there; 0 when none is
 * either). Refused when the level sets twice (held, and copied while a .vdb is written) and the
 * labels would need more than 0.8 of the machine's memory. */
VP_API vp_status vp_labels_resample_geometry(const vp_labels *in, const double spacing_mm[3], vp_labels *out);

/* Either of the above (by_geometry: the second) onto a given grid of the same space instead of
 * the centred one (a test that compares with a volume made on that grid). */
VP_API vp_status vp_labels_resample_onto(const vp_labels *in, const vp_grid *grid, int by_geometry, vp_labels *out);

#ifdef __cplusplus
}
#endif
#endif
