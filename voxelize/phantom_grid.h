/* Grid set-up shared by the built-in phantoms: isotropic voxels with centres at (k + 1/2) res,
 * covering a box, refused when the voxel size is not positive or the volume would not fit in
 * memory. */
#ifndef VP_PHANTOM_GRID_H
#define VP_PHANTOM_GRID_H

#include "vp_labels.h"

/* The grid covering [lo, hi] mm, refused when a volume held whole at dense_bytes_per_voxel
 * would not fit in memory, or, with dense_bytes_per_voxel = 0 (a volume made slab by slab),
 * when a slab of 64 of its slices would not. */
vp_status ph_grid_of(const char *what, const double lo[3], const double hi[3], double res_mm, double dense_bytes_per_voxel,
                     vp_grid *out);

/* The machine's physical memory in bytes (0 when unknown). */
double ph_physical_memory_bytes(void);

/* Allocates out (initialised here) on the grid covering [lo, hi] mm; `what` names the phantom in
 * error messages. */
vp_status ph_grid_alloc(const char *what, const double lo[3], const double hi[3], double res_mm, int with_regions,
                        vp_labels *out);

#endif
