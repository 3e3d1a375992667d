/* The HDF5 formats as the rest of the program sees them: the first openEMS, gprMax or MEEP
 * export and the first leadfield written or read load libvp_h5.so (io/vp_h5_module.h), so the
 * commands that touch no HDF5 file (info, phantom, a solve) never load HDF5 and the libraries
 * behind it. A missing module is an error naming the file, the module and where it was sought. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_atomic.h"
#include "vp_h5_module.h"
#include "vp_module.h"

VP_MODULE_HOST(h5, VP_H5_HOST_FUNCS)

/* The module's table, loaded once (vp_module_entry is thread-safe and caches the entry; h5_v1
 * only stores k_host, so calling it again from another thread is harmless). NULL with the reason,
 * naming path, in the error state. */
static const vp_h5_table *module(const char *path)
{
    vp_h5_entry entry = (vp_h5_entry)vp_module_entry("h5");
    if (!entry) return vp_error_set(VP_ERR_IO, "%s: %s", path, vp_error_message()), NULL;
    const vp_h5_table *t = entry(&k_host);
    if (!t) vp_error_set(VP_ERR_IO, "%s: libvp_h5.so is of another build of voxphantom", path);
    return t;
}

/* base + ".h5": the file a writer would create, named in the module's error */
#define VP_H5_CALL(base, call)                                                                                         \
    do {                                                                                                               \
        char shown_[4096];                                                                                             \
        snprintf(shown_, sizeof shown_, "%s.h5", base);                                                                \
        const vp_h5_table *t_ = module(shown_);                                                                        \
        return t_ ? t_->call : VP_ERR_IO;                                                                              \
    } while (0)

vp_status vp_export_openems(const vp_labels *v, const vp_export_materials *m, const vp_export_options *o,
                            const char *base, vp_outset *os)
{
    VP_H5_CALL(base, vp_export_openems(v, m, o, base, os));
}

vp_status vp_export_gprmax(const vp_labels *v, const vp_export_materials *m, const char *base, vp_outset *os)
{
    VP_H5_CALL(base, vp_export_gprmax(v, m, base, os));
}

vp_status vp_export_meep(const vp_labels *v, const vp_export_materials *m, double freq_hz, const char *base,
                         vp_outset *os)
{
    VP_H5_CALL(base, vp_export_meep(v, m, freq_hz, base, os));
}

void vp_leadfield_init(vp_leadfield *lf)
{
    memset(lf, 0, sizeof *lf);
    vp_tissue_table_init(&lf->tissues);
    vp_tissue_table_init(&lf->regions);
}

void vp_leadfield_free(vp_leadfield *lf)
{
    free(lf->name), free(lf->pos_mm), free(lf->area_m2), free(lf->ijk), free(lf->tissue), free(lf->region);
    free(lf->E), free(lf->V), free(lf->mrow), free(lf->metric);
    vp_tissue_table_free(&lf->tissues);
    vp_tissue_table_free(&lf->regions);
    vp_leadfield_init(lf);
}

vp_status vp_leadfield_write(const char *path, const vp_leadfield *lf)
{
    if (lf->n_el < 2) return vp_error_set(VP_ERR_ARG, "%s: a leadfield needs two electrodes or more", path);
    const vp_h5_table *t = module(path);
    if (!t) return VP_ERR_IO;
    vp_atomic a;
    vp_status st = vp_atomic_begin(&a, path);
    if (st) return st;
    st = t->vp_leadfield_h5_write(a.tmp, path, lf);
    if (!st) st = vp_atomic_commit(&a);
    else vp_atomic_abort(&a);
    return st;
}

vp_status vp_leadfield_read(const char *path, vp_leadfield *lf)
{
    return vp_leadfield_read_bases(path, NULL, 0, lf);
}

vp_status vp_leadfield_read_bases(const char *path, const char *const *only, int n_only, vp_leadfield *lf)
{
    vp_leadfield_init(lf);
    const vp_h5_table *t = module(path);
    if (!t) return VP_ERR_IO;
    vp_status st = t->vp_leadfield_h5_read(path, only, n_only, lf);
    if (st) vp_leadfield_free(lf);
    return st;
}
