/* The entry of libvp_h5.so (io/vp_h5_module.h): h5_v1 takes the program's table and returns the
 * module's. The program's functions the writers and the leadfield reader call are defined here as
 * calls through the program's table (core/vp_module_host.h); the module's version script keeps
 * them, like everything but h5_v1, local to the module. */
#include "vp_h5_module.h"

VP_MODULE_ENTRY(h5, VP_H5_MODULE_FUNCS)

VP_FORWARD(const char *, vp_error_message, (void), ())
VP_FORWARD(vp_status, vp_outset_add, (vp_outset *o, const char *target, int open_fp, vp_atomic **out),
           (o, target, open_fp, out))
VP_FORWARD(void *, vp_export_zfast, (const void *src, size_t elem, const vp_grid *g), (src, elem, g))
VP_FORWARD(vp_status, vp_export_index_volume, (const vp_labels *v, const vp_export_materials *m, uint8_t **out),
           (v, m, out))
VP_FORWARD(vp_status, vp_tissue_table_add, (vp_tissue_table *t, const vp_tissue *row), (t, row))
VP_FORWARD(const vp_tissue *, vp_tissue_table_find_id, (const vp_tissue_table *t, uint16_t id), (t, id))
