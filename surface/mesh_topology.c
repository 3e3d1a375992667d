/* Edge table, face adjacency, components and node fans of a triangle mesh: the bookkeeping the
 * manifold test of the study (2.1, 3.x) needs, built with one radix sort of the half-edges. */
#include "mesh_topology.h"

#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "vp_union_find.h"

/* LSD radix on 16-bit digits, stable: equal keys keep their order, so the result is that of any
 * stable sort. Each thread counts and places a fixed chunk of the input, chunks in order, so the
 * placement is the serial one; digits that are the same in every key are skipped. */
vp_status vp_sort_keys(uint64_t *key, int64_t *val, size_t n)
{
    uint64_t any = 0, all = ~(uint64_t)0;
#pragma omp parallel for schedule(static) reduction(| : any) reduction(& : all)
    for (size_t i = 0; i < n; i++) any |= key[i], all &= key[i];
    int digit[4], nd = 0;
    for (int d = 0; d < 4; d++)
        if (((any ^ all) >> (16 * d)) & 0xffff) digit[nd++] = d;
    if (n < 2 || !nd) return VP_OK;
    int nth = 1;
#ifdef _OPENMP
    nth = n < 65536 ? 1 : omp_get_max_threads();
#endif
    uint64_t *k2 = malloc(sizeof(uint64_t) * n);
    int64_t *v2 = malloc(sizeof(int64_t) * n);
    size_t *cnt = malloc(sizeof(size_t) * 65536 * (size_t)nth);
    if (!k2 || !v2 || !cnt) {
        free(k2), free(v2), free(cnt);
        return vp_error_set(VP_ERR_MEM, "mesh: out of memory sorting edges");
    }
#pragma omp parallel num_threads(nth)
    {
        int me = 0, T = 1;
#ifdef _OPENMP
        me = omp_get_thread_num(), T = omp_get_num_threads();
#endif
        size_t a = n / (size_t)T * (size_t)me + (n % (size_t)T < (size_t)me ? n % (size_t)T : (size_t)me);
        size_t b = a + n / (size_t)T + ((size_t)me < n % (size_t)T);
        uint64_t *ks = key, *kd = k2;
        int64_t *vs = val, *vd = v2;
        size_t *c = cnt + 65536 * (size_t)me;
        for (int p = 0; p < nd; p++) {
            int sh = 16 * digit[p];
            memset(c, 0, sizeof(size_t) * 65536);
            for (size_t i = a; i < b; i++) c[(ks[i] >> sh) & 0xffff]++;
#pragma omp barrier
#pragma omp single
            {
                size_t sum = 0;
                for (int d = 0; d < 65536; d++)
                    for (int t = 0; t < T; t++) {
                        size_t x = cnt[65536 * (size_t)t + d];
                        cnt[65536 * (size_t)t + d] = sum, sum += x;
                    }
            }
            for (size_t i = a; i < b; i++) {
                size_t d = c[(ks[i] >> sh) & 0xffff]++;
                kd[d] = ks[i], vd[d] = vs[i];
            }
#pragma omp barrier
            uint64_t *kt = ks;
            int64_t *vt = vs;
            ks = kd, vs = vd, kd = kt, vd = vt;
        }
        if (nd % 2) { /* the result is in the scratch arrays */
            memcpy(key + a, k2 + a, sizeof(uint64_t) * (b - a));
            memcpy(val + a, v2 + a, sizeof(int64_t) * (b - a));
        }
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

/* A face once per node (a degenerate face has a node twice): counted, placed in face order. */
vp_status vp_node_faces(const vp_mesh *m, int32_t **start_out, int32_t **list_out)
{
    int32_t *start = calloc((size_t)m->np + 1, sizeof(int32_t));
    int32_t *list = malloc(sizeof(int32_t) * 3 * (size_t)(m->nt ? m->nt : 1));
    if (!start || !list) {
        free(start), free(list);
        return vp_error_set(VP_ERR_MEM, "mesh: out of memory");
    }
#define FIRST_OF_FACE(t, k) ((k) == 0 || ((t)[k] != (t)[(k) - 1] && ((k) < 2 || (t)[2] != (t)[0])))
    for (int32_t f = 0; f < m->nt; f++) {
        const int32_t *t = m->t + 3 * (size_t)f;
        for (int k = 0; k < 3; k++)
            if (FIRST_OF_FACE(t, k)) start[t[k] + 1]++;
    }
    for (int32_t v = 0; v < m->np; v++) start[v + 1] += start[v];
    /* start[v] as v's cursor: it ends at start[v + 1]'s value, then all move up by one */
    for (int32_t f = 0; f < m->nt; f++) {
        const int32_t *t = m->t + 3 * (size_t)f;
        for (int k = 0; k < 3; k++)
            if (FIRST_OF_FACE(t, k)) list[start[t[k]]++] = f;
    }
#undef FIRST_OF_FACE
    memmove(start + 1, start, sizeof(int32_t) * (size_t)m->np);
    start[0] = 0;
    *start_out = start, *list_out = list;
    return VP_OK;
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
            if (share) vp_uf_union(parent, (int32_t)i, (int32_t)j);
        }
    }
    int fans = 0;
    for (int i = 0; i < nf; i++) fans += vp_uf_find(parent, (int32_t)i) == i;
    return fans;
}
