/* The PETSc backend as the rest of the program sees it (vp_petsc.h, vp_petsc_out.h): vp_petsc_init
 * loads libvp_petsc.so (vp_petsc_module.h), and from then on every entry point is the module's.
 * Before that, and in a build without PETSc, the process is rank 0 of 1 without the backend:
 * collectives copy or do nothing, the power pass and the metrics are the native ones, and what
 * needs the backend fails with one line saying why. So a native solve, `phantom` or `info` never
 * loads PETSc or MPI. */
#include <string.h>

#include "vp_module.h"
#include "vp_petsc_module.h"

#ifndef VP_HAVE_PETSC
#define VP_HAVE_PETSC 0
#endif

/* the module's table once vp_petsc_init loaded it (the main thread, before any solve) */
static const vp_petsc_table *g_mod;

VP_MODULE_HOST(petsc, VP_PETSC_HOST_FUNCS)

static vp_status load(void)
{
    if (g_mod) return VP_OK;
    if (!VP_HAVE_PETSC)
        return vp_error_set(VP_ERR_ARG, "--backend petsc: this voxphantom was built without PETSc "
                                        "(install petsc-dev, scripts/install-deps.sh, and rebuild)");
    vp_petsc_entry entry = (vp_petsc_entry)vp_module_entry("petsc");
    if (!entry) return vp_error_set(VP_ERR_IO, "--backend petsc: %s", vp_error_message());
    if (!(g_mod = entry(&k_host)))
        return vp_error_set(VP_ERR_IO, "--backend petsc: libvp_petsc.so is of another build of voxphantom");
    return VP_OK;
}

int vp_petsc_available(void) { return load() == VP_OK; }

vp_status vp_petsc_init(const char *options)
{
    vp_status st = load();
    return st ? st : g_mod->vp_petsc_init(options);
}

void vp_petsc_finalize(void)
{
    if (g_mod) g_mod->vp_petsc_finalize();
}

int vp_petsc_rank(void) { return g_mod ? g_mod->vp_petsc_rank() : 0; }
int vp_petsc_size(void) { return g_mod ? g_mod->vp_petsc_size() : 1; }
vp_status vp_petsc_agree(vp_status st) { return g_mod ? g_mod->vp_petsc_agree(st) : st; }
vp_status vp_petsc_bcast(void *buf, size_t bytes) { return g_mod ? g_mod->vp_petsc_bcast(buf, bytes) : VP_OK; }

vp_status vp_petsc_gather_bytes(const void *mine, size_t bytes, void *all)
{
    if (g_mod) return g_mod->vp_petsc_gather_bytes(mine, bytes, all);
    memcpy(all, mine, bytes);
    return VP_OK;
}

/* The entry points that need the backend: loaded, or the reason it is not (the module says
 * itself when it is loaded but not initialised). */
#define VP_NEEDS_MODULE(call)                                                                                          \
    do {                                                                                                               \
        vp_status st_ = load();                                                                                        \
        return st_ ? st_ : g_mod->call;                                                                                \
    } while (0)

vp_status vp_petsc_solve_box(const vp_petsc_box *box, const vp_fd_solve_opts *o, int slot, vp_fd_stats *st)
{
    VP_NEEDS_MODULE(vp_petsc_solve_box(box, o, slot, st));
}

vp_status vp_petsc_values(int slot, const size_t *cell, size_t n, double *v)
{
    VP_NEEDS_MODULE(vp_petsc_values(slot, cell, n, v));
}

vp_status vp_petsc_combine(int dst, const double *w, int m, double shift)
{
    VP_NEEDS_MODULE(vp_petsc_combine(dst, w, m, shift));
}

vp_status vp_petsc_gather(int slot, const vp_fd_system *s, int all, double *x)
{
    VP_NEEDS_MODULE(vp_petsc_gather(slot, s, all, x));
}

void vp_petsc_release(int keep)
{
    if (g_mod) g_mod->vp_petsc_release(keep);
}

vp_status vp_petsc_own_box(int lo[3], int hi[3])
{
    VP_NEEDS_MODULE(vp_petsc_own_box(lo, hi));
}

vp_status vp_petsc_box_potential(int slot, const vp_fd_system *s, double *x)
{
    VP_NEEDS_MODULE(vp_petsc_box_potential(slot, s, x));
}

vp_status vp_petsc_components(const size_t *cell, size_t n, int64_t *comp)
{
    VP_NEEDS_MODULE(vp_petsc_components(cell, n, comp));
}

/* vp_petsc_out.h: on one process without the backend the native passes are the whole answer */
vp_status vp_petsc_power(vp_solution *sol) { return g_mod ? g_mod->vp_petsc_power(sol) : vp_solve_power(sol); }

vp_status vp_petsc_metrics(vp_solution *sol, const vp_labels *v)
{
    return g_mod ? g_mod->vp_petsc_metrics(sol, v) : vp_solve_metrics(sol, v);
}

void vp_petsc_sum(double *x, size_t n)
{
    if (g_mod) g_mod->vp_petsc_sum(x, n);
}

void vp_petsc_bcast_long(long *x)
{
    if (g_mod) g_mod->vp_petsc_bcast_long(x);
}

vp_status vp_petsc_write_fields_h5(const vp_solution *sol, const vp_grid *fg, const int lo[3], unsigned fields,
                                   const char *path)
{
    if (g_mod) return g_mod->vp_petsc_write_fields_h5(sol, fg, lo, fields, path);
    return vp_error_set(VP_ERR_ARG, "%s: --fields-format hdf5 needs the PETSc backend (--backend petsc)", path);
}
