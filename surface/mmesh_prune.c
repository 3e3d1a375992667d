/* Healing at the label level, before the multi-material extraction: components of a tissue smaller
 * than a fraction of its largest component are given to the tissue that borders them most, so the
 * "drop small components" of mesh healing keeps every interface shared. Components are taken in
 * the 14-neighbourhood of the Kuhn split (the 6 axis neighbours, one diagonal per face and the main
 * diagonal), which is exactly how marching tetrahedra connects a tissue's voxels. The components
 * are found on runs of equal voxels along x with union-find (run-based connected-component
 * labelling, e.g. He, Chao & Suzuki, IEEE TIP 2008); only the small ones are walked voxel by voxel. */
#include <stdlib.h>
#include <string.h>

#include "vp_memory.h"
#include "vp_surface.h"
#include "vp_union_find.h"

static const int nb14[14][3] = {{1, 0, 0},  {-1, 0, 0},  {0, 1, 0},  {0, -1, 0}, {0, 0, 1},  {0, 0, -1},  {1, 1, 0},
                                {-1, -1, 0}, {1, 0, 1},  {-1, 0, -1}, {0, 1, 1},  {0, -1, -1}, {1, 1, 1}, {-1, -1, -1}};

/* A run of one non-zero id along x in one row (row = j + ny k). The runs' union-find is an array
 * beside them (core/vp_union_find.h): a root is its component's first run in raster order. */
typedef struct {
    int32_t x0, x1; /* inclusive */
} run;

/* Voxel states of the walk over small components, in an open-addressing set (they are few). */
typedef struct {
    int64_t *key; /* voxel index, -1 empty */
    uint8_t *val; /* 1: in the component being walked, 2: given away already */
    size_t cap, n;
} voxel_set;

static size_t vs_slot(const voxel_set *v, int64_t key)
{
    size_t s = (size_t)(((uint64_t)key * 0x9e3779b97f4a7c15ull) >> 17) & (v->cap - 1);
    while (v->key[s] >= 0 && v->key[s] != key) s = (s + 1) & (v->cap - 1);
    return s;
}

static uint8_t vs_get(const voxel_set *v, int64_t key)
{
    size_t s = vs_slot(v, key);
    return v->key[s] == key ? v->val[s] : 0;
}

static int vs_put(voxel_set *v, int64_t key, uint8_t val)
{
    if (2 * (v->n + 1) > v->cap) {
        voxel_set w = {malloc(sizeof(int64_t) * 2 * v->cap), malloc(2 * v->cap), 2 * v->cap, 0};
        if (!w.key || !w.val) {
            free(w.key), free(w.val);
            return -1;
        }
        memset(w.key, 0xff, sizeof(int64_t) * w.cap);
        for (size_t i = 0; i < v->cap; i++)
            if (v->key[i] >= 0) {
                size_t s = vs_slot(&w, v->key[i]);
                w.key[s] = v->key[i], w.val[s] = v->val[i], w.n++;
            }
        free(v->key), free(v->val);
        *v = w;
    }
    size_t s = vs_slot(v, key);
    if (v->key[s] != key) v->key[s] = key, v->n++;
    v->val[s] = val;
    return 0;
}

/* Runs of every row, and row_start (ny nz + 1 entries) into them. */
static vp_status find_runs(const uint16_t *ids, const vp_grid *g, run **out, int64_t *nrun, int64_t *row_start)
{
    int64_t n = 0, cap = 0;
    run *r = NULL;
    for (int64_t row = 0; row < (int64_t)g->ny * g->nz; row++) {
        const uint16_t *v = ids + row * g->nx;
        row_start[row] = n;
        for (int x = 0; x < g->nx;) {
            int x1 = x;
            while (x1 + 1 < g->nx && v[x1 + 1] == v[x]) x1++;
            if (v[x]) {
                if (n == cap) {
                    cap = cap ? 2 * cap : 1 << 16;
                    run *r2 = realloc(r, sizeof(run) * (size_t)cap);
                    if (!r2) {
                        free(r);
                        return vp_error_set(VP_ERR_MEM, "surface: out of memory");
                    }
                    r = r2;
                }
                r[n] = (run){x, x1};
                n++;
            }
            x = x1 + 1;
        }
    }
    row_start[(int64_t)g->ny * g->nz] = n;
    *out = r, *nrun = n;
    return VP_OK;
}

/* Unites the runs of row a with those of the earlier row b that touch them in the 14-neighbourhood
 * (the earlier rows (j-1,k), (j,k-1), (j-1,k-1) all reach x-1..x) and have the same id. */
static void unite_rows(const uint16_t *ids, const vp_grid *g, const run *r, int64_t *parent, const int64_t *row_start,
                       int64_t a, int64_t b)
{
    const uint16_t *va = ids + a * g->nx, *vb = ids + b * g->nx;
    int64_t p = row_start[a], q = row_start[b];
    while (p < row_start[a + 1] && q < row_start[b + 1]) {
        int32_t lo = r[p].x0 - 1, hi = r[p].x1;
        if (r[q].x0 <= hi && r[q].x1 >= lo && va[r[p].x0] == vb[r[q].x0]) vp_uf_union(parent, p, q);
        if (r[q].x1 < hi)
            q++;
        else
            p++;
    }
}

/* Gives small component (seed voxel, id lab) to the id that borders it most, walking it as the
 * first algorithm did (breadth first from its first voxel in raster order), so that ties between
 * bordering ids are broken the same way. */
