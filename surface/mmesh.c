/* The multi-material surface (vp_mmesh): every interface once with the tissue on each side; its
 * junction structure (regular, curve and corner nodes) and each tissue's closed surface taken
 * from it. */
#include <stdlib.h>
#include <string.h>

#include "mesh_topology.h"
#include "vp_memory.h"
#include "vp_surface.h"

void vp_mmesh_init(vp_mmesh *mm)
{
    vp_mesh_init(&mm->m);
    mm->side = NULL;
}

void vp_mmesh_free(vp_mmesh *mm)
{
    vp_mesh_free(&mm->m);
    free(mm->side);
    mm->side = NULL;
}

vp_status vp_mmesh_tissue(const vp_mmesh *mm, uint16_t id, vp_mesh *out)
{
    vp_mesh_init(out);
    const vp_mesh *m = &mm->m;
    int32_t nt = 0, np = 0;
    int32_t *map = malloc(sizeof(int32_t) * (size_t)(m->np ? m->np : 1));
    if (!map) return vp_error_set(VP_ERR_MEM, "surface: out of memory");
    for (int32_t v = 0; v < m->np; v++) map[v] = -1;
    for (int32_t f = 0; f < m->nt; f++)
        if (mm->side[2 * (size_t)f] == id || mm->side[2 * (size_t)f + 1] == id) {
            nt++;
            for (int k = 0; k < 3; k++)
                if (map[m->t[3 * (size_t)f + k]] < 0) map[m->t[3 * (size_t)f + k]] = np++;
        }
    vp_status s = nt ? vp_mesh_alloc(out, np, nt, 1) : VP_OK;
    if (!s && nt) {
        for (int32_t v = 0; v < m->np; v++)
            if (map[v] >= 0) memcpy(out->P + 3 * (size_t)map[v], m->P + 3 * (size_t)v, sizeof(double) * 3);
        int32_t w = 0;
        for (int32_t f = 0; f < m->nt; f++) {
            const int32_t *t = m->t + 3 * (size_t)f;
            int back = mm->side[2 * (size_t)f] == id;
            if (!back && mm->side[2 * (size_t)f + 1] != id) continue;
            int32_t *o = out->t + 3 * (size_t)w;
            /* the tissue in front sees the face from behind: reversed */
            o[0] = map[t[0]], o[1] = map[t[back ? 1 : 2]], o[2] = map[t[back ? 2 : 1]];
            out->tissue[w++] = id;
        }
    }
    free(map);
    return s;
}

/* The half-edges grouped by their lower node (counted, then placed), each group sorted by the upper
 * node: he[start[v] .. start[v + 1]) holds upper << 32 | half-edge for lower node v. */
static vp_status edge_groups(const vp_mesh *m, uint32_t **start_out, uint64_t **he_out)
{
    size_t n = 3 * (size_t)m->nt, np = (size_t)m->np;
    if (n > UINT32_MAX) return vp_error_set(VP_ERR_ARG, "surface: too many faces (%zu half-edges)", n);
    uint32_t *start = vp_calloc_huge(np + 1, sizeof(uint32_t));
    uint64_t *he = vp_malloc_huge(sizeof(uint64_t) * (n ? n : 1)); /* upper node << 32 | half-edge */
    if (!start || !he) {
        free(start), free(he);
        return vp_error_set(VP_ERR_MEM, "surface: out of memory");
    }
#define LOWER(h) (m->t[h] < m->t[3 * ((h) / 3) + ((h) % 3 + 1) % 3] ? m->t[h] : m->t[3 * ((h) / 3) + ((h) % 3 + 1) % 3])
#define UPPER(h) (m->t[h] < m->t[3 * ((h) / 3) + ((h) % 3 + 1) % 3] ? m->t[3 * ((h) / 3) + ((h) % 3 + 1) % 3] : m->t[h])
#pragma omp parallel for schedule(static)
    for (size_t h = 0; h < n; h++) {
#pragma omp atomic
        start[LOWER(h) + 1]++;
    }
    for (size_t v = 0; v < np; v++) start[v + 1] += start[v];
    /* start[v] as v's cursor (it ends at v + 1's start), then all move up by one */
#pragma omp parallel for schedule(static)
    for (size_t h = 0; h < n; h++) {
        uint32_t at;
#pragma omp atomic capture
        at = start[LOWER(h)]++;
        he[at] = (uint64_t)(uint32_t)UPPER(h) << 32 | (uint64_t)h;
    }
#undef LOWER
#undef UPPER
    memmove(start + 1, start, sizeof(uint32_t) * np);
    start[0] = 0;
    /* each group in order (the half-edges are unique) */
#pragma omp parallel for schedule(dynamic, 4096)
    for (size_t v = 0; v < np; v++) {
        uint64_t *g = he + start[v];
        size_t c = start[v + 1] - start[v];
        for (size_t i = 1; i < c; i++) {
            uint64_t x = g[i];
            size_t j = i;
            for (; j > 0 && g[j - 1] > x; j--) g[j] = g[j - 1];
            g[j] = x;
        }
    }
    *start_out = start, *he_out = he;
    return VP_OK;
}

