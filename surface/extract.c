/* Surface of one tissue of a label grid by marching cubes over voxel centres with nodes at the
 * midpoints of edges between different ids (Lorensen & Cline 1987), its cube faces resolved so
 * that diagonal inside corners stay apart (6-connected tissue, as in digital topology) and each
 * cube's patches built from the loops of its face segments. Every surface so made is a closed
 * 2-manifold, and two tissues that touch share the same nodes and faces (docs/surface.md). */
#include <stdlib.h>
#include <string.h>

#include "vp_surface.h"

typedef struct {
    int edge_u[12], edge_w[12], edge_axis[12];
    int nloops[256];
    int loop_len[256][4];
    int loop_edge[256][4][12];
} mc_table;

static int corner_bit(int c, int a) { return (c >> a) & 1; }

static void build_table(mc_table *T)
{
    int edge_of[8][8], ne = 0;
    memset(edge_of, -1, sizeof edge_of);
    for (int a = 0; a < 3; a++)
        for (int u = 0; u < 8; u++)
            if (!corner_bit(u, a)) {
                int w = u | (1 << a);
                T->edge_u[ne] = u, T->edge_w[ne] = w, T->edge_axis[ne] = a;
                edge_of[u][w] = edge_of[w][u] = ne++;
            }
    /* the six faces, corners in counter-clockwise order seen from outside the cube */
    int cyc[6][4];
    for (int a = 0, f = 0; a < 3; a++)
        for (int s = 0; s < 2; s++, f++) {
            int b = (a + 1) % 3, c = (a + 2) % 3; /* (e_b x e_c) = +e_a */
            int sq[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
            for (int k = 0; k < 4; k++) cyc[f][k] = (s << a) | (sq[k][0] << b) | (sq[k][1] << c);
            if (!s) { /* outward normal is -e_a: reverse */
                int t = cyc[f][1];
                cyc[f][1] = cyc[f][3], cyc[f][3] = t;
            }
        }
    for (int m = 0; m < 256; m++) {
        int next[12];
        for (int e = 0; e < 12; e++) next[e] = -1;
        for (int f = 0; f < 6; f++) {
            int in[4];
            for (int k = 0; k < 4; k++) in[k] = (m >> cyc[f][k]) & 1;
            for (int k = 0; k < 4; k++) {
                if (!in[k] || in[(k + 3) % 4]) continue; /* k starts a run of inside corners */
                int r = k;
                while (in[(r + 1) % 4]) r = (r + 1) % 4;
                int entry = edge_of[cyc[f][(k + 3) % 4]][cyc[f][k]];
                int exit = edge_of[cyc[f][r]][cyc[f][(r + 1) % 4]];
                next[entry] = exit;
            }
        }
        int seen[12] = {0};
        T->nloops[m] = 0;
        for (int e = 0; e < 12; e++) {
            if (next[e] < 0 || seen[e]) continue;
            int L = T->nloops[m]++, n = 0;
            for (int x = e; !seen[x]; x = next[x]) seen[x] = 1, T->loop_edge[m][L][n++] = x;
            T->loop_len[m][L] = n;
        }
    }
    /* Orientation: with corner 0 alone inside, the triangle's normal must point away from it. */
    double p[3][3];
    for (int k = 0; k < 3; k++) {
        int e = T->loop_edge[1][0][k];
        for (int a = 0; a < 3; a++) p[k][a] = 0.5 * (corner_bit(T->edge_u[e], a) + corner_bit(T->edge_w[e], a));
    }
    double u[3], v[3], n[3];
    for (int a = 0; a < 3; a++) u[a] = p[1][a] - p[0][a], v[a] = p[2][a] - p[0][a];
    n[0] = u[1] * v[2] - u[2] * v[1], n[1] = u[2] * v[0] - u[0] * v[2], n[2] = u[0] * v[1] - u[1] * v[0];
    if (n[0] + n[1] + n[2] < 0) /* centroid - corner 0 is (1/6)(1,1,1) */
        for (int m = 0; m < 256; m++)
            for (int L = 0; L < T->nloops[m]; L++)
                for (int i = 0, j = T->loop_len[m][L] - 1; i < j; i++, j--) {
                    int t = T->loop_edge[m][L][i];
                    T->loop_edge[m][L][i] = T->loop_edge[m][L][j], T->loop_edge[m][L][j] = t;
                }
}

/* Open-addressing map from a grid edge key to a node index. */
typedef struct {
    uint64_t *key;
    int32_t *val;
    size_t cap, n;
} edge_map;

static vp_status map_grow(edge_map *h)
{
    size_t cap = h->cap ? 2 * h->cap : 1 << 16;
    uint64_t *k = malloc(sizeof(uint64_t) * cap);
    int32_t *v = malloc(sizeof(int32_t) * cap);
    if (!k || !v) {
        free(k), free(v);
        return vp_error_set(VP_ERR_MEM, "surface: out of memory");
    }
    memset(k, 0xff, sizeof(uint64_t) * cap);
    for (size_t i = 0; i < h->cap; i++)
        if (h->key[i] != UINT64_MAX) {
            size_t s = (h->key[i] * 0x9e3779b97f4a7c15ull) >> 20 & (cap - 1);
            while (k[s] != UINT64_MAX) s = (s + 1) & (cap - 1);
            k[s] = h->key[i], v[s] = h->val[i];
        }
    free(h->key), free(h->val);
    h->key = k, h->val = v, h->cap = cap;
    return VP_OK;
}

typedef struct {
    vp_mesh m;
    int32_t cap_p, cap_t;
} grow_mesh;

static vp_status add_node(grow_mesh *g, const double x[3], int32_t *idx)
{
    if (g->m.np == g->cap_p) {
        int32_t c = g->cap_p ? 2 * g->cap_p : 4096;
        double *P = realloc(g->m.P, sizeof(double) * 3 * (size_t)c);
        if (!P) return vp_error_set(VP_ERR_MEM, "surface: out of memory");
        g->m.P = P, g->cap_p = c;
    }
    memcpy(g->m.P + 3 * (size_t)g->m.np, x, sizeof(double) * 3);
    *idx = g->m.np++;
    return VP_OK;
}

static vp_status add_face(grow_mesh *g, int32_t a, int32_t b, int32_t c)
{
    if (g->m.nt == g->cap_t) {
        int32_t n = g->cap_t ? 2 * g->cap_t : 8192;
        int32_t *t = realloc(g->m.t, sizeof(int32_t) * 3 * (size_t)n);
        if (!t) return vp_error_set(VP_ERR_MEM, "surface: out of memory");
        g->m.t = t, g->cap_t = n;
    }
    int32_t *t = g->m.t + 3 * (size_t)g->m.nt++;
    t[0] = a, t[1] = b, t[2] = c;
    return VP_OK;
}

static vp_status edge_node(edge_map *h, grow_mesh *gm, const vp_grid *g, uint64_t key, const int lo[3], int axis,
                           int32_t *idx)
{
    if (2 * (h->n + 1) > h->cap) {
        vp_status s = map_grow(h);
        if (s) return s;
    }
    size_t s = (key * 0x9e3779b97f4a7c15ull) >> 20 & (h->cap - 1);
    while (h->key[s] != UINT64_MAX) {
        if (h->key[s] == key) {
            *idx = h->val[s];
            return VP_OK;
        }
        s = (s + 1) & (h->cap - 1);
    }
    double x[3];
    vp_grid_to_world(g, lo[0] + 0.5 * (axis == 0), lo[1] + 0.5 * (axis == 1), lo[2] + 0.5 * (axis == 2), x);
    vp_status st = add_node(gm, x, idx);
    if (st) return st;
    h->key[s] = key, h->val[s] = *idx, h->n++;
    return VP_OK;
}

vp_status vp_surface_extract(const uint16_t *ids, const vp_grid *g, uint16_t id, vp_mesh *out)
{
    vp_mesh_init(out);
    mc_table *T = malloc(sizeof *T);
    if (!T) return vp_error_set(VP_ERR_MEM, "surface: out of memory");
    build_table(T);
    /* bounding box of the tissue */
    int lo[3] = {g->nx, g->ny, g->nz}, hi[3] = {-1, -1, -1};
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++) {
            const uint16_t *row = ids + vp_grid_index(g, 0, j, k);
            for (int i = 0; i < g->nx; i++)
                if (row[i] == id) {
                    if (i < lo[0]) lo[0] = i;
                    if (i > hi[0]) hi[0] = i;
                    if (j < lo[1]) lo[1] = j;
                    if (j > hi[1]) hi[1] = j;
                    if (k < lo[2]) lo[2] = k;
                    if (k > hi[2]) hi[2] = k;
                }
        }
    if (hi[0] < 0) {
        free(T);
        return VP_OK;
    }
    edge_map h = {0};
    grow_mesh gm;
    memset(&gm, 0, sizeof gm);
    vp_status s = map_grow(&h);
    uint64_t NX = (uint64_t)g->nx + 2, NY = (uint64_t)g->ny + 2;
    for (int k = lo[2] - 1; k <= hi[2] && !s; k++)
        for (int j = lo[1] - 1; j <= hi[1] && !s; j++)
            for (int i = lo[0] - 1; i <= hi[0] && !s; i++) {
                int m = 0;
                for (int c = 0; c < 8; c++) {
                    int x = i + (c & 1), y = j + (c >> 1 & 1), z = k + (c >> 2 & 1);
                    int in = x >= 0 && y >= 0 && z >= 0 && x < g->nx && y < g->ny && z < g->nz &&
                             ids[vp_grid_index(g, x, y, z)] == id;
                    m |= in << c;
                }
                if (m == 0 || m == 255) continue;
                for (int L = 0; L < T->nloops[m] && !s; L++) {
                    int n = T->loop_len[m][L];
                    int32_t v[12];
                    uint64_t keys[12];
                    for (int q = 0; q < n && !s; q++) {
                        int e = T->loop_edge[m][L][q], u = T->edge_u[e];
                        int p[3] = {i + (u & 1), j + (u >> 1 & 1), k + (u >> 2 & 1)};
                        keys[q] = (((uint64_t)(p[2] + 1) * NY + (uint64_t)(p[1] + 1)) * NX + (uint64_t)(p[0] + 1)) * 3 +
                                  (uint64_t)T->edge_axis[e];
                        s = edge_node(&h, &gm, g, keys[q], p, T->edge_axis[e], &v[q]);
                    }
                    if (s) break;
                    if (n == 3) s = add_face(&gm, v[0], v[1], v[2]);
                    else if (n == 4) { /* split on the diagonal through the smallest key: the same in both tissues */
                        int a = 0;
                        for (int q = 1; q < 4; q++)
                            if (keys[q] < keys[a]) a = q;
                        s = add_face(&gm, v[a], v[(a + 1) % 4], v[(a + 2) % 4]);
                        if (!s) s = add_face(&gm, v[a], v[(a + 2) % 4], v[(a + 3) % 4]);
                    } else {
                        double c[3] = {0, 0, 0};
                        for (int q = 0; q < n; q++)
                            for (int a = 0; a < 3; a++) c[a] += gm.m.P[3 * (size_t)v[q] + a] / n;
                        int32_t ci = 0;
                        s = add_node(&gm, c, &ci);
                        for (int q = 0; q < n && !s; q++) s = add_face(&gm, v[q], v[(q + 1) % n], ci);
                    }
                }
            }
    free(h.key), free(h.val), free(T);
    if (!s && gm.m.nt) {
        gm.m.tissue = malloc(sizeof(uint16_t) * (size_t)gm.m.nt);
        if (!gm.m.tissue) s = vp_error_set(VP_ERR_MEM, "surface: out of memory");
        else
            for (int32_t f = 0; f < gm.m.nt; f++) gm.m.tissue[f] = id;
    }
    if (s) {
        vp_mesh_free(&gm.m);
        return s;
    }
    *out = gm.m;
    return VP_OK;
}
