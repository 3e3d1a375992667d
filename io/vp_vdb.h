/* OpenVDB label volumes (C side of io/vdb_bridge.cpp and io/vdb_labels_read_bridge.cpp). Scheme
 * (docs/formats.md, "OpenVDB"):
 * tissue ids in an openvdb::Int32Grid named "labels" (background 0 = outside, non-zero voxels
 * active), atlas regions in an Int32Grid "regions"; the transform is a ScaleTranslateMap so that
 * indexToWorld(i,j,k) is the centre of voxel (i,j,k) in RAS mm; dims, exact spacing/origin, the
 * tissue table, region table, landmarks (JSON and one Vec3d "landmark:NAME" each) and
 * provenance are grid metadata of "labels". Uniform blocks are pruned to tiles and leaves are
 * Blosc (else zlib) compressed, so files stay small. */
#ifndef VP_VDB_H
#define VP_VDB_H

#include "vp_api.h"

#include <stdint.h>

#include "vp_labels.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Reads a .vdb with an Int32Grid "labels" (and optionally "regions"). Without dims metadata
 * (a file from another tool) the grid covers the active bounding box. *has_table = 1 when the
 * file carried a tissue table. */
VP_INTERNAL vp_status vp_vdb_read_labels(const char *path, vp_labels *out, int *has_table);
/* The cells lo .. hi (inclusive, in the file's grid) of a .vdb written with dims metadata (ours),
 * as a volume of their own (origin at cell lo; the tables, landmarks and provenance as
 * vp_vdb_read_labels gives them): OpenVDB reads only the leaves that meet the box, so memory and
 * time go with the box, not the file. With a geometry, lo must be a multiple of 8 on every axis
 * (its 8^3 blocks); its fields are read by the same box. out is initialised here and holds
 * nothing after a failure. */
VP_INTERNAL vp_status vp_vdb_read_labels_box(const char *path, const int lo[3], const int hi[3], vp_labels *out,
                                             int *has_table);
/* Writes v atomically. */
VP_INTERNAL vp_status vp_vdb_write_labels(const char *path, const vp_labels *v);

/* Streaming writer: the volume arrives one z slice at a time (any order, each slice once). Slices
 * wait in slabs of 8 (an OpenVDB leaf's depth) until their slab is complete, so with slices in
 * order memory is the sparse grid plus one slab. Nothing appears at path before close succeeds. */
typedef struct vp_vdb_writer vp_vdb_writer;
VP_INTERNAL vp_status vp_vdb_writer_open(vp_vdb_writer **w, const char *path, const vp_grid *grid,
                             const vp_tissue_table *tissues);
/* Slice k: nx*ny ids (x fastest); regions may be NULL. Ids not in the tissue table are an
 * error. */
VP_INTERNAL vp_status vp_vdb_writer_slice(vp_vdb_writer *w, int k, const uint16_t *labels, const uint16_t *regions);
/* Writes the file with the region table, landmarks and provenance of meta (its voxel arrays and
 * tissue table are not used; meta may be NULL), frees w. On failure nothing is left at path. */
VP_INTERNAL vp_status vp_vdb_writer_close(vp_vdb_writer *w, const vp_labels *meta);
/* Drops everything written so far and frees w (w may be NULL). */
VP_INTERNAL void vp_vdb_writer_abort(vp_vdb_writer *w);

#ifdef __cplusplus
}
#endif
#endif
