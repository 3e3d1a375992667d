/* The options by which solve, sweep and leadfield take a real head's landmarks, positions and
 * regions (fd_solver/vp_head.h): put VP_HEAD_OPT_DEFS in the command's option table and call
 * vp_cli_head_apply on the volume once it is read. */
#ifndef VP_HEAD_OPTS_H
#define VP_HEAD_OPTS_H

#include "vp_cli.h"
#include "vp_labels.h"

#define VP_HEAD_OPT_DEFS                                                                                             \
    {"landmarks", 0, "FILE", "landmarks (JSON or CSV, RAS mm), or 'auto' to find them on the skin, 'mni' for an "    \
                             "MNI-space volume; replace the volume's own"},                                         \
        {"positions", 0, "CAP", "cap file of named positions (SimNIBS CSV or name,x,y,z), e.g. caps/EEG10-10.csv, "  \
                                "fitted to the landmarks and projected onto the skin"},                            \
        {"regions", 0, "FILE", "region map (any label format, any grid of the same orientation) for the region "     \
                               "metrics, resampled by nearest neighbour"},                                          \
        {"region-table", 0, "TSV", "names of the region map's ids (id name [r g b]; FreeSurfer LUT, ITK-SNAP "       \
                                   "labels)"}

/* Applies the options in o to v (read from labels_path). */
vp_status vp_cli_head_apply(const vp_opts *o, vp_labels *v, const char *labels_path);

#endif
