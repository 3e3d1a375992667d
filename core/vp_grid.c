/* Grid geometry helpers that do not belong inline. */
#include "vp_grid.h"

#include <math.h>

int vp_grid_nearest(const vp_grid *g, const double xyz_mm[3], int ijk[3])
{
    double f[3];
    vp_grid_to_index(g, xyz_mm, f);
    const int n[3] = {g->nx, g->ny, g->nz};
    for (int a = 0; a < 3; a++) {
        ijk[a] = (int)lround(f[a]);
        if (ijk[a] < 0 || ijk[a] >= n[a]) return 0;
    }
    return 1;
}

int vp_grid_valid(const vp_grid *g)
{
    if (g->nx <= 0 || g->ny <= 0 || g->nz <= 0) return 0;
    for (int a = 0; a < 3; a++) {
        if (!isfinite(g->spacing_mm[a]) || g->spacing_mm[a] <= 0) return 0;
        if (!isfinite(g->origin_mm[a])) return 0;
    }
    return 1;
}

int vp_grid_equal(const vp_grid *a, const vp_grid *b, double tol_mm)
{
    if (a->nx != b->nx || a->ny != b->ny || a->nz != b->nz) return 0;
    for (int d = 0; d < 3; d++) {
        if (fabs(a->spacing_mm[d] - b->spacing_mm[d]) > tol_mm) return 0;
        if (fabs(a->origin_mm[d] - b->origin_mm[d]) > tol_mm) return 0;
    }
    return 1;
}
