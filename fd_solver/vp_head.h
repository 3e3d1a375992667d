/* Everything a real head needs before a solve, sweep or lead field, in one call: the user's
 * landmarks (a file, or found on the skin), a cap of named positions placed on the head, and a
 * region map resampled onto it. The commands take these as --landmarks, --positions, --regions and
 * --region-table (cli/vp_head_opts.h). See docs/positions.md. */
#ifndef VP_HEAD_H
#define VP_HEAD_H

#include "vp_labels.h"
#include "vp_positions.h"
#include "vp_regions.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    const char *landmarks;    /* a landmark file, "auto" (found on the skin) or "mni"; NULL: the volume's own */
    const char *positions;    /* a cap file (data/caps/ names work from anywhere); NULL: none */
    const char *regions;      /* a region map; NULL: the volume's own regions layer, if any */
    const char *region_table; /* names of the region map's ids; NULL: the map's own table */
} vp_head_opts;

/* Applies o to v in place (labels_path: v's file, named in messages and used for the regions'
 * orientation check): landmarks into v's landmarks (a file's landmarks replace those of the same
 * name after the check that they lie within VP_LANDMARK_MAX_OFF_SKIN_MM of the skin; "auto" and
 * "mni" detect nasion, inion, preauricular points and vertex), then the cap's positions as
 * landmarks, then the regions layer and table. On failure v may hold part of the changes; the
 * message names the file and the problem. */
vp_status vp_head_apply(vp_labels *v, const char *labels_path, const vp_head_opts *o);

#ifdef __cplusplus
}
#endif
#endif
