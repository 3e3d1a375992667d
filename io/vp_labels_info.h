/* A summary of a label volume, for `voxphantom info` and for any command that reports on the
 * volume it made: geometry, bounding box of the labelled voxels, per-tissue and per-region voxel
 * counts and volumes (mL), landmarks and provenance, as text or JSON. */
#ifndef VP_LABELS_INFO_H
#define VP_LABELS_INFO_H

#include "vp_api.h"

#include <stdio.h>

#include "vp_labels.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Prints the summary of v (read from `name`, which is printed as is) to fp. */
VP_API vp_status vp_labels_info_print(FILE *fp, const vp_labels *v, const char *name, int json);

#ifdef __cplusplus
}
#endif
#endif
