/* Edge table, face adjacency, components and node fans of a triangle mesh: the bookkeeping the
 * manifold test of the study (2.1, 3.x) needs, built with one radix sort of the half-edges. */
#include "mesh_topology.h"

#include <stdlib.h>
#include <string.h>

vp_status vp_sort_keys(uint64_t *key, int64_t *val, size_t n)
{
    uint64_t *k2 = malloc(sizeof(uint64_t) * (n ? n : 1));
    int64_t *v2 = malloc(sizeof(int64_t) * (n ? n : 1));
    size_t *cnt = malloc(sizeof(size_t) * 65536);
    if (!k2 || !v2 || !cnt) {
        free(k2), free(v2), free(cnt);
        return vp_error_set(VP_ERR_MEM, "mesh: out of memory sorting edges");
    }
    uint64_t all = 0;
    for (size_t i = 0; i < n; i++) all |= key[i];
    for (int pass = 0; pass < 4; pass++) {
        int sh = 16 * pass;
        if (!((all >> sh) & 0xffff)) continue;
        memset(cnt, 0, sizeof(size_t) * 65536);
        for (size_t i = 0; i < n; i++) cnt[(key[i] >> sh) & 0xffff]++;
        size_t sum = 0;
        for (int d = 0; d < 65536; d++) {
            size_t c = cnt[d];
            cnt[d] = sum, sum += c;
        }
        for (size_t i = 0; i < n; i++) {
            size_t d = cnt[(key[i] >> sh) & 0xffff]++;
            k2[d] = key[i], v2[d] = val[i];
        }
        memcpy(key, k2, sizeof(uint64_t) * n);
        memcpy(val, v2, sizeof(int64_t) * n);
    }
    free(k2), free(v2), free(cnt);
    return VP_OK;
}

static uint64_t edge_key(int32_t a, int32_t b)
{
    return a < b ? ((uint64_t)(uint32_t)a << 32) | (uint32_t)b : ((uint64_t)(uint32_t)b << 32) | (uint32_t)a;
}

vp_status vp_topo_build(const vp_mesh *m, vp_topo *T)
{
    memset(T, 0, sizeof *T);
    size_t n = 3 * (size_t)m->nt;
    T->key = malloc(sizeof(uint64_t) * (n ? n : 1));
    T->he_sorted = malloc(sizeof(int64_t) * (n ? n : 1));
    T->adj = malloc(sizeof(int32_t) * (n ? n : 1));
    if (!T->key || !T->he_sorted || !T->adj) {
        vp_topo_free(T);
        return vp_error_set(VP_ERR_MEM, "mesh: out of memory building edges");
    }
    for (size_t h = 0; h < n; h++) {
        const int32_t *t = m->t + 3 * (h / 3);
        T->key[h] = edge_key(t[h % 3], t[(h % 3 + 1) % 3]);
        T->he_sorted[h] = (int64_t)h;
    }
    vp_status s = vp_sort_keys(T->key, T->he_sorted, n);
    if (s) {
        vp_topo_free(T);
        return s;
    }
    for (size_t i = 0; i < n;) {
        size_t j = i;
        while (j < n && T->key[j] == T->key[i]) j++;
        size_t c = j - i;
        T->n_edges++;
        if (c == 1) {
            T->n_boundary++;
            T->adj[T->he_sorted[i]] = -1;
        } else if (c == 2) {
            int64_t h0 = T->he_sorted[i], h1 = T->he_sorted[i + 1];
            T->adj[h0] = (int32_t)(h1 / 3), T->adj[h1] = (int32_t)(h0 / 3);
            int32_t a0 = m->t[3 * (h0 / 3) + h0 % 3], a1 = m->t[3 * (h1 / 3) + h1 % 3];
            if (a0 == a1) T->n_inconsistent++;
        } else {
            T->n_nonmanifold++;
            for (size_t q = i; q < j; q++) T->adj[T->he_sorted[q]] = -2;
        }
        i = j;
    }
    return VP_OK;
}

void vp_topo_free(vp_topo *T)
{
    free(T->key), free(T->he_sorted), free(T->adj);
    memset(T, 0, sizeof *T);
}

