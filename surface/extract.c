/* Every interface of a label grid at once, by multi-material marching tetrahedra: each cube of
 * voxel centres split into the 6 Kuhn tetrahedra along its main diagonal, and in each tetrahedron
 * the separating surface of Nielson & Franke ("Computing the separating surface for segmented
 * data", IEEE Visualization 1997). Every tissue's surface taken from it is a closed 2-manifold
 * (docs/surface.md, "Extraction method"). */
#include <stdlib.h>
#include <string.h>

#include "vp_surface.h"

/* Node positions live on a lattice of 1/12 voxel (edge midpoints, triangle and tetrahedron
 * centroids of the integer lattice are all on it), so a node's key is its exact position and the
 * triangulation's simplices, which have disjoint relative interiors, never share a key. */
#define LAT 12
#define KEY(x, y, z) ((uint64_t)(x) | (uint64_t)(y) << 21 | (uint64_t)(z) << 42)

typedef struct {
    uint64_t *key;
    int32_t *val;
    size_t cap, n;
} node_map;

typedef struct {
    node_map h;
    vp_mmesh mm;
    int32_t cap_p, cap_t;
    const vp_grid *g;
} builder;

static size_t slot(uint64_t key, size_t cap) { return (size_t)((key * 0x9e3779b97f4a7c15ull) >> 20) & (cap - 1); }

static vp_status map_grow(node_map *h)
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
            size_t s = slot(h->key[i], cap);
            while (k[s] != UINT64_MAX) s = (s + 1) & (cap - 1);
            k[s] = h->key[i], v[s] = h->val[i];
        }
    free(h->key), free(h->val);
    h->key = k, h->val = v, h->cap = cap;
    return VP_OK;
}

static vp_status node_at(builder *b, const int32_t x[3], int32_t *idx)
{
    node_map *h = &b->h;
    if (2 * (h->n + 1) > h->cap) {
        vp_status s = map_grow(h);
        if (s) return s;
    }
    uint64_t key = KEY(x[0], x[1], x[2]);
    size_t s = slot(key, h->cap);
    while (h->key[s] != UINT64_MAX) {
        if (h->key[s] == key) {
            *idx = h->val[s];
            return VP_OK;
        }
        s = (s + 1) & (h->cap - 1);
    }
    vp_mesh *m = &b->mm.m;
    if (m->np == b->cap_p) {
        int32_t c = b->cap_p ? 2 * b->cap_p : 4096;
        double *P = realloc(m->P, sizeof(double) * 3 * (size_t)c);
        if (!P) return vp_error_set(VP_ERR_MEM, "surface: out of memory");
        m->P = P, b->cap_p = c;
    }
    double *p = m->P + 3 * (size_t)m->np;
    /* the lattice is shifted by one voxel so that the cubes at index -1 have non-negative keys */
    vp_grid_to_world(b->g, (double)x[0] / LAT - 1, (double)x[1] / LAT - 1, (double)x[2] / LAT - 1, p);
    *idx = m->np++;
    h->key[s] = key, h->val[s] = *idx, h->n++;
    return VP_OK;
}

/* One triangle of the interface between tissue `back` (the vertices in sum_b, nb of them) and
 * `front`, oriented so that its normal points from back's vertices towards front's; stored with
 * the smaller id behind. */
static vp_status emit(builder *b, int32_t p[3][3], uint16_t back, const int32_t sb[3], int nb, uint16_t front,
                      const int32_t sf[3], int nf)
{
    int64_t u[3], v[3], d[3];
    for (int a = 0; a < 3; a++)
        u[a] = p[1][a] - p[0][a], v[a] = p[2][a] - p[0][a], d[a] = (int64_t)sf[a] * nb - (int64_t)sb[a] * nf;
    int64_t n0 = u[1] * v[2] - u[2] * v[1], n1 = u[2] * v[0] - u[0] * v[2], n2 = u[0] * v[1] - u[1] * v[0];
    int flip = n0 * d[0] + n1 * d[1] + n2 * d[2] < 0;
    if (back > front) { /* one canonical side pair per interface: the smaller id behind */
        uint16_t x = back;
        back = front, front = x, flip = !flip;
    }
    int32_t id[3];
    for (int k = 0; k < 3; k++) {
        vp_status s = node_at(b, p[k], &id[k]);
        if (s) return s;
    }
    vp_mesh *m = &b->mm.m;
    if (m->nt == b->cap_t) {
        int32_t c = b->cap_t ? 2 * b->cap_t : 8192;
        int32_t *t = realloc(m->t, sizeof(int32_t) * 3 * (size_t)c);
        if (t) m->t = t;
        uint16_t *sd = t ? realloc(b->mm.side, sizeof(uint16_t) * 2 * (size_t)c) : NULL;
        if (!sd) return vp_error_set(VP_ERR_MEM, "surface: out of memory");
        b->mm.side = sd, b->cap_t = c;
    }
    int32_t *t = m->t + 3 * (size_t)m->nt;
    t[0] = id[0], t[1] = flip ? id[2] : id[1], t[2] = flip ? id[1] : id[2];
    b->mm.side[2 * (size_t)m->nt] = back, b->mm.side[2 * (size_t)m->nt + 1] = front;
    m->nt++;
    return VP_OK;
}

