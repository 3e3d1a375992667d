/* Regular voxel grid geometry: dims, spacing in mm (may be anisotropic) and the RAS+ position in
 * mm of the centre of voxel (0,0,0). x is fastest in memory: index = i + nx*(j + ny*k). */
#ifndef VP_GRID_H
#define VP_GRID_H

#include "vp_api.h"

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    int nx, ny, nz;
    double spacing_mm[3];
    double origin_mm[3]; /* centre of voxel (0,0,0), RAS+ mm */
} vp_grid;

static inline size_t vp_grid_count(const vp_grid *g)
{
    return (size_t)g->nx * (size_t)g->ny * (size_t)g->nz;
}

static inline size_t vp_grid_index(const vp_grid *g, int i, int j, int k)
{
    return (size_t)i + (size_t)g->nx * ((size_t)j + (size_t)g->ny * (size_t)k);
}

/* Centre of voxel (i,j,k) in RAS mm. */
static inline void vp_grid_to_world(const vp_grid *g, double i, double j, double k, double xyz_mm[3])
{
    xyz_mm[0] = g->origin_mm[0] + i * g->spacing_mm[0];
    xyz_mm[1] = g->origin_mm[1] + j * g->spacing_mm[1];
    xyz_mm[2] = g->origin_mm[2] + k * g->spacing_mm[2];
}

/* Continuous voxel coordinates of a RAS mm point (voxel centres are integers). */
static inline void vp_grid_to_index(const vp_grid *g, const double xyz_mm[3], double ijk[3])
{
    for (int a = 0; a < 3; a++) ijk[a] = (xyz_mm[a] - g->origin_mm[a]) / g->spacing_mm[a];
}

/* Nearest voxel of a RAS mm point; returns 0 when it lies outside the grid. */
VP_API int vp_grid_nearest(const vp_grid *g, const double xyz_mm[3], int ijk[3]);

/* Voxel volume in mm^3. */
static inline double vp_grid_voxel_mm3(const vp_grid *g)
{
    return g->spacing_mm[0] * g->spacing_mm[1] * g->spacing_mm[2];
}

/* Returns 1 when dims are positive and spacing finite and positive. */
VP_API int vp_grid_valid(const vp_grid *g);

/* Two geometries equal within tol_mm on spacing and origin, dims exact. */
VP_API int vp_grid_equal(const vp_grid *a, const vp_grid *b, double tol_mm);

#ifdef __cplusplus
}
#endif
#endif
