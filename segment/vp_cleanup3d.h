/* 3D clean-up of a label volume: removal of 6-connected components smaller than a voxel count
 * and keep-largest-component for chosen tissues; removed voxels are filled from their
 * neighbours (layer by layer, each taking the most common decided 6-neighbour). */
#ifndef VP_CLEANUP3D_H
#define VP_CLEANUP3D_H

#include "vp_api.h"

#include "vp_labels.h"
#include "vp_seg2d.h"

#ifdef __cplusplus
extern "C" {
#endif

/* min_voxels applies to every tissue (id 0 included, so enclosed pockets of outside close);
 * keep_largest lists tissues of which only the largest component stays. */
VP_API vp_status vp_seg_cleanup3d(vp_labels *v, long min_voxels, const uint16_t *keep_largest, int n_keep);

#ifdef __cplusplus
}
#endif
#endif
