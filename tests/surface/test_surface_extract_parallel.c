/* The parallel paths of the surface chain give what the serial ones give, to the bit:
 * vp_mmesh_extract_box in 1 slab and in several (head phantom at 2 mm, random labels) has the same
 * node coordinates, faces and sides (memcmp), no two nodes at one position; vp_surface_prune_labels
 * (run-based components) gives the same labels and count as the first, voxel-by-voxel algorithm,
 * kept below as the reference. */
#include <stdlib.h>
#include <string.h>

#include "extract.h"
#include "vp_phantom.h"
#include "vp_surface.h"
#include "vp_test.h"

/* ---- the reference: the first (breadth-first over every voxel) label healing ---- */
static const int nb14[14][3] = {{1, 0, 0},  {-1, 0, 0},  {0, 1, 0},  {0, -1, 0}, {0, 0, 1},  {0, 0, -1},  {1, 1, 0},
                                {-1, -1, 0}, {1, 0, 1},  {-1, 0, -1}, {0, 1, 1},  {0, -1, -1}, {1, 1, 1}, {-1, -1, -1}};

typedef struct {
    uint16_t label;
    int64_t size;
} comp_info;

static vp_status prune_reference(uint16_t *ids, const vp_grid *g, double min_frac, int64_t *moved_voxels)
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

/* ---- checks ---- */

static int cmp_node(const void *a, const void *b) { return memcmp(a, b, sizeof(double) * 3); }

/* no two nodes at the same position */
static void expect_unique(const vp_mmesh *a, const char *what)
{
    double *P = malloc(sizeof(double) * 3 * (size_t)(a->m.np ? a->m.np : 1));
    memcpy(P, a->m.P, sizeof(double) * 3 * (size_t)a->m.np);
    qsort(P, (size_t)a->m.np, sizeof(double) * 3, cmp_node);
    int64_t dup = 0;
    for (int32_t i = 1; i < a->m.np; i++) dup += memcmp(P + 3 * (size_t)i, P + 3 * (size_t)(i - 1), sizeof(double) * 3) == 0;
    fprintf(stderr, "%s: %lld nodes at the position of another\n", what, (long long)dup);
    VP_CHECK(dup == 0);
    free(P);
}

/* a and b identical to the bit */
static void expect_same(const vp_mmesh *a, const vp_mmesh *b, const char *what)
{
    fprintf(stderr, "%s: %d / %d nodes, %d / %d faces\n", what, a->m.np, b->m.np, a->m.nt, b->m.nt);
    VP_CHECK(a->m.np == b->m.np && a->m.nt == b->m.nt);
    if (a->m.np != b->m.np || a->m.nt != b->m.nt) return;
    VP_CHECK(a->m.nt > 0);
    VP_CHECK(memcmp(a->m.P, b->m.P, sizeof(double) * 3 * (size_t)a->m.np) == 0);
    VP_CHECK(memcmp(a->m.t, b->m.t, sizeof(int32_t) * 3 * (size_t)a->m.nt) == 0);
    VP_CHECK(memcmp(a->side, b->side, sizeof(uint16_t) * 2 * (size_t)a->m.nt) == 0);
}

/* the whole grid in 1 slab against nslab slabs (several counts) */
static void compare_slabs(const uint16_t *ids, const vp_grid *g, const char *what)
{
    int lo[3] = {-1, -1, -1}, hi[3] = {g->nx - 1, g->ny - 1, g->nz - 1};
    int counts[4] = {0, 2, 7, g->nz + 1}; /* threads, two, odd, one layer each */
    vp_mmesh one;
    VP_CHECK_OK(vp_mmesh_extract_box(ids, g, lo, hi, 1, &one));
    expect_unique(&one, what);
    for (int c = 0; c < 4; c++) {
        vp_mmesh par;
        VP_CHECK_OK(vp_mmesh_extract_box(ids, g, lo, hi, counts[c], &par));
        char label[96];
        snprintf(label, sizeof label, "%s, %d slabs", what, counts[c]);
        expect_same(&one, &par, label);
        vp_mmesh_free(&par);
    }
    /* the public entry point is the same extraction */
    vp_mmesh pub;
    VP_CHECK_OK(vp_mmesh_extract(ids, g, &pub));
    expect_same(&one, &pub, "vp_mmesh_extract");
    vp_mmesh_free(&pub), vp_mmesh_free(&one);
}

static void compare_prune(const uint16_t *ids, const vp_grid *g, double frac, const char *what)
{
    size_t n = vp_grid_count(g);
    uint16_t *a = malloc(sizeof(uint16_t) * n), *b = malloc(sizeof(uint16_t) * n);
    memcpy(a, ids, sizeof(uint16_t) * n), memcpy(b, ids, sizeof(uint16_t) * n);
    int64_t ma = -1, mb = -2;
    VP_CHECK_OK(prune_reference(a, g, frac, &ma));
    VP_CHECK_OK(vp_surface_prune_labels(b, g, frac, &mb));
    fprintf(stderr, "%s: %lld / %lld voxels moved\n", what, (long long)ma, (long long)mb);
    VP_CHECK(ma == mb);
    VP_CHECK(ma > 0);
    VP_CHECK(memcmp(a, b, sizeof(uint16_t) * n) == 0);
    free(a), free(b);
}

int main(void)
{
    vp_labels L;
    VP_CHECK_OK(vp_phantom_head(2.0, &L));
    compare_slabs(L.labels, &L.grid, "head 2 mm");
    compare_prune(L.labels, &L.grid, 0.01, "head 2 mm prune 1 %");
    /* random labels: every tetrahedron configuration, many small components and ties between the
     * bordering ids; a thin grid (fewer layers than slabs asked for) and a sub-box */
    vp_grid g = {29, 23, 19, {1.5, 1, 2}, {-3, 4, 1.25}};
    size_t n = vp_grid_count(&g);
    uint16_t *ids = malloc(sizeof(uint16_t) * n);
    srand(11);
    for (size_t i = 0; i < n; i++) ids[i] = (uint16_t)(rand() % 5);
    compare_slabs(ids, &g, "random");
    compare_prune(ids, &g, 0.5, "random prune 50 %");
    /* blobs: runs along x of random length, so components span rows and slabs */
    for (size_t i = 0; i < n;) {
        uint16_t v = (uint16_t)(rand() % 4);
        for (size_t e = i + 1 + (size_t)(rand() % 9); i < e && i < n; i++) ids[i] = v;
    }
    compare_slabs(ids, &g, "blobs");
    compare_prune(ids, &g, 0.2, "blobs prune 20 %");
    vp_grid thin = {17, 13, 3, {1, 1, 1}, {0, 0, 0}};
    compare_slabs(ids, &thin, "thin");
    int lo[3] = {3, 2, 4}, hi[3] = {20, 15, 12};
    vp_mmesh one, par;
    VP_CHECK_OK(vp_mmesh_extract_box(ids, &g, lo, hi, 1, &one));
    VP_CHECK_OK(vp_mmesh_extract_box(ids, &g, lo, hi, 4, &par));
    expect_same(&one, &par, "sub-box");
    vp_mmesh_free(&one), vp_mmesh_free(&par);
    free(ids);
    vp_labels_free(&L);
    VP_TEST_END();
}
