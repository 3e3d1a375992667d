/* Voxel phantoms for FDTD tools: a label volume written, with the Gabriel (1996) dielectric
 * properties of its tissues at one frequency, in the form each tool reads (docs/formats.md,
 * "Exports", states axis order, units, origin and cell convention of each):
 *   openems  OUT.xml (CSXCAD/openEMS model) + OUT.h5 (DiscMaterial v2: /DiscData uint8, x fastest);
 *            or, with boxes, OUT.xml alone with one Material per tissue made of merged boxes
 *   gprmax   OUT.h5 (/data int16 (nx,ny,nz), dx_dy_dz in m) + OUT_materials.txt (#material lines)
 *   meep     OUT.h5 (eps_r, sigma, labels as (nx,ny,nz) arrays, lengths in mm)
 *   vpop     OUT.raw (uint8, x fastest) + OUT.txt (Virtual Population tissue list, extent, steps)
 *   nict     OUT.raw (headerless uint8, x fastest) + OUT.txt (dims, spacing, order, tissues)
 *   nifti, mha, vti  the label map by io/vp_labels_io.h, plus OUT_eps_r and OUT_sigma float maps
 *            when a frequency is given
 * Every file of one export is written to a temporary name and renamed into place only when all
 * succeeded. */
#ifndef VP_EXPORT_H
#define VP_EXPORT_H

#include "vp_api.h"

#include <stdint.h>

#include "vp_dielectric.h"
#include "vp_labels.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    VP_EXPORT_OPENEMS,
    VP_EXPORT_GPRMAX,
    VP_EXPORT_MEEP,
    VP_EXPORT_VPOP,
    VP_EXPORT_NICT,
    VP_EXPORT_NIFTI,
    VP_EXPORT_MHA,
    VP_EXPORT_VTI
} vp_export_format;

typedef struct {
    double freq_hz;   /* frequency of the dielectric properties; 0 = none (formats that need them fail) */
    int openems_boxes; /* openems: write Material boxes instead of a DiscMaterial HDF5 */
} vp_export_options;

/* The materials of an export: index 0 is outside the body (air: eps_r 1, sigma 0), index
 * i >= 1 the i-th tissue-table row in increasing id order, so ids 1..n keep their value. */
typedef struct {
    int n;                      /* number of indices including 0 */
    double freq_hz;             /* frequency of eps_r and sigma; 0 when none */
    const vp_tissue **row;      /* n entries, row[0] NULL */
    double *eps_r, *sigma;      /* n entries each (S/m), or NULL without a frequency */
    uint16_t *index_of_id;      /* 65536 entries: tissue id -> index */
} vp_export_materials;

/* Format from its name ("openems", "gprmax", "meep", "vpop", "nict", "nifti", "mha", "vti"). */
VP_API vp_status vp_export_format_parse(const char *name, vp_export_format *f);
VP_API const char *vp_export_format_name(vp_export_format f);
/* Comma-separated list of the format names, for help texts. */
VP_API const char *vp_export_format_list(void);

/* Builds the index table of v's tissues, with properties when freq_hz > 0 (every tissue must
 * map to a Gabriel tissue). max_index limits the indices (255 for uint8 formats). */
VP_API vp_status vp_export_materials_build(const vp_labels *v, double freq_hz, int max_index, vp_export_materials *m);
VP_API void vp_export_materials_free(vp_export_materials *m);

/* Writes v in format f to out (the main file; its extension is added when missing). */
VP_API vp_status vp_export_write(const vp_labels *v, vp_export_format f, const vp_export_options *opt, const char *out);

#ifdef __cplusplus
}
#endif
#endif
