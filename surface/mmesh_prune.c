/* Healing at the label level, before the multi-material extraction: components of a tissue smaller
 * than a fraction of its largest component are given to the tissue that borders them most, so the
 * "drop small components" of mesh healing keeps every interface shared. Components are taken in
 * the 14-neighbourhood of the Kuhn split (the 6 axis neighbours, one diagonal per face and the main
 * diagonal), which is exactly how marching tetrahedra connects a tissue's voxels. */
#include <stdlib.h>
#include <string.h>

#include "vp_surface.h"

static const int nb14[14][3] = {{1, 0, 0},  {-1, 0, 0},  {0, 1, 0},  {0, -1, 0}, {0, 0, 1},  {0, 0, -1},  {1, 1, 0},
                                {-1, -1, 0}, {1, 0, 1},  {-1, 0, -1}, {0, 1, 1},  {0, -1, -1}, {1, 1, 1}, {-1, -1, -1}};

typedef struct {
    uint16_t label;
    int64_t size;
} comp_info;

vp_status vp_surface_prune_labels(uint16_t *ids, const vp_grid *g, double min_frac, int64_t *moved_voxels)
{
    size_t n = vp_grid_count(g);
    int32_t *comp = malloc(sizeof(int32_t) * n);
    int64_t *queue = malloc(sizeof(int64_t) * n);
    comp_info *C = NULL;
    int64_t nc = 0, cap = 0, moved = 0;
    vp_status s = comp && queue ? VP_OK : vp_error_set(VP_ERR_MEM, "surface: out of memory");
    for (size_t i = 0; !s && i < n; i++) comp[i] = -1;
    /* components of every tissue (the background, id 0, is left alone) */
    for (size_t seed = 0; !s && seed < n; seed++) {
        if (comp[seed] >= 0 || ids[seed] == 0) continue;
        if (nc == cap) {
            cap = cap ? 2 * cap : 1024;
            comp_info *c2 = realloc(C, sizeof(comp_info) * (size_t)cap);
            if (!c2) {
                s = vp_error_set(VP_ERR_MEM, "surface: out of memory");
                break;
            }
            C = c2;
        }
        uint16_t lab = ids[seed];
        int64_t head = 0, tail = 0;
        queue[tail++] = (int64_t)seed, comp[seed] = (int32_t)nc;
        while (head < tail) {
            int64_t v = queue[head++];
            int i = (int)(v % g->nx), j = (int)(v / g->nx % g->ny), k = (int)(v / ((int64_t)g->nx * g->ny));
            for (int q = 0; q < 14; q++) {
                int x = i + nb14[q][0], y = j + nb14[q][1], z = k + nb14[q][2];
                if (x < 0 || y < 0 || z < 0 || x >= g->nx || y >= g->ny || z >= g->nz) continue;
                size_t w = vp_grid_index(g, x, y, z);
                if (comp[w] < 0 && ids[w] == lab) comp[w] = (int32_t)nc, queue[tail++] = (int64_t)w;
            }
        }
        C[nc].label = lab, C[nc].size = tail, nc++;
    }
    int64_t *largest = s ? NULL : calloc(65536, sizeof(int64_t));
    if (!s && !largest) s = vp_error_set(VP_ERR_MEM, "surface: out of memory");
    for (int64_t c = 0; !s && c < nc; c++)
        if (C[c].size > largest[C[c].label]) largest[C[c].label] = C[c].size;
    /* each small component goes to the label that borders it most (voxels were queued by component) */
    uint8_t *done = s ? NULL : calloc((size_t)(nc ? nc : 1), 1);
    if (!s && !done) s = vp_error_set(VP_ERR_MEM, "surface: out of memory");
    for (size_t seed = 0; !s && seed < n; seed++) {
        int32_t c = comp[seed];
        if (c < 0 || done[c] || (double)C[c].size >= min_frac * (double)largest[C[c].label]) continue;
        done[c] = 1;
        int64_t head = 0, tail = 0;
        queue[tail++] = (int64_t)seed;
        comp[seed] = -2 - c; /* visited */
        uint16_t cand[64];
        int64_t votes[64];
        int nv = 0;
        while (head < tail) {
            int64_t v = queue[head++];
            int i = (int)(v % g->nx), j = (int)(v / g->nx % g->ny), k = (int)(v / ((int64_t)g->nx * g->ny));
            for (int q = 0; q < 14; q++) {
                int x = i + nb14[q][0], y = j + nb14[q][1], z = k + nb14[q][2];
                uint16_t other = 0;
                if (x >= 0 && y >= 0 && z >= 0 && x < g->nx && y < g->ny && z < g->nz) {
                    size_t w = vp_grid_index(g, x, y, z);
                    if (comp[w] == c) {
                        comp[w] = -2 - c, queue[tail++] = (int64_t)w;
                        continue;
                    }
                    if (comp[w] == -2 - c) continue;
                    other = ids[w];
                }
                int a = 0;
                while (a < nv && cand[a] != other) a++;
                if (a == nv && nv < 64) cand[nv] = other, votes[nv++] = 0;
                if (a < nv) votes[a]++;
            }
        }
        int best = 0;
        for (int a = 1; a < nv; a++)
            if (votes[a] > votes[best]) best = a;
        for (int64_t q = 0; q < tail && nv; q++) ids[queue[q]] = cand[best];
        moved += tail;
    }
    free(done), free(largest), free(C), free(comp), free(queue);
    if (moved_voxels) *moved_voxels = moved;
    return s;
}
