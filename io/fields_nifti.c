/* Float fields at voxel centres as NIfTI-1 float32: scalar 3-D images and 5-D vector images
 * (nx,ny,nz,1,3, intent VECTOR: the component is the slowest axis, as the NIfTI-1 standard asks). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_atomic.h"
#include "vp_fields_io.h"
#include "vp_nifti_common.h"

static vp_status check_target(const char *path, const vp_grid *grid)
{
    size_t n = strlen(path);
    int ok = (n > 4 && strcmp(path + n - 4, ".nii") == 0) || (n > 7 && strcmp(path + n - 7, ".nii.gz") == 0);
    if (!ok) return vp_error_set(VP_ERR_ARG, "%s: NIfTI output needs the extension .nii or .nii.gz", path);
    if (!vp_grid_valid(grid)) return vp_error_set(VP_ERR_ARG, "%s: invalid grid", path);
    return VP_OK;
}

static vp_status save(nifti_image *nim, const char *path)
{
    vp_atomic a;
    vp_status s = vp_atomic_begin(&a, path);
    if (!s) s = vp_nifti_save(nim, a.tmp, path, "wb1");
    if (!s) s = vp_atomic_commit(&a);
    else vp_atomic_abort(&a);
    nifti_image_free(nim);
    return s;
}

vp_status vp_nifti_write_scalar(const char *path, const vp_grid *grid, const float *data, const char *description)
{
    vp_status s = check_target(path, grid);
    if (s) return s;
    nifti_image *nim = vp_nifti_new(grid, DT_FLOAT32, 1, description);
    if (!nim) return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    memcpy(nim->data, data, vp_grid_count(grid) * sizeof(float));
    if (description) snprintf(nim->intent_name, sizeof nim->intent_name, "%s", description);
    return save(nim, path);
}

vp_status vp_nifti_write_vector(const char *path, const vp_grid *grid, const float *xyz, const char *description)
{
    vp_status s = check_target(path, grid);
    if (s) return s;
    nifti_image *nim = vp_nifti_new(grid, DT_FLOAT32, 3, description);
    if (!nim) return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    nim->intent_code = NIFTI_INTENT_VECTOR;
    if (description) snprintf(nim->intent_name, sizeof nim->intent_name, "%s", description);
    size_t n = vp_grid_count(grid);
    float *d = nim->data;
    for (int c = 0; c < 3; c++)
        for (size_t q = 0; q < n; q++) d[(size_t)c * n + q] = xyz[3 * q + (size_t)c];
    return save(nim, path);
}