vp_status vp_topo_components(const vp_mesh *m, const vp_topo *T, int32_t **comp_out, int *n_out)
{
    int32_t *comp = malloc(sizeof(int32_t) * (size_t)(m->nt ? m->nt : 1));
    int32_t *stack = malloc(sizeof(int32_t) * (size_t)(m->nt ? m->nt : 1));
    if (!comp || !stack) {
        free(comp), free(stack);
        return vp_error_set(VP_ERR_MEM, "mesh: out of memory");
    }
    for (int32_t f = 0; f < m->nt; f++) comp[f] = -1;
    int nc = 0;
    for (int32_t f = 0; f < m->nt; f++) {
        if (comp[f] >= 0) continue;
        int32_t sp = 0;
        stack[sp++] = f, comp[f] = nc;
        while (sp) {
            int32_t g = stack[--sp];
            for (int k = 0; k < 3; k++) {
                int32_t h = T->adj[3 * (size_t)g + k];
                if (h >= 0 && comp[h] < 0) comp[h] = nc, stack[sp++] = h;
            }
        }
        nc++;
    }
    free(stack);
    *comp_out = comp, *n_out = nc;
    return VP_OK;
}

vp_status vp_node_faces(const vp_mesh *m, int32_t **start_out, int32_t **list_out)
{
    int32_t *start = calloc((size_t)m->np + 1, sizeof(int32_t));
    int32_t *list = malloc(sizeof(int32_t) * 3 * (size_t)(m->nt ? m->nt : 1));
    if (!start || !list) {
        free(start), free(list);
        return vp_error_set(VP_ERR_MEM, "mesh: out of memory");
    }
    for (size_t i = 0; i < 3 * (size_t)m->nt; i++) start[m->t[i] + 1]++;
    for (int32_t v = 0; v < m->np; v++) start[v + 1] += start[v];
    int32_t *fill = malloc(sizeof(int32_t) * (size_t)(m->np ? m->np : 1));
    if (!fill) {
        free(start), free(list);
        return vp_error_set(VP_ERR_MEM, "mesh: out of memory");
    }
    memcpy(fill, start, sizeof(int32_t) * (size_t)m->np);
    for (int32_t f = 0; f < m->nt; f++)
        for (int k = 0; k < 3; k++) {
            int32_t v = m->t[3 * (size_t)f + k];
            if (k > 0 && v == m->t[3 * (size_t)f + k - 1]) continue;
            if (k == 2 && v == m->t[3 * (size_t)f]) continue;
            list[fill[v]++] = f;
        }
    /* degenerate faces listed once: compact */
    int32_t w = 0;
    for (int32_t v = 0; v < m->np; v++) {
        int32_t a = start[v], b = fill[v];
        start[v] = w;
        for (int32_t q = a; q < b; q++) list[w++] = list[q];
    }
    start[m->np] = w;
    free(fill);
    *start_out = start, *list_out = list;
    return VP_OK;
}

static int32_t uf_find(int32_t *p, int32_t x)
{
    while (p[x] != x) x = p[x] = p[p[x]];
    return x;
}

int vp_node_fans(const vp_mesh *m, int32_t v, const int32_t *faces, int nf, int32_t *scratch)
{
    /* union the faces that share an edge through v: faces i and j share (v, w) */
    int32_t *parent = scratch;
    for (int i = 0; i < nf; i++) parent[i] = i;
    for (int i = 0; i < nf; i++) {
        const int32_t *ti = m->t + 3 * (size_t)faces[i];
        for (int j = i + 1; j < nf; j++) {
            const int32_t *tj = m->t + 3 * (size_t)faces[j];
            int share = 0;
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++)
                    if (ti[a] == tj[b] && ti[a] != v) share = 1;
            if (share) {
                int32_t ri = uf_find(parent, i), rj = uf_find(parent, j);
                if (ri != rj) parent[ri] = rj;
            }
        }
    }
    int fans = 0;
    for (int i = 0; i < nf; i++) fans += uf_find(parent, i) == i;
    return fans;
}
