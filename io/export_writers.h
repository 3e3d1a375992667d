/* Internal to the exporters (io/export_*.c, io/h5/export_*.c): one writer per format. Each
 * writer adds its files to the output set `os`; the caller commits it. The HDF5 formats (openEMS,
 * gprMax, MEEP) live in the HDF5 module (io/vp_h5_module.h), whose table io/h5_load.c calls. */
#ifndef EXPORT_WRITERS_H
#define EXPORT_WRITERS_H

#include <stdint.h>

#include "vp_export.h"
#include "vp_outset.h"

/* base: the output path without its extension; each writer appends its own. */
vp_status vp_export_openems(const vp_labels *v, const vp_export_materials *m, const vp_export_options *o,
                            const char *base, vp_outset *os);
vp_status vp_export_gprmax(const vp_labels *v, const vp_export_materials *m, const char *base, vp_outset *os);
vp_status vp_export_meep(const vp_labels *v, const vp_export_materials *m, double freq_hz, const char *base,
                         vp_outset *os);
vp_status vp_export_vpop(const vp_labels *v, const vp_export_materials *m, const char *base, vp_outset *os);
vp_status vp_export_nict(const vp_labels *v, const vp_export_materials *m, const char *base, vp_outset *os);
/* Float maps of eps_r and sigma (BASE_eps_r.EXT, BASE_sigma.EXT) for the image formats. */
vp_status vp_export_maps(const vp_labels *v, const vp_export_materials *m, double freq_hz, const char *base,
                         const char *ext, vp_outset *os);

/* A copy of an x-fastest volume of elem-byte values in C order of dims (nx, ny, nz), z fastest,
 * as gprMax and MEEP index their HDF5 arrays. NULL when out of memory. */
void *vp_export_zfast(const void *src, size_t elem, const vp_grid *g);

/* Material index per voxel, x fastest. */
vp_status vp_export_index_volume(const vp_labels *v, const vp_export_materials *m, uint8_t **out);

#endif
