/* Narrow-band sampling of the phantoms' continuous fields into a vp_geometry (core/vp_geometry.h):
 * each 8^3 block is either far from every level of its field (one constant, the value at the
 * block's centre) or sampled at every voxel centre. */
#ifndef VP_PHANTOM_FIELDS_H
#define VP_PHANTOM_FIELDS_H

#include "vp_geometry.h"
#include "vp_grid.h"

/* Value of a field (mm, negative inside) at RAS point p (mm). */
typedef double (*ph_field_fn)(const double p[3], const void *ctx);

/* Adds field `name` to g, non-constant within the RAS box [lo_mm, hi_mm] (clipped to the grid;
 * `outside` beyond it), sampled from fn for the given levels: a block whose centre value is
 * further than lipschitz * (block half-diagonal) + g->band_mm from every level is one constant.
 * OpenMP over blocks. *index receives the field's number. */
vp_status ph_field_add(vp_geometry *g, const vp_grid *grid, const char *name, const double lo_mm[3],
                       const double hi_mm[3], float outside, const float *levels, int nlevel, double lipschitz,
                       ph_field_fn fn, const void *ctx, int *index);

#endif
