/* Grid of a built-in phantom: voxel centres at (k + 1/2) res on every axis, so a box symmetric
 * about the origin gives a grid symmetric about x = 0, y = 0, z = 0 with no centre on those planes.
 * The memory check runs before anything is allocated, on the size in double precision, so an
 * absurd resolution is a clear error rather than an overflow. */
#include "phantom_grid.h"

#include <math.h>
#include <unistd.h>

double ph_physical_memory_bytes(void)
{
    long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    if (pages <= 0 || page <= 0) return 0;
    return (double)pages * (double)page;
}

vp_status ph_grid_of(const char *what, const double lo[3], const double hi[3], double res_mm, double dense_bytes_per_voxel,
                     vp_grid *out)
{
    if (!(res_mm > 0) || !isfinite(res_mm))
        return vp_error_set(VP_ERR_ARG, "%s phantom: resolution must be a positive number of mm (got %g)", what, res_mm);
    double kmin[3], n[3], total = 1;
    for (int a = 0; a < 3; a++) {
        kmin[a] = floor(lo[a] / res_mm - 0.5);
        n[a] = ceil(hi[a] / res_mm - 0.5) - kmin[a] + 1;
        total *= n[a];
    }
    /* the whole volume (held whole) or one slice of it (a volume made slab by slab) */
    double held = dense_bytes_per_voxel > 0 ? total : n[0] * n[1] * 64;
    double bytes = held * (dense_bytes_per_voxel > 0 ? dense_bytes_per_voxel : 6);
    double mem = ph_physical_memory_bytes();
    if ((dense_bytes_per_voxel > 0 && total > (double)VP_LABELS_MAX_VOXELS) || n[0] * n[1] > 1e9 || n[2] > 1e9 ||
        (mem > 0 && bytes > 0.5 * mem))
        return vp_error_set(VP_ERR_MEM,
                            "%s phantom: %g mm voxels give %.0f x %.0f x %.0f = %.3g voxels (%.3g GB%s), too large for "
                            "memory (%.3g GB); use a coarser --res",
                            what, res_mm, n[0], n[1], n[2], total, bytes / 1e9,
                            dense_bytes_per_voxel > 0 ? "" : " for a slab of 64 slices", mem / 1e9);
    *out = (vp_grid){(int)n[0], (int)n[1], (int)n[2], {res_mm, res_mm, res_mm},
                     {(kmin[0] + 0.5) * res_mm, (kmin[1] + 0.5) * res_mm, (kmin[2] + 0.5) * res_mm}};
    return VP_OK;
}

vp_status ph_grid_alloc(const char *what, const double lo[3], const double hi[3], double res_mm, int with_regions,
                        vp_labels *out)
{
    vp_labels_init(out);
    vp_grid g;
    vp_status s = ph_grid_of(what, lo, hi, res_mm, sizeof(uint16_t) * (with_regions ? 2 : 1), &g);
    return s ? s : vp_labels_alloc(out, &g, with_regions);
}