static void mid(const int32_t (*X)[3], int i, int j, int32_t out[3])
{
    for (int a = 0; a < 3; a++) out[a] = (X[i][a] + X[j][a]) / 2;
}

static void centroid3(const int32_t (*X)[3], int i, int j, int k, int32_t out[3])
{
    for (int a = 0; a < 3; a++) out[a] = (X[i][a] + X[j][a] + X[k][a]) / 3;
}

static void sum_of(const int32_t (*X)[3], const int *vs, int n, int32_t out[3])
{
    for (int a = 0; a < 3; a++) {
        out[a] = 0;
        for (int q = 0; q < n; q++) out[a] += X[vs[q]][a];
    }
}

/* A planar polygon (the pieces here are triangles and quads) as a fan from its first node. */
static vp_status emit_poly(builder *b, int32_t (*q)[3], int n, uint16_t back, const int *vb, int nb, uint16_t front,
                           const int *vf, int nf, const int32_t (*X)[3])
{
    int32_t sb[3], sf[3];
    sum_of(X, vb, nb, sb), sum_of(X, vf, nf, sf);
    vp_status s = VP_OK;
    for (int k = 1; k + 1 < n && !s; k++) {
        int32_t p[3][3];
        memcpy(p[0], q[0], sizeof p[0]), memcpy(p[1], q[k], sizeof p[1]), memcpy(p[2], q[k + 1], sizeof p[2]);
        s = emit(b, p, back, sb, nb, front, sf, nf);
    }
    return s;
}

/* The separating surface inside one tetrahedron with vertex positions X and labels l. */
static vp_status tet(builder *b, const int32_t (*X)[3], const uint16_t *l)
{
    uint16_t lab[4];
    int cnt[4], grp[4][4], nl = 0;
    for (int i = 0; i < 4; i++) {
        int k = 0;
        while (k < nl && lab[k] != l[i]) k++;
        if (k == nl) lab[nl] = l[i], cnt[nl++] = 0;
        grp[k][cnt[k]++] = i;
    }
    if (nl == 1) return VP_OK;
    int32_t q[4][3];
    if (nl == 2) {
        int A = cnt[0] <= cnt[1] ? 0 : 1, B = 1 - A; /* A: the smaller group */
        const int *a = grp[A], *c = grp[B];
        if (cnt[A] == 1) { /* one vertex cut off: the triangle of its edge midpoints */
            for (int k = 0; k < 3; k++) mid(X, a[0], c[k], q[k]);
            return emit_poly(b, q, 3, lab[A], a, 1, lab[B], c, 3, X);
        }
        /* two against two: the midpoint parallelogram (Varignon), consecutive nodes share a vertex */
        mid(X, a[0], c[0], q[0]), mid(X, a[0], c[1], q[1]), mid(X, a[1], c[1], q[2]), mid(X, a[1], c[0], q[3]);
        return emit_poly(b, q, 4, lab[A], a, 2, lab[B], c, 2, X);
    }
    if (nl == 3) { /* R twice, S and T once: the S|T triangle and the S|R, T|R quads meet on f1-f2 */
        int R = cnt[0] == 2 ? 0 : cnt[1] == 2 ? 1 : 2, S = R == 0 ? 1 : 0, T = 3 - R - S;
        int r1 = grp[R][0], r2 = grp[R][1], s = grp[S][0], t = grp[T][0];
        int32_t f1[3], f2[3];
        centroid3(X, s, t, r1, f1), centroid3(X, s, t, r2, f2);
        memcpy(q[0], f1, sizeof f1), mid(X, s, t, q[1]), memcpy(q[2], f2, sizeof f2);
        vp_status st = emit_poly(b, q, 3, lab[S], grp[S], 1, lab[T], grp[T], 1, X);
        for (int pass = 0; pass < 2 && !st; pass++) {
            int x = pass ? t : s, G = pass ? T : S;
            mid(X, x, r1, q[0]), mid(X, x, r2, q[1]), memcpy(q[2], f2, sizeof f2), memcpy(q[3], f1, sizeof f1);
            st = emit_poly(b, q, 4, lab[G], grp[G], 1, lab[R], grp[R], 2, X);
        }
        return st;
    }
    /* four tissues: for each pair, the quad (edge midpoint, face centroid, tet centroid, face centroid) */
    int32_t c[3];
    for (int a = 0; a < 3; a++) c[a] = (X[0][a] + X[1][a] + X[2][a] + X[3][a]) / 4;
    vp_status st = VP_OK;
    for (int i = 0; i < 4 && !st; i++)
        for (int j = i + 1; j < 4 && !st; j++) {
            int k = 0;
            while (k == i || k == j) k++;
            int w = 6 - i - j - k;
            mid(X, i, j, q[0]), centroid3(X, i, j, k, q[1]), memcpy(q[2], c, sizeof c), centroid3(X, i, j, w, q[3]);
            st = emit_poly(b, q, 4, l[i], &i, 1, l[j], &j, 1, X);
        }
    return st;
}

