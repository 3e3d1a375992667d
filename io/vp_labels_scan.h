/* The summaries of a .vdb label volume that placing a solve's domain needs, from one streamed pass
 * over the file (vp_vdb_scan.h) instead of a dense read of the whole grid (docs/scaling.md, "What
 * limits it"): the box of the body (non-zero labels), the cells of chosen tissues in every plane
 * along each axis (the DMDA's split by conducting cells) and a coarse view of the body (its cells
 * in every block of F^3 cells: where the scalp is, for the electrode placement to refine on small
 * boxes of the fine labels) and the body's cells as a sparse mask (vp_body_mask: where the 10-10
 * positions' scalp arcs run). Memory is the summaries': 8 B per plane, 4 B per coarse block and
 * the mask's. */
#ifndef VP_LABELS_SCAN_H
#define VP_LABELS_SCAN_H

#include "vp_api.h"

#include <stddef.h>
#include <stdint.h>

#include "vp_error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Which cells are body (label not 0), without the labels: per block of 8^3 cells (the file's
 * leaves) all air, all body, or, for a block with both (the body's surfaces), one bit a cell.
 * Memory: 4 B per block and 64 B per mixed block, about 1/100 of the dense labels on the heads. */
typedef struct vp_body_mask {
    int dims[3];       /* the grid's cells */
    int bdims[3];      /* blocks per axis, ceil(dims / 8) */
    uint32_t *block;   /* per block (x fastest): VP_MASK_AIR, VP_MASK_BODY, or VP_MASK_MIXED + m */
    uint64_t *bits;    /* 8 words per mixed block m: its cell (x, y, z) at bit x + 8 y of word z */
    size_t n_mixed, cap_mixed;
} vp_body_mask;
#define VP_MASK_AIR 0u
#define VP_MASK_BODY 1u
#define VP_MASK_MIXED 2u

/* 1 when grid cell (i, j, k), inside the grid, is body. */
static inline int vp_body_mask_at(const vp_body_mask *m, int i, int j, int k)
{
    const uint32_t b = m->block[(size_t)(i >> 3) + (size_t)m->bdims[0] * ((size_t)(j >> 3) + (size_t)m->bdims[1] * (size_t)(k >> 3))];
    if (b < VP_MASK_MIXED) return (int)b;
    return (int)(m->bits[8 * (size_t)(b - VP_MASK_MIXED) + (size_t)(k & 7)] >> ((i & 7) + 8 * (j & 7)) & 1);
}

typedef struct vp_labels_scan {
    int dims[3];       /* the file's grid */
    int lo[3], hi[3];  /* the box of cells with a non-zero label (inclusive; hi[0] < lo[0]: none) */
    size_t *planes[3]; /* planes[a][p]: cells of plane p along axis a with counted[label] (dims[a] entries) */
    int coarse;        /* F: the coarse view's block edge, in cells */
    int cdims[3];      /* blocks per axis, ceil(dims / F) */
    uint32_t *view;    /* per block (x fastest): its cells with a non-zero label */
    size_t n_leaves;   /* the file's leaves visited */
    vp_body_mask body; /* the body's cells */
} vp_labels_scan;

/* One pass over path's labels (a .vdb with dims metadata: ours). counted: 65536 flags, the
 * labels the planes count (NULL: every non-zero label); coarse: F >= 1. */
VP_INTERNAL vp_status vp_labels_scan_vdb(const char *path, const uint8_t *counted, int coarse, vp_labels_scan *out);
VP_INTERNAL void vp_labels_scan_free(vp_labels_scan *s);

#ifdef __cplusplus
}
#endif
#endif
