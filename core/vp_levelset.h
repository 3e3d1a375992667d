/* A narrow-band scalar field on a voxel grid (a signed-distance-like function, mm, negative
 * inside), stored as OpenVDB stores a level set: blocks of 8 x 8 x 8 voxels, each either
 * allocated (512 floats, the band around the field's levels) or a constant (the value at the
 * block's centre, which lies on the same side of every level as every voxel of the block).
 * Lookups are two loads; memory follows the band, not the box. Blocks outside the box given at
 * creation (the bounds of a structure) are the constant `outside`.
 *
 * The block layout is the OpenVDB leaf layout (8^3, index x*64 + y*8 + z is OpenVDB's; ours is
 * x fastest, i + 8*(j + 8*k)), so io/ copies leaves one to one. */
#ifndef VP_LEVELSET_H
#define VP_LEVELSET_H

#include "vp_api.h"

#include <stddef.h>
#include <stdint.h>

#include "vp_error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VP_LS_LOG2 3
#define VP_LS_DIM 8
#define VP_LS_VOXELS 512

typedef struct {
    int n[3];         /* voxels of the grid the field lives on */
    int blo[3];       /* first block of the table (block coordinates) */
    int bn[3];        /* blocks in the table per axis; blocks outside it are `outside` */
    int32_t *idx;     /* per table block: >= 0 index into val (allocated), -1: constant cval */
    float *cval;      /* per table block: the constant (when idx < 0) */
    float *val;       /* n_alloc * 512 values */
    size_t n_alloc, cap;
    float outside;    /* value beyond the table (mm), > every level */
} vp_levelset;

/* A field on an n[0] x n[1] x n[2] grid whose non-constant part lies inside the voxel box
 * [lo, hi] (inclusive; clipped to the grid); every block starts as the constant `outside`. */
VP_API vp_status vp_levelset_init(vp_levelset *f, const int n[3], const int lo[3], const int hi[3], float outside);
VP_API void vp_levelset_free(vp_levelset *f);
VP_API vp_status vp_levelset_copy(vp_levelset *dst, const vp_levelset *src);

/* Block (bi,bj,bk) in block coordinates: NULL when constant (then *c holds the constant). */
static inline const float *vp_levelset_block(const vp_levelset *f, int bi, int bj, int bk, float *c)
{
    int ti = bi - f->blo[0], tj = bj - f->blo[1], tk = bk - f->blo[2];
    if ((unsigned)ti >= (unsigned)f->bn[0] || (unsigned)tj >= (unsigned)f->bn[1] || (unsigned)tk >= (unsigned)f->bn[2]) {
        *c = f->outside;
        return NULL;
    }
    size_t t = (size_t)ti + (size_t)f->bn[0] * ((size_t)tj + (size_t)f->bn[1] * (size_t)tk);
    int32_t q = f->idx[t];
    if (q < 0) {
        *c = f->cval[t];
        return NULL;
    }
    return f->val + (size_t)q * VP_LS_VOXELS;
}

/* Value at voxel (i,j,k) (any integers: beyond the grid the nearest block's rule applies). */
static inline float vp_levelset_get(const vp_levelset *f, int i, int j, int k)
{
    float c = 0.0f;
    const float *b = vp_levelset_block(f, i >> VP_LS_LOG2, j >> VP_LS_LOG2, k >> VP_LS_LOG2, &c);
    if (!b) return c;
    return b[(i & 7) + 8 * ((j & 7) + 8 * (k & 7))];
}

/* Sets block (bi,bj,bk) to the constant c, or allocates it and returns its 512 values to fill
 * (NULL on failure or outside the table). Not thread-safe: fill blocks from one thread, or
 * allocate first and fill in parallel. */
/* Room for n allocated blocks in all (one array, with huge-page advice: a reader that knows its
 * block count avoids the doubling copies of vp_levelset_alloc_block). */
VP_API vp_status vp_levelset_reserve(vp_levelset *f, size_t n);
VP_API vp_status vp_levelset_set_const(vp_levelset *f, int bi, int bj, int bk, float c);
VP_API float *vp_levelset_alloc_block(vp_levelset *f, int bi, int bj, int bk);
/* Gives back the storage of the blocks set constant since their allocation (vp_levelset_set_const
 * keeps it) and the pool's unused room: the allocated blocks move down in their pool order and
 * the pool shrinks to them. */
VP_API vp_status vp_levelset_pack(vp_levelset *f);

/* Bytes held (table and blocks). */
VP_API size_t vp_levelset_bytes(const vp_levelset *f);

#ifdef __cplusplus
}
#endif
#endif