/* The end of the run of one upper node that starts at g[i] (a group's runs are its edges). */
static size_t run_end(const uint64_t *g, size_t c, size_t i)
{
    size_t j = i;
    while (j < c && g[j] >> 32 == g[i] >> 32) j++;
    return j;
}

/* Whether the edge whose half-edges are g[0..c) (one group's run of one upper node) is a junction:
 * an edge is regular when it has exactly two half-edges running opposite ways on faces with the
 * same ordered side pair. */
static int run_junction(const vp_mmesh *mm, const uint64_t *g, size_t c)
{
    if (c != 2) return 1;
    uint32_t h0 = (uint32_t)g[0], h1 = (uint32_t)g[1], f0 = h0 / 3, f1 = h1 / 3;
    return !(mm->m.t[h0] != mm->m.t[h1] && mm->side[2 * (size_t)f0] == mm->side[2 * (size_t)f1] &&
             mm->side[2 * (size_t)f0 + 1] == mm->side[2 * (size_t)f1 + 1]);
}

/* Junction edges, from the sorted groups: their number per node, then the edges. */
vp_status vp_mmesh_edges(const vp_mmesh *mm, uint64_t **keys_out, uint8_t **junction_out, size_t *n_out)
{
    size_t np = (size_t)mm->m.np;
    uint32_t *start, *ne = vp_calloc_huge(np + 1, sizeof(uint32_t));
    uint64_t *he;
    vp_status s = ne ? edge_groups(&mm->m, &start, &he) : vp_error_set(VP_ERR_MEM, "surface: out of memory");
    if (s) {
        free(ne);
        return s;
    }
#pragma omp parallel for schedule(dynamic, 4096)
    for (size_t v = 0; v < np; v++) {
        const uint64_t *g = he + start[v];
        size_t c = start[v + 1] - start[v];
        for (size_t i = 0; i < c; i = run_end(g, c, i)) ne[v + 1]++;
    }
    for (size_t v = 0; v < np; v++) ne[v + 1] += ne[v];
    size_t w = ne[np];
    uint64_t *key = vp_malloc_huge(sizeof(uint64_t) * (w ? w : 1));
    uint8_t *junc = vp_malloc_huge(w ? w : 1);
    if (!key || !junc) {
        free(start), free(ne), free(he), free(key), free(junc);
        return vp_error_set(VP_ERR_MEM, "surface: out of memory");
    }
#pragma omp parallel for schedule(dynamic, 4096)
    for (size_t v = 0; v < np; v++) {
        const uint64_t *g = he + start[v];
        size_t c = start[v + 1] - start[v], o = ne[v];
        for (size_t i = 0, j; i < c; i = j) {
            j = run_end(g, c, i);
            key[o] = (uint64_t)v << 32 | g[i] >> 32, junc[o++] = (uint8_t)run_junction(mm, g + i, j - i);
        }
    }
    free(start), free(ne), free(he);
    *keys_out = key, *junction_out = junc, *n_out = w;
    return VP_OK;
}

/* The kinds from the junction edges at each node, counted straight from the groups: no edge list
 * (at 1 mm, 23 M edges: writing them was a third of the time). A junction edge's lower node counts
 * it in its own group; its upper node's count is taken in a second sweep of the marks (atomic
 * increments: junction edges are few). */
vp_status vp_mmesh_node_kinds(const vp_mmesh *mm, uint8_t *kind)
{
    size_t np = (size_t)mm->m.np, n = 3 * (size_t)mm->m.nt;
    uint32_t *start;
    uint64_t *he;
    int32_t *nj = vp_calloc_huge(np ? np : 1, sizeof(int32_t));
    vp_status s = nj ? edge_groups(&mm->m, &start, &he) : vp_error_set(VP_ERR_MEM, "surface: out of memory");
    if (s) {
        free(nj);
        return s;
    }
    const uint64_t mark = (uint64_t)1 << 63; /* on a junction edge's first half-edge (upper nodes < 2^31) */
#pragma omp parallel for schedule(dynamic, 4096)
    for (size_t v = 0; v < np; v++) {
        uint64_t *g = he + start[v];
        size_t c = start[v + 1] - start[v];
        for (size_t i = 0, j; i < c; i = j) {
            j = run_end(g, c, i);
            if (run_junction(mm, g + i, j - i)) nj[v]++, g[i] |= mark;
        }
    }
#pragma omp parallel for schedule(static)
    for (size_t i = 0; i < n; i++)
        if (he[i] & mark) {
#pragma omp atomic
            nj[(he[i] & ~mark) >> 32]++;
        }
#pragma omp parallel for schedule(static)
    for (size_t v = 0; v < np; v++) kind[v] = nj[v] == 0 ? VP_MM_REGULAR : nj[v] == 2 ? VP_MM_CURVE : VP_MM_CORNER;
    free(nj), free(start), free(he);
    return VP_OK;
}