static vp_status give_away(uint16_t *ids, const vp_grid *g, int64_t seed, voxel_set *st, int64_t **queue,
                           int64_t *qcap, int64_t *moved)
{
    uint16_t lab = ids[seed];
    int64_t head = 0, tail = 0, *Q = *queue;
    uint16_t cand[64];
    int64_t votes[64];
    int nv = 0;
    if (vs_put(st, seed, 1)) return vp_error_set(VP_ERR_MEM, "surface: out of memory");
    Q[tail++] = seed;
    while (head < tail) {
        int64_t v = Q[head++];
        int i = (int)(v % g->nx), j = (int)(v / g->nx % g->ny), k = (int)(v / ((int64_t)g->nx * g->ny));
        for (int q = 0; q < 14; q++) {
            int x = i + nb14[q][0], y = j + nb14[q][1], z = k + nb14[q][2];
            uint16_t other = 0;
            if (x >= 0 && y >= 0 && z >= 0 && x < g->nx && y < g->ny && z < g->nz) {
                int64_t w = (int64_t)vp_grid_index(g, x, y, z);
                uint8_t s = vs_get(st, w);
                if (s == 1) continue;
                if (s == 0 && ids[w] == lab) { /* still its first id: the same component */
                    if (tail == *qcap) {
                        int64_t *Q2 = realloc(Q, sizeof(int64_t) * (size_t)(2 * *qcap));
                        if (!Q2) return vp_error_set(VP_ERR_MEM, "surface: out of memory");
                        *queue = Q = Q2, *qcap *= 2;
                    }
                    if (vs_put(st, w, 1)) return vp_error_set(VP_ERR_MEM, "surface: out of memory");
                    Q[tail++] = w;
                    continue;
                }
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
    for (int64_t q = 0; q < tail; q++) {
        if (nv) ids[Q[q]] = cand[best];
        if (vs_put(st, Q[q], 2)) return vp_error_set(VP_ERR_MEM, "surface: out of memory");
    }
    *moved += tail;
    return VP_OK;
}

vp_status vp_surface_prune_labels(uint16_t *ids, const vp_grid *g, double min_frac, int64_t *moved_voxels)
{
    int64_t rows = (int64_t)g->ny * g->nz, nrun = 0, moved = 0;
    int64_t *row_start = vp_malloc_huge(sizeof(int64_t) * (size_t)(rows + 1));
    run *r = NULL;
    vp_status s = row_start ? find_runs(ids, g, &r, &nrun, row_start) : vp_error_set(VP_ERR_MEM, "surface: out of memory");
    int64_t *parent = s ? NULL : vp_malloc_huge(sizeof(int64_t) * (size_t)(nrun ? nrun : 1));
    if (!s && !parent) s = vp_error_set(VP_ERR_MEM, "surface: out of memory");
    for (int64_t p = 0; !s && p < nrun; p++) parent[p] = p;
    /* components of every tissue (the background, id 0, is left alone) */
    for (int k = 0; !s && k < g->nz; k++)
        for (int j = 0; j < g->ny; j++) {
            int64_t a = j + (int64_t)g->ny * k;
            if (j > 0) unite_rows(ids, g, r, parent, row_start, a, a - 1);
            if (k > 0) unite_rows(ids, g, r, parent, row_start, a, a - g->ny);
            if (j > 0 && k > 0) unite_rows(ids, g, r, parent, row_start, a, a - g->ny - 1);
        }
    /* sizes at the roots, largest component per id */
    int64_t *size = s ? NULL : vp_calloc_huge((size_t)(nrun ? nrun : 1), sizeof(int64_t));
    int64_t *largest = s ? NULL : calloc(65536, sizeof(int64_t));
    uint16_t *lab = s ? NULL : vp_malloc_huge(sizeof(uint16_t) * (size_t)(nrun ? nrun : 1));
    if (!s && (!size || !largest || !lab)) s = vp_error_set(VP_ERR_MEM, "surface: out of memory");
    for (int64_t row = 0; !s && row < rows; row++)
        for (int64_t p = row_start[row]; p < row_start[row + 1]; p++) {
            lab[p] = ids[row * g->nx + r[p].x0];
            size[vp_uf_find(parent, p)] += r[p].x1 - r[p].x0 + 1;
        }
    for (int64_t p = 0; !s && p < nrun; p++)
        if (parent[p] == p && size[p] > largest[lab[p]]) largest[lab[p]] = size[p];
    /* each small component, in the order of its first voxel, goes to the id that borders it most */
    voxel_set st = {NULL, NULL, 1024, 0};
    int64_t qcap = 1024, *queue = NULL;
    int small = 0;
    for (int64_t p = 0; !s && p < nrun && !small; p++)
        small = parent[p] == p && (double)size[p] < min_frac * (double)largest[lab[p]];
    if (small) {
        st.key = malloc(sizeof(int64_t) * st.cap), st.val = malloc(st.cap), queue = malloc(sizeof(int64_t) * (size_t)qcap);
        if (!st.key || !st.val || !queue) s = vp_error_set(VP_ERR_MEM, "surface: out of memory");
        if (!s) memset(st.key, 0xff, sizeof(int64_t) * st.cap);
    }
    for (int64_t row = 0; small && !s && row < rows; row++)
        for (int64_t p = row_start[row]; !s && p < row_start[row + 1]; p++)
            if (parent[p] == p && (double)size[p] < min_frac * (double)largest[lab[p]])
                s = give_away(ids, g, row * g->nx + r[p].x0, &st, &queue, &qcap, &moved);
    free(st.key), free(st.val), free(queue);
    free(lab), free(largest), free(size), free(parent), free(r), free(row_start);
    if (moved_voxels) *moved_voxels = moved;
    return s;
}
