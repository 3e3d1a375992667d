/* The PETSc backend's entry points in a build without PETSc (CMake found no PETSc.pc): the
 * backend is reported as absent and the native solver is the only one (vp_petsc.h). */
#include <string.h>

#include "vp_petsc.h"

int vp_petsc_available(void) { return 0; }
int vp_petsc_rank(void) { return 0; }
int vp_petsc_size(void) { return 1; }
void vp_petsc_finalize(void) {}
vp_status vp_petsc_agree(vp_status st) { return st; }
vp_status vp_petsc_bcast(void *buf, size_t bytes) { return (void)buf, (void)bytes, VP_OK; }
vp_status vp_petsc_gather_bytes(const void *mine, size_t bytes, void *all)
{
    memcpy(all, mine, bytes);
    return VP_OK;
}

vp_status vp_petsc_init(const char *options)
{
    (void)options;
    return vp_error_set(VP_ERR_ARG, "--backend petsc: this voxphantom was built without PETSc "
                                    "(install petsc-dev, scripts/install-deps.sh, and rebuild)");
}

vp_status vp_petsc_solve_box(const vp_petsc_box *box, const vp_fd_solve_opts *o, int slot, vp_fd_stats *st)
{
    (void)box, (void)o, (void)slot, (void)st;
    return vp_petsc_init(NULL);
}

vp_status vp_petsc_values(int slot, const size_t *cell, size_t n, double *v)
{
    (void)slot, (void)cell, (void)n, (void)v;
    return vp_petsc_init(NULL);
}

vp_status vp_petsc_combine(int dst, const double *w, int m, double shift)
{
    (void)dst, (void)w, (void)m, (void)shift;
    return vp_petsc_init(NULL);
}

vp_status vp_petsc_gather(int slot, const vp_fd_system *s, int all, double *x)
{
    (void)slot, (void)s, (void)all, (void)x;
    return vp_petsc_init(NULL);
}

void vp_petsc_release(int keep) { (void)keep; }

vp_status vp_petsc_own_box(int lo[3], int hi[3])
{
    (void)lo, (void)hi;
    return vp_petsc_init(NULL);
}

vp_status vp_petsc_box_potential(int slot, const vp_fd_system *s, double *x)
{
    (void)slot, (void)s, (void)x;
    return vp_petsc_init(NULL);
}

vp_status vp_petsc_components(const size_t *cell, size_t n, int64_t *comp)
{
    (void)cell, (void)n, (void)comp;
    return vp_petsc_init(NULL);
}
