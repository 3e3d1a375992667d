/* The summaries of a .vdb label volume that placing a solve's domain needs, from one streamed pass
 * over the file (vp_vdb_scan.h) instead of a dense read of the whole grid (docs/scaling.md, "What
 * limits it"): the box of the body (non-zero labels), the cells of chosen tissues in every plane
 * along each axis (the DMDA's split by conducting cells) and a coarse view of the body (its cells
 * in every block of F^3 cells: where the scalp is, for the electrode placement to refine on small
 * boxes of the fine labels). Memory is the summaries': 8 B per plane and 4 B per coarse block. */
#ifndef VP_LABELS_SCAN_H
#define VP_LABELS_SCAN_H

#include "vp_api.h"

#include <stddef.h>
#include <stdint.h>

#include "vp_error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    int dims[3];       /* the file's grid */
    int lo[3], hi[3];  /* the box of cells with a non-zero label (inclusive; hi[0] < lo[0]: none) */
    size_t *planes[3]; /* planes[a][p]: cells of plane p along axis a with counted[label] (dims[a] entries) */
    int coarse;        /* F: the coarse view's block edge, in cells */
    int cdims[3];      /* blocks per axis, ceil(dims / F) */
    uint32_t *view;    /* per block (x fastest): its cells with a non-zero label */
    size_t n_leaves;   /* the file's leaves visited */
} vp_labels_scan;

/* One pass over path's labels (a .vdb with dims metadata: ours). counted: 65536 flags, the
 * labels the planes count (NULL: every non-zero label); coarse: F >= 1. */
VP_INTERNAL vp_status vp_labels_scan_vdb(const char *path, const uint8_t *counted, int coarse, vp_labels_scan *out);
VP_INTERNAL void vp_labels_scan_free(vp_labels_scan *s);

#ifdef __cplusplus
}
#endif
#endif
