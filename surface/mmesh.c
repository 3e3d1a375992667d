/* The multi-material surface (vp_mmesh): every interface once with the tissue on each side; its
 * junction structure (regular, curve and corner nodes) and each tissue's closed surface taken
 * from it. */
#include <stdlib.h>
#include <string.h>

#include "mesh_topology.h"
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

/* Junction edges: sorted half-edges by undirected edge; an edge is regular when it has exactly two
 * half-edges running opposite ways on faces with the same ordered side pair. */
vp_status vp_mmesh_edges(const vp_mmesh *mm, uint64_t **keys_out, uint8_t **junction_out, size_t *n_out)
{
    const vp_mesh *m = &mm->m;
    size_t n = 3 * (size_t)m->nt;
    uint64_t *key = malloc(sizeof(uint64_t) * (n ? n : 1));
    int64_t *he = malloc(sizeof(int64_t) * (n ? n : 1));
    if (!key || !he) {
        free(key), free(he);
        return vp_error_set(VP_ERR_MEM, "surface: out of memory");
    }
    for (size_t h = 0; h < n; h++) {
        int32_t a = m->t[h], b = m->t[3 * (h / 3) + (h % 3 + 1) % 3];
        key[h] = a < b ? (uint64_t)(uint32_t)a << 32 | (uint32_t)b : (uint64_t)(uint32_t)b << 32 | (uint32_t)a;
        he[h] = (int64_t)h;
    }
    vp_status s = vp_sort_keys(key, he, n);
    uint8_t *junc = s ? NULL : malloc(n ? n : 1);
    if (!s && !junc) s = vp_error_set(VP_ERR_MEM, "surface: out of memory");
    size_t w = 0;
    for (size_t i = 0; !s && i < n;) {
        size_t j = i;
        while (j < n && key[j] == key[i]) j++;
        int regular = 0;
        if (j - i == 2) {
            int64_t h0 = he[i], h1 = he[i + 1], f0 = h0 / 3, f1 = h1 / 3;
            regular = m->t[h0] != m->t[h1] && mm->side[2 * f0] == mm->side[2 * f1] &&
                      mm->side[2 * f0 + 1] == mm->side[2 * f1 + 1];
        }
        key[w] = key[i], junc[w++] = (uint8_t)!regular;
        i = j;
    }
    free(he);
    if (s) {
        free(key), free(junc);
        return s;
    }
    *keys_out = key, *junction_out = junc, *n_out = w;
    return VP_OK;
}

vp_status vp_mmesh_node_kinds(const vp_mmesh *mm, uint8_t *kind)
{
    uint64_t *key;
    uint8_t *junc;
    size_t ne;
    vp_status s = vp_mmesh_edges(mm, &key, &junc, &ne);
    if (s) return s;
    int32_t *nj = calloc((size_t)(mm->m.np ? mm->m.np : 1), sizeof(int32_t));
    if (!nj) s = vp_error_set(VP_ERR_MEM, "surface: out of memory");
    for (size_t e = 0; !s && e < ne; e++)
        if (junc[e]) nj[key[e] >> 32]++, nj[key[e] & 0xffffffffu]++;
    for (int32_t v = 0; !s && v < mm->m.np; v++)
        kind[v] = nj[v] == 0 ? VP_MM_REGULAR : nj[v] == 2 ? VP_MM_CURVE : VP_MM_CORNER;
    free(nj), free(key), free(junc);
    return s;
}
