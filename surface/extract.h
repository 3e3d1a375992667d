/* Internal to surface/ (not installed): the multi-material extraction of a box of cubes in a chosen
 * number of z-slabs, so that tests can compare the parallel path with the single-slab one. */
#ifndef VP_SURFACE_EXTRACT_H
#define VP_SURFACE_EXTRACT_H

#include "vp_surface.h"

/* Interfaces of the cubes with lowest corner in lo..hi (voxel indices, inclusive, -1 allowed; voxels
 * outside the grid count as id 0), the cubes cut into nslab slabs of whole z-layers that are
 * extracted in parallel (OpenMP) and merged (nslab <= 0: a count chosen from the threads). The
 * result is the same for every nslab, to the bit: nodes in first-reference order of the serial
 * z-outermost sweep, faces in sweep order. out is initialised here. */
vp_status vp_mmesh_extract_box(const uint16_t *ids, const vp_grid *g, const int lo[3], const int hi[3], int nslab,
                               vp_mmesh *out);

#endif
