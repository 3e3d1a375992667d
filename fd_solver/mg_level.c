/* Row-span storage of one grid level (see vp_mg.h): allocation, index lookup and memory
 * accounting. Only the cells between the first and last conducting cell of each x-row are
 * stored, so the body's surroundings cost nothing but the row table. */
#include <stdlib.h>
#include <string.h>

#include "vp_mg.h"

/* vp_mg_level_alloc, the cell arrays zeroed or left unset (vp_mg_level_alloc_unset) */
static vp_status level_alloc(vp_mg_level *L, const int n[3], const int32_t *a, const int32_t *len, int zero)
{
    memset(L, 0, sizeof *L);
    for (int d = 0; d < 3; d++) L->n[d] = n[d];
    L->nrow = (size_t)n[1] * (size_t)n[2];
    L->off = malloc((L->nrow + 1) * sizeof *L->off);
    L->a = malloc((L->nrow ? L->nrow : 1) * sizeof *L->a);
    if (!L->off || !L->a) goto oom;
    size_t s = 1;
    for (size_t r = 0; r < L->nrow; r++) {
        L->off[r] = s;
        L->a[r] = len[r] > 0 ? a[r] : 0;
        if (len[r] > 0) {
            s += (size_t)len[r];
            if (len[r] > L->max_span) L->max_span = len[r];
        }
    }
    L->off[L->nrow] = s;
    L->ncell = s - 1;
    for (int d = 0; d < 3; d++) {
        L->g[d] = zero ? vp_calloc_huge(L->ncell + 2, sizeof(float)) : vp_malloc_huge((L->ncell + 2) * sizeof(float));
        if (!L->g[d]) goto oom;
    }
    L->dg = zero ? vp_calloc_huge(L->ncell + 2, sizeof(float)) : vp_malloc_huge((L->ncell + 2) * sizeof(float));
    L->zeros = calloc((size_t)L->max_span + 2, sizeof(float));
    if (!L->dg || !L->zeros) goto oom;
    if (vp_mg_level_segments(L)) goto oom;
    return VP_OK;
oom:
    vp_mg_level_free(L);
    return vp_error_set(VP_ERR_MEM, "solver: out of memory for a grid level of %dx%dx%d cells", n[0], n[1], n[2]);
}

vp_status vp_mg_level_alloc(vp_mg_level *L, const int n[3], const int32_t *a, const int32_t *len)
{
    return level_alloc(L, n, a, len, 1);
}

vp_status vp_mg_level_alloc_unset(vp_mg_level *L, const int n[3], const int32_t *a, const int32_t *len)
{
    return level_alloc(L, n, a, len, 0);
}

void vp_mg_level_free(vp_mg_level *L)
{
    free(L->off);
    free(L->a);
    for (int d = 0; d < 3; d++) free(L->g[d]);
    free(L->dg);
    free(L->zeros);
    free(L->seg_off);
    free(L->seg_lo);
    free(L->seg_nb);
    free(L->z);
    free(L->b);
    free(L->z2);
    memset(L, 0, sizeof *L);
}

size_t vp_mg_level_index(const vp_mg_level *L, int i, int j, int k)
{
    if (i < 0 || j < 0 || k < 0 || i >= L->n[0] || j >= L->n[1] || k >= L->n[2]) return 0;
    size_t r = (size_t)j + (size_t)L->n[1] * (size_t)k;
    size_t len = L->off[r + 1] - L->off[r];
    long di = (long)i - L->a[r];
    if (di < 0 || (size_t)di >= len) return 0;
    return L->off[r] + (size_t)di;
}

void vp_mg_level_ijk(const vp_mg_level *L, size_t s, int ijk[3])
{
    size_t lo = 0, hi = L->nrow; /* find the last r with off[r] <= s and a non-empty row */
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (L->off[mid] <= s) lo = mid;
        else hi = mid;
    }
    while (lo + 1 < L->nrow && L->off[lo + 1] <= s) lo++;
    ijk[0] = L->a[lo] + (int)(s - L->off[lo]);
    ijk[1] = (int)(lo % (size_t)L->n[1]);
    ijk[2] = (int)(lo / (size_t)L->n[1]);
}

size_t vp_mg_level_bytes(const vp_mg_level *L, int with_vectors)
{
    size_t per = 4 * sizeof(float);
    if (with_vectors) per += sizeof(float) + sizeof(double) + (L->z2 ? sizeof(float) : 0);
    /* the row table and the segment tables (a few segments per row) */
    const size_t nseg = L->seg_off ? L->seg_off[L->nrow] : 0;
    return (L->ncell + 2) * per + (L->nrow + 1) * (sizeof(size_t) + sizeof(int32_t) + sizeof(uint32_t)) +
           (nseg + 1) * (sizeof(int32_t) + sizeof(uint8_t)) + ((size_t)L->max_span + 2) * sizeof(float);
}
