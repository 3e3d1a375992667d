/* Test helper for test_io_fields.py: writes analytic float fields with the io API so that the
 * Python side can check them with pyopenvdb and nibabel. Fields on a 9 x 7 x 5 grid, spacing
 * (0.5, 1.5, 2) mm, origin (-10, 20, 3.25) mm: phi = x + 2y - 3z at voxel centres (mm), NaN where
 * i == 0 (inactive in .vdb); E = (1, -2, 0.5) * (i + 1). */
#include <math.h>
#include <stdlib.h>

#include "vp_fields_io.h"
#include "vp_test.h"

int main(void)
{
    vp_grid g = {9, 7, 5, {0.5, 1.5, 2.0}, {-10.0, 20.0, 3.25}};
    size_t n = vp_grid_count(&g);
    float *phi = malloc(n * sizeof(float)), *e = malloc(3 * n * sizeof(float));
    for (int k = 0; k < g.nz; k++)
        for (int j = 0; j < g.ny; j++)
            for (int i = 0; i < g.nx; i++) {
                size_t q = vp_grid_index(&g, i, j, k);
                double x[3];
                vp_grid_to_world(&g, i, j, k, x);
                phi[q] = i == 0 ? NAN : (float)(x[0] + 2 * x[1] - 3 * x[2]);
                e[3 * q] = 1.0f * (i + 1), e[3 * q + 1] = -2.0f * (i + 1), e[3 * q + 2] = 0.5f * (i + 1);
            }
    vp_field f[2] = {{"phi", 1, phi, "V"}, {"E", 3, e, "V/m"}};
    VP_CHECK_OK(vp_vdb_write_fields("fields.vdb", &g, f, 2));
    VP_CHECK_OK(vp_nifti_write_scalar("phi.nii.gz", &g, phi, "potential V"));
    VP_CHECK_OK(vp_nifti_write_vector("E.nii", &g, e, "E field V/m"));
    VP_CHECK(vp_nifti_write_scalar("phi.xyz", &g, phi, "x") != VP_OK);
    free(phi);
    free(e);
    VP_TEST_END();
}
