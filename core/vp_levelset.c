/* Narrow-band fields in 8^3 blocks: the block table, constants and allocated blocks. */
#include "vp_levelset.h"

#include <stdlib.h>
#include <string.h>

#include "vp_memory.h"

vp_status vp_levelset_init(vp_levelset *f, const int n[3], const int lo[3], const int hi[3], float outside)
{
    memset(f, 0, sizeof *f);
    f->outside = outside;
    size_t nb = 1;
    for (int a = 0; a < 3; a++) {
        f->n[a] = n[a];
        int l = lo[a] < 0 ? 0 : lo[a], h = hi[a] >= n[a] ? n[a] - 1 : hi[a];
        if (h < l) h = l - 1; /* empty along this axis */
        f->blo[a] = l >> VP_LS_LOG2;
        f->bn[a] = h < l ? 0 : (h >> VP_LS_LOG2) - f->blo[a] + 1;
        nb *= (size_t)f->bn[a];
    }
    if (nb) {
        f->idx = malloc(nb * sizeof *f->idx);
        f->cval = malloc(nb * sizeof *f->cval);
        if (!f->idx || !f->cval) {
            vp_levelset_free(f);
            return vp_error_set(VP_ERR_MEM, "level set: out of memory for %zu blocks", nb);
        }
        for (size_t t = 0; t < nb; t++) f->idx[t] = -1, f->cval[t] = outside;
    }
    return VP_OK;
}

void vp_levelset_free(vp_levelset *f)
{
    free(f->idx);
    free(f->cval);
    free(f->val);
    memset(f, 0, sizeof *f);
}

vp_status vp_levelset_copy(vp_levelset *dst, const vp_levelset *src)
{
    *dst = *src;
    dst->idx = NULL, dst->cval = NULL, dst->val = NULL;
    size_t nb = (size_t)src->bn[0] * src->bn[1] * src->bn[2];
    if (nb) {
        dst->idx = malloc(nb * sizeof *dst->idx);
        dst->cval = malloc(nb * sizeof *dst->cval);
    }
    if (src->n_alloc) dst->val = malloc(src->n_alloc * VP_LS_VOXELS * sizeof(float));
    if ((nb && (!dst->idx || !dst->cval)) || (src->n_alloc && !dst->val)) {
        vp_levelset_free(dst);
        return vp_error_set(VP_ERR_MEM, "level set: out of memory for a copy");
    }
    if (nb) {
        memcpy(dst->idx, src->idx, nb * sizeof *dst->idx);
        memcpy(dst->cval, src->cval, nb * sizeof *dst->cval);
    }
    if (src->n_alloc) memcpy(dst->val, src->val, src->n_alloc * VP_LS_VOXELS * sizeof(float));
    dst->cap = src->n_alloc;
    return VP_OK;
}

static long table_index(const vp_levelset *f, int bi, int bj, int bk)
{
    int ti = bi - f->blo[0], tj = bj - f->blo[1], tk = bk - f->blo[2];
    if ((unsigned)ti >= (unsigned)f->bn[0] || (unsigned)tj >= (unsigned)f->bn[1] || (unsigned)tk >= (unsigned)f->bn[2])
        return -1;
    return (long)((size_t)ti + (size_t)f->bn[0] * ((size_t)tj + (size_t)f->bn[1] * (size_t)tk));
}

vp_status vp_levelset_set_const(vp_levelset *f, int bi, int bj, int bk, float c)
{
    long t = table_index(f, bi, bj, bk);
    if (t < 0) return vp_error_set(VP_ERR_ARG, "level set: block (%d,%d,%d) outside the field's box", bi, bj, bk);
    f->cval[t] = c; /* an allocated block's storage stays in the pool, unused */
    f->idx[t] = -1;
    return VP_OK;
}

vp_status vp_levelset_reserve(vp_levelset *f, size_t n)
{
    if (n <= f->cap) return VP_OK;
    float *v = vp_malloc_huge(n * VP_LS_VOXELS * sizeof(float));
    if (!v) return vp_error_set(VP_ERR_MEM, "level set: out of memory for %zu blocks", n);
    if (f->n_alloc) memcpy(v, f->val, f->n_alloc * VP_LS_VOXELS * sizeof(float));
    free(f->val);
    f->val = v, f->cap = n;
    return VP_OK;
}

float *vp_levelset_alloc_block(vp_levelset *f, int bi, int bj, int bk)
{
    long t = table_index(f, bi, bj, bk);
    if (t < 0) return NULL;
    if (f->idx[t] >= 0) return f->val + (size_t)f->idx[t] * VP_LS_VOXELS;
    if (f->n_alloc == f->cap) {
        size_t cap = f->cap ? 2 * f->cap : 64;
        float *v = realloc(f->val, cap * VP_LS_VOXELS * sizeof(float));
        if (!v) return NULL;
        f->val = v, f->cap = cap;
    }
    if (f->n_alloc >= (size_t)INT32_MAX) return NULL;
    f->idx[t] = (int32_t)f->n_alloc++;
    float *b = f->val + (size_t)f->idx[t] * VP_LS_VOXELS;
    for (int q = 0; q < VP_LS_VOXELS; q++) b[q] = f->cval[t];
    return b;
}

vp_status vp_levelset_pack(vp_levelset *f)
{
    const size_t nb = (size_t)f->bn[0] * f->bn[1] * f->bn[2];
    /* the table block of each pool slot (nb: none); moving the slots in ascending order, each to
     * the first free one, never overwrites a slot still to be moved */
    size_t *owner = malloc((f->n_alloc ? f->n_alloc : 1) * sizeof *owner);
    if (!owner) return vp_error_set(VP_ERR_MEM, "level set: out of memory for packing %zu blocks", f->n_alloc);
    for (size_t q = 0; q < f->n_alloc; q++) owner[q] = nb;
    for (size_t t = 0; t < nb; t++)
        if (f->idx[t] >= 0) owner[f->idx[t]] = t;
    size_t n = 0;
    for (size_t q = 0; q < f->n_alloc; q++) {
        if (owner[q] == nb) continue;
        if (q != n) memcpy(f->val + n * VP_LS_VOXELS, f->val + q * VP_LS_VOXELS, VP_LS_VOXELS * sizeof(float));
        f->idx[owner[q]] = (int32_t)n++;
    }
    free(owner);
    f->n_alloc = n;
    if (!n) {
        free(f->val);
        f->val = NULL, f->cap = 0;
    } else if (f->cap > n) {
        float *v = realloc(f->val, n * VP_LS_VOXELS * sizeof(float));
        if (v) f->val = v, f->cap = n; /* (a failed shrink keeps the larger pool) */
    }
    return VP_OK;
}

size_t vp_levelset_bytes(const vp_levelset *f)
{
    size_t nb = (size_t)f->bn[0] * f->bn[1] * f->bn[2];
    return nb * (sizeof *f->idx + sizeof *f->cval) + f->cap * VP_LS_VOXELS * sizeof(float);
}