/* Interfaces of the cubes with lowest corner in lo..hi (inclusive, -1 allowed); voxels outside the
 * grid are outside (id 0). */
static vp_status extract_box(const uint16_t *ids, const vp_grid *g, const int lo[3], const int hi[3], vp_mmesh *out)
{
    /* the 6 Kuhn tetrahedra: corner 0, then one axis after another, then corner 7 (bit a = +e_a) */
    static const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    int kuhn[6][4];
    for (int p = 0; p < 6; p++) {
        kuhn[p][0] = 0;
        for (int k = 0; k < 3; k++) kuhn[p][k + 1] = kuhn[p][k] | 1 << perm[p][k];
    }
    builder b;
    memset(&b, 0, sizeof b);
    b.g = g;
    vp_status s = map_grow(&b.h);
    for (int k = lo[2]; k <= hi[2] && !s; k++)
        for (int j = lo[1]; j <= hi[1] && !s; j++)
            for (int i = lo[0]; i <= hi[0] && !s; i++) {
                uint16_t c[8];
                int same = 1;
                for (int q = 0; q < 8; q++) {
                    int x = i + (q & 1), y = j + (q >> 1 & 1), z = k + (q >> 2 & 1);
                    c[q] = x >= 0 && y >= 0 && z >= 0 && x < g->nx && y < g->ny && z < g->nz ? ids[vp_grid_index(g, x, y, z)]
                                                                                                : 0;
                    same &= c[q] == c[0];
                }
                if (same) continue;
                for (int p = 0; p < 6 && !s; p++) {
                    int32_t X[4][3];
                    uint16_t l[4];
                    for (int v = 0; v < 4; v++) {
                        int q = kuhn[p][v];
                        X[v][0] = LAT * (i + 1 + (q & 1)), X[v][1] = LAT * (j + 1 + (q >> 1 & 1)),
                        X[v][2] = LAT * (k + 1 + (q >> 2 & 1));
                        l[v] = c[q];
                    }
                    s = tet(&b, (const int32_t(*)[3])X, l);
                }
            }
    free(b.h.key), free(b.h.val);
    if (s) {
        vp_mmesh_free(&b.mm);
        return s;
    }
    *out = b.mm;
    return VP_OK;
}

vp_status vp_mmesh_extract(const uint16_t *ids, const vp_grid *g, vp_mmesh *out)
{
    vp_mmesh_init(out);
    if (g->nx >= (1 << 21) / LAT - 2 || g->ny >= (1 << 21) / LAT - 2 || g->nz >= (1 << 21) / LAT - 2)
        return vp_error_set(VP_ERR_ARG, "surface: grid %d x %d x %d too large", g->nx, g->ny, g->nz);
    int lo[3] = {-1, -1, -1}, hi[3] = {g->nx - 1, g->ny - 1, g->nz - 1};
    return extract_box(ids, g, lo, hi, out);
}

vp_status vp_surface_extract(const uint16_t *ids, const vp_grid *g, uint16_t id, vp_mesh *out)
{
    vp_mesh_init(out);
    int lo[3] = {g->nx, g->ny, g->nz}, hi[3] = {-1, -1, -1};
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++) {
            const uint16_t *row = ids + vp_grid_index(g, 0, j, k);
            for (int i = 0; i < g->nx; i++)
                if (row[i] == id) {
                    int p[3] = {i, j, k};
                    for (int a = 0; a < 3; a++) {
                        if (p[a] < lo[a]) lo[a] = p[a];
                        if (p[a] > hi[a]) hi[a] = p[a];
                    }
                }
        }
    if (hi[0] < 0) return VP_OK;
    if (g->nx >= (1 << 21) / LAT - 2 || g->ny >= (1 << 21) / LAT - 2 || g->nz >= (1 << 21) / LAT - 2)
        return vp_error_set(VP_ERR_ARG, "surface: grid %d x %d x %d too large", g->nx, g->ny, g->nz);
    /* the same interfaces as vp_mmesh_extract over the whole grid, cut to the cubes around the tissue */
    for (int a = 0; a < 3; a++) lo[a]--;
    vp_mmesh mm;
    vp_status s = extract_box(ids, g, lo, hi, &mm);
    if (s) return s;
    s = vp_mmesh_tissue(&mm, id, out);
    vp_mmesh_free(&mm);
    return s;
}
