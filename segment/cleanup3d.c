/* 3D connected components of equal labels (6-connectivity, union-find with path halving) for
 * small-component removal and keep-largest-component, and neighbour filling of what is removed. */
#include "vp_cleanup3d.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "vp_seg2d.h"
#include "vp_union_find.h"

vp_status vp_seg_cleanup3d(vp_labels *v, long min_voxels, const uint16_t *keep_largest, int n_keep)
{
    const vp_grid *g = &v->grid;
    size_t n = vp_grid_count(g), sx = 1, sy = (size_t)g->nx, sz = (size_t)g->nx * g->ny;
    if (n > 0xFFFFFFF0u) return vp_error_set(VP_ERR_MEM, "3D clean-up: volume too large (%zu voxels)", n);
    uint32_t *p = malloc(n * sizeof *p);
    uint32_t *size = calloc(n, sizeof *size);
    uint8_t *keep_id = calloc(65536, 1);
    if (!p || !size || !keep_id) {
        free(p), free(size), free(keep_id);
        return vp_error_set(VP_ERR_MEM, "3D clean-up: out of memory");
    }
    for (int i = 0; i < n_keep; i++) keep_id[keep_largest[i]] = 1;
    uint16_t *L = v->labels;
    for (size_t i = 0; i < n; i++) p[i] = (uint32_t)i;
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++)
            for (int i = 0; i < g->nx; i++) {
                size_t q = i * sx + j * sy + k * sz;
                if (i && L[q - sx] == L[q]) vp_uf_union(p, (uint32_t)q, (uint32_t)(q - sx));
                if (j && L[q - sy] == L[q]) vp_uf_union(p, (uint32_t)q, (uint32_t)(q - sy));
                if (k && L[q - sz] == L[q]) vp_uf_union(p, (uint32_t)q, (uint32_t)(q - sz));
            }
    for (size_t i = 0; i < n; i++) size[vp_uf_find(p, (uint32_t)i)]++;
    /* The root of the largest component of each kept tissue (voxel 0 is always a root). */
    uint32_t *best = malloc(65536 * sizeof *best);
    uint8_t *drop = calloc(n, 1);
    if (!best || !drop) {
        free(best), free(drop), free(p), free(size), free(keep_id);
        return vp_error_set(VP_ERR_MEM, "3D clean-up: out of memory");
    }
    for (int id = 0; id < 65536; id++) best[id] = UINT32_MAX;
    for (size_t i = 0; i < n; i++)
        if (p[i] == i && keep_id[L[i]] && (best[L[i]] == UINT32_MAX || size[i] > size[best[L[i]]]))
            best[L[i]] = (uint32_t)i;
    long removed = 0;
    for (size_t i = 0; i < n; i++) {
        uint32_t r = vp_uf_find(p, (uint32_t)i);
        if ((long)size[r] < min_voxels || (keep_id[L[i]] && r != best[L[i]])) drop[i] = 1, removed++;
    }
    for (size_t i = 0; i < n; i++)
        if (drop[i]) L[i] = VP_SEG_UNSET;
    free(best), free(drop), free(keep_id), free(size), free(p);
    /* Fill removed voxels layer by layer from decided 6-neighbours (majority). */
    while (removed > 0) {
        long changed = 0;
        uint16_t *nl = malloc(n * sizeof *nl);
        if (!nl) return vp_error_set(VP_ERR_MEM, "3D clean-up: out of memory");
        memcpy(nl, L, n * sizeof *nl);
        for (int k = 0; k < g->nz; k++)
            for (int j = 0; j < g->ny; j++)
                for (int i = 0; i < g->nx; i++) {
                    size_t q = i * sx + j * sy + k * sz;
                    if (L[q] != VP_SEG_UNSET) continue;
                    uint16_t c[6];
                    int m = 0;
                    if (i) c[m++] = L[q - sx];
                    if (i + 1 < g->nx) c[m++] = L[q + sx];
                    if (j) c[m++] = L[q - sy];
                    if (j + 1 < g->ny) c[m++] = L[q + sy];
                    if (k) c[m++] = L[q - sz];
                    if (k + 1 < g->nz) c[m++] = L[q + sz];
                    int bestc = 0;
                    uint16_t bl = VP_SEG_UNSET;
                    for (int a = 0; a < m; a++) {
                        if (c[a] == VP_SEG_UNSET) continue;
                        int cnt = 0;
                        for (int b = 0; b < m; b++) cnt += c[b] == c[a];
                        if (cnt > bestc) bestc = cnt, bl = c[a];
                    }
                    if (bl != VP_SEG_UNSET) nl[q] = bl, changed++;
                }
        memcpy(L, nl, n * sizeof *nl);
        free(nl);
        removed -= changed;
        if (!changed) { /* nothing decided anywhere near: outside */
            for (size_t i = 0; i < n; i++)
                if (L[i] == VP_SEG_UNSET) L[i] = 0;
            break;
        }
    }
    return VP_OK;
}
