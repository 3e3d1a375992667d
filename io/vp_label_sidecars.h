/* Label description files written beside label maps so that viewers show tissue names and
 * colours: ITK-SNAP's label description file (NAME.label.txt) and a 3D Slicer colour table
 * (NAME.ctbl). Both list id 0 as the transparent background. */
#ifndef VP_LABEL_SIDECARS_H
#define VP_LABEL_SIDECARS_H

#include "vp_api.h"

#include <stdio.h>

#include "vp_outset.h"
#include "vp_tissue.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ITK-SNAP: "IDX -R- -G- -B- -A-- VIS MSH LABEL" rows. */
VP_API void vp_write_itksnap_labels(FILE *fp, const vp_tissue_table *t);
/* Slicer: "id name r g b a" rows (spaces in names become underscores). */
VP_API void vp_write_slicer_ctbl(FILE *fp, const vp_tissue_table *t);
/* Adds BASE.label.txt and BASE.ctbl for table t to the output set. */
VP_API vp_status vp_label_sidecars_add(vp_outset *o, const char *base, const vp_tissue_table *t);

#ifdef __cplusplus
}
#endif
#endif
