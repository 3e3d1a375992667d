/* One streamed pass over a .vdb label volume's "labels" grid (C side of io/vdb_stream_bridge.cpp):
 * every leaf and every tile visited once, in the file's order, without a dense grid. The file is
 * opened with OpenVDB's delayed loading, so a leaf's values are read from the file only when it
 * is visited, and the leaf is freed right after: memory is the tree's topology (about 0.1 kB a
 * leaf of 512 cells) and one leaf, where a clipped read (vp_vdb_read_labels_box) walks the whole
 * file for every box. The summaries built on it are vp_labels_scan.h's. */
#ifndef VP_VDB_SCAN_H
#define VP_VDB_SCAN_H

#include "vp_api.h"

#include <stddef.h>
#include <stdint.h>

#include "vp_error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What the pass hands its caller. Cells are the file's grid cells (ours: dims metadata). */
typedef struct {
    /* once, first: the grid's cells per axis; a non-zero status stops the pass with it */
    vp_status (*begin)(void *ctx, const int dims[3]);
    /* a leaf: the ids of the 8^3 cells from origin (x fastest); inactive cells are 0; cells past
     * the grid's end may appear (0 in our files) and are the caller's to clip */
    void (*leaf)(void *ctx, const int origin[3], const uint16_t ids[512]);
    /* a tile: every cell lo .. hi (inclusive, clipped to the grid) holds id (never 0) */
    void (*tile)(void *ctx, const int lo[3], const int hi[3], uint16_t id);
    void *ctx;
} vp_vdb_label_visitor;

/* Visits path's labels; *n_leaves (may be NULL) gets the leaves visited. A file without dims
 * metadata, ids outside 0..65535 and an unreadable file are errors naming path. */
VP_INTERNAL vp_status vp_vdb_scan_labels(const char *path, const vp_vdb_label_visitor *v, size_t *n_leaves);

#ifdef __cplusplus
}
#endif
#endif
