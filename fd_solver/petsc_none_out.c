/* The PETSc backend's output side in a build without PETSc (vp_petsc_out.h): never reached,
 * since vp_petsc_size() is 1 and --backend petsc fails first (petsc_none.c). */
#include "vp_petsc_out.h"

vp_status vp_petsc_power(vp_solution *sol) { return vp_solve_power(sol); }
vp_status vp_petsc_metrics(vp_solution *sol, const vp_labels *v) { return vp_solve_metrics(sol, v); }
void vp_petsc_bcast_long(long *x) { (void)x; }
void vp_petsc_sum(double *x, size_t n) { (void)x, (void)n; }
vp_status vp_petsc_test_hook(void *ksp)
{
    (void)ksp;
    return VP_OK;
}

vp_status vp_petsc_write_fields_h5(const vp_solution *sol, const vp_grid *fg, const int lo[3], unsigned fields,
                                   const char *path)
{
    (void)sol, (void)fg, (void)lo, (void)fields;
    return vp_error_set(VP_ERR_ARG, "%s: --fields-format hdf5 needs the PETSc backend, which this voxphantom was built without",
                        path);
}
