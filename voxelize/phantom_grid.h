/* Grid set-up shared by the built-in phantoms: isotropic voxels with centres at (k + 1/2) res,
 * covering a box, refused when the voxel size is not positive or the volume would not fit in
 * memory. */
#ifndef VP_PHANTOM_GRID_H
#define VP_PHANTOM_GRID_H

#include "vp_labels.h"

/* Allocates out (initialised here) on the grid covering [lo, hi] mm; `what` names the phantom in
 * error messages. */
vp_status ph_grid_alloc(const char *what, const double lo[3], const double hi[3], double res_mm, int with_regions,
                        vp_labels *out);

#endif
