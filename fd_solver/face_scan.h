/* The row scan of fd_solver/face_cache.c's build: the side signatures of a row's voxels and its
 * plain faces, which decide most faces without composing them. */
#ifndef VP_FACE_SCAN_H
#define VP_FACE_SCAN_H

#include "face_geom_internal.h"

/* Most faces lie deep inside one tissue, and composing them (the fields of every level set
 * allocated near them, the eight cells around them) costs most of the build: a face whose two
 * cells have the same side signature (bit bit[f] + l: field f's value above its level l, the
 * test of vp_geometry_crosses) and which is plain (plain_face: one conducting tissue in both
 * cells, a conducting ring of equal pairs) crosses no level and is cut by nothing, so vp_fg_own
 * gives it the cell's tissue whole, uncut, and vp_fg_receive no direction: F_ONE, decided from
 * a row scan and the labels without composing. The rest are composed as before. bit[0] < 0: more levels than a signature
 * holds (then every face is composed). */
typedef struct {
    int bit[VP_GEOM_MAX_FIELDS];
    uint64_t *alloc; /* per block of the geometry's grid: the fields allocated there */
    uint64_t *cside; /* per block: the side bits of the others (constant there) */
    vp_face_blk *blk; /* per block: n_field entries (vp_face_geom.blk; NULL: none) */
    uint64_t *still, *sside; /* per block: vp_face_geom.blk_still, blk_side (with blk) */
} vp_fs_side_bits;

/* sb's bits, and its block tables (alloc NULL where they do not fit in memory or the bits do not
 * fit: then every run reads every field) */
void vp_fs_side_bits_make(const vp_geometry *geo, vp_fs_side_bits *sb);

/* The side signatures of label voxels (a + x + off[0], j + off[1], k + off[2]), x < n, as
 * vp_levelset_get reads them, run by run of the voxels of one block: the constant fields' bits
 * from the block's table, the allocated ones' voxel by voxel. */
void vp_fs_row_side(const vp_face_geom *m, const vp_fs_side_bits *sb, int a, int n, int j, int k, uint64_t *out);

/* Bit axis of out[t] where the face from domain cell (a + t, j, k), t < len, along axis has the
 * same tissue in both cells and an equal pair of conducting cells in each of the four directions
 * of its ring (the cells beside the cell and beside its + neighbour, one tangential step over;
 * all in the domain), for the cells whose tissue conducts: vp_fg_own then finds it uncut, and
 * vp_fg_receive finds no surface to take and no interface to receive from. Row by row, each
 * axis's terms over the whole run of cells (this runs for nearly every face of the grid);
 * cond[t]: vp_fg_conducts of tissue t. */
void vp_fs_plain_row(const vp_domain *d, const uint8_t *cond, int a, int len, int j, int k, uint8_t *out);

#endif
