/* core/vp_union_find.h against breadth-first search: random graphs in each index type, the same
 * components, and each component's root its smallest element whatever the order of the unions. */
#include <stdint.h>
#include <stdlib.h>

#include "vp_test.h"
#include "vp_union_find.h"

enum { N = 2000, E = 1500 };

/* Components by breadth-first search over the edge list (an oracle that shares no code with the
 * union-find): comp[i] = the smallest node of i's component. */
static void bfs_components(const int *ea, const int *eb, int ne, int *comp)
{
    int *deg = calloc(N + 1, sizeof(int)), *adj = malloc(sizeof(int) * 2 * ne), *q = malloc(sizeof(int) * N);
    for (int e = 0; e < ne; e++) deg[ea[e] + 1]++, deg[eb[e] + 1]++;
    for (int i = 0; i < N; i++) deg[i + 1] += deg[i];
    int *fill = calloc(N, sizeof(int));
    for (int e = 0; e < ne; e++) adj[deg[ea[e]] + fill[ea[e]]++] = eb[e], adj[deg[eb[e]] + fill[eb[e]]++] = ea[e];
    for (int i = 0; i < N; i++) comp[i] = -1;
    for (int s = 0; s < N; s++) {
        if (comp[s] >= 0) continue;
        int h = 0, t = 0;
        q[t++] = s, comp[s] = s; /* s is the smallest unvisited node, so the component's smallest */
        while (h < t)
            for (int k = deg[q[h]], x = q[h++]; k < deg[x + 1]; k++)
                if (comp[adj[k]] < 0) comp[adj[k]] = s, q[t++] = adj[k];
    }
    free(deg), free(adj), free(q), free(fill);
}

int main(void)
{
    int ea[E], eb[E], comp[N];
    int32_t *p32 = malloc(sizeof(int32_t) * N);
    uint32_t *pu = malloc(sizeof(uint32_t) * N);
    int64_t *p64 = malloc(sizeof(int64_t) * N);
    srand(5);
    for (int trial = 0; trial < 20; trial++) {
        int ne = rand() % E;
        for (int e = 0; e < ne; e++) ea[e] = rand() % N, eb[e] = rand() % N;
        bfs_components(ea, eb, ne, comp);
        for (int i = 0; i < N; i++) p32[i] = i, pu[i] = (uint32_t)i, p64[i] = i;
        for (int e = 0; e < ne; e++) {
            vp_uf_union(p32, (int32_t)ea[e], (int32_t)eb[e]);
            vp_uf_union(pu, (uint32_t)eb[e], (uint32_t)ea[e]); /* the other way round: the same roots */
            vp_uf_union(p64, (int64_t)ea[e], (int64_t)eb[e]);
        }
        int wrong = 0, roots = 0, comps = 0;
        for (int i = 0; i < N; i++) {
            wrong += vp_uf_find(p32, (int32_t)i) != comp[i];
            wrong += vp_uf_find(pu, (uint32_t)i) != (uint32_t)comp[i];
            wrong += vp_uf_find(p64, (int64_t)i) != comp[i];
            roots += p32[i] == i, comps += comp[i] == i;
        }
        if (trial == 0) fprintf(stderr, "%d edges: %d components, %d roots, %d wrong\n", ne, comps, roots, wrong);
        VP_CHECK(wrong == 0);
        VP_CHECK(roots == comps);
    }
    free(p32), free(pu), free(p64);
    VP_TEST_END();
}
