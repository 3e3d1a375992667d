/* Every interface of a label grid at once, by multi-material marching tetrahedra: each cube of
 * voxel centres split into the 6 Kuhn tetrahedra along its main diagonal, and in each tetrahedron
 * the separating surface of Nielson & Franke ("Computing the separating surface for segmented
 * data", IEEE Visualization 1997). Every tissue's surface taken from it is a closed 2-manifold
 * (docs/surface.md, "Extraction method"). z-slabs of cubes run in parallel and are merged. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "extract.h"
#include "vp_memory.h"

/* Node positions live on a lattice of 1/12 voxel: edge midpoints, triangle and tetrahedron
 * centroids of the integer lattice are all on it, and the triangulation's simplices, which have
 * disjoint relative interiors, never share a position. A position inside a cell of the voxel
 * lattice (offsets 0..LAT-1) is one of NSLOT barycentres of the Kuhn split; the nodes of two
 * layers of cells are kept in a window indexed by (cell, slot), so that finding a node is one
 * array access, near the previous ones, instead of a hash lookup. */
#define LAT 12
#define NSLOT 25
#define LUT ((LAT + 1) * (LAT + 1) * (LAT + 1))

/* Kuhn tetrahedra: corner 0, then one axis after another, then corner 7 (bit a of a corner = +e_a) */
static const int kuhn[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};

/* lut[(dx * (LAT+1) + dy) * (LAT+1) + dz] for a position relative to a cube's corner 0: the slot
 * (bits 0-4) and the cell (bit 5: +x, 6: +y, 7: +z) it is in; 0xff where no node can be. */
typedef struct {
    uint8_t lut[LUT];
} slot_table;

static int slot_table_make(slot_table *st)
{
    int key[NSLOT], n = 0; /* slots by their offset in the cell */
    memset(st->lut, 0xff, sizeof st->lut);
    for (int p = 0; p < 6; p++)
        for (int mask = 1; mask < 16; mask++) { /* every face of the tetrahedron: its barycentre */
            int x[3] = {0, 0, 0}, nv = 0;
            for (int v = 0; v < 4; v++)
                if (mask >> v & 1) {
                    for (int a = 0; a < 3; a++) x[a] += LAT * (kuhn[p][v] >> a & 1);
                    nv++;
                }
            if (nv == 1) continue;
            for (int a = 0; a < 3; a++) x[a] /= nv;
            int off = (x[0] % LAT * LAT + x[1] % LAT) * LAT + x[2] % LAT, k = 0;
            while (k < n && key[k] != off) k++;
            if (k == n) {
                if (n == NSLOT) return -1;
                key[n++] = off;
            }
            int cell = (x[0] == LAT) | (x[1] == LAT) << 1 | (x[2] == LAT) << 2;
            st->lut[(x[0] * (LAT + 1) + x[1]) * (LAT + 1) + x[2]] = (uint8_t)(k | cell << 5);
        }
    return n == NSLOT ? 0 : -1;
}

/* A node on the plane between two slabs: its place (cell * NPLANE + plane slot) and index. */
typedef struct {
    int64_t pos;
    int32_t idx;
} plane_node;

typedef struct {
    plane_node *v;
    int64_t n, cap;
} plane_list;

/* One slab under construction. Its faces go straight into their place in the output (t with the
 * slab's node numbers, renumbered at the merge), its nodes are kept as lattice positions (the
 * output coordinates are made from them at the merge). win[0] holds the nodes of the cells of the
 * current cube layer, win[1] those of the layer above, as off + node index; an entry of win[w] is
 * valid when >= thr[w] (off + the node count when that layer of cells came into use), so a window
 * reused for another layer or by the thread's next slab (off grows over a thread's slabs) needs no
 * clearing. */
typedef struct {
    int32_t (*X)[3];     /* node lattice positions */
    int32_t np, cap_p;
    int32_t *t;          /* quota faces */
    uint16_t *side;
    int32_t nt, quota;
    const slot_table *st;
    int32_t base[3];     /* lattice position of the current cube's corner 0 */
    int64_t cell;        /* window index of the current cube's cell */
    int64_t W, cells;    /* window row length and cells per layer */
    int32_t *win[2], thr[2], off;
    plane_list bottom, top; /* nodes on the slab's lower and upper planes, by place */
} builder;

static vp_status node_at(builder *b, const int32_t x[3], int32_t *idx)
{
    int dx = x[0] - b->base[0], dy = x[1] - b->base[1], dz = x[2] - b->base[2];
    int e = b->st->lut[(dx * (LAT + 1) + dy) * (LAT + 1) + dz];
    int w = e >> 7;
    int32_t *slotp = b->win[w] + (b->cell + (e >> 5 & 1) + b->W * (e >> 6 & 1)) * NSLOT + (e & 31);
    if (*slotp >= b->thr[w]) {
        *idx = *slotp - b->off;
        return VP_OK;
    }
    if (b->np == b->cap_p) {
        int32_t c = b->cap_p ? 2 * b->cap_p : 4096;
        if ((int64_t)b->off + 2 * (int64_t)b->cap_p >= INT32_MAX) return VP_ERR_ARG;
        int32_t(*X)[3] = realloc(b->X, sizeof *X * (size_t)c);
        if (!X) return VP_ERR_MEM;
        b->X = X, b->cap_p = c;
    }
    memcpy(b->X[b->np], x, sizeof b->X[0]);
    *idx = b->np++;
    *slotp = b->off + *idx;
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
    if (b->nt == b->quota) return VP_ERR_ARG; /* the count of tet_faces disagrees: a bug */
    int32_t *t = b->t + 3 * (size_t)b->nt;
    t[0] = id[0], t[1] = flip ? id[2] : id[1], t[2] = flip ? id[1] : id[2];
    b->side[2 * (size_t)b->nt] = back, b->side[2 * (size_t)b->nt + 1] = front;
    b->nt++;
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

/* Faces tet() makes for the labels l of one tetrahedron. */
static int tet_faces(const uint16_t *l)
{
    int nl = 1 + (l[1] != l[0]) + (l[2] != l[0] && l[2] != l[1]) + (l[3] != l[0] && l[3] != l[1] && l[3] != l[2]);
    if (nl == 2) { /* one vertex cut off: a triangle; two against two: a quad */
        int with0 = 1 + (l[1] == l[0]) + (l[2] == l[0]) + (l[3] == l[0]);
        return with0 == 2 ? 2 : 1;
    }
    return nl == 1 ? 0 : nl == 3 ? 5 : 12;
}

/* The 6 Kuhn tetrahedra of cube (i,j,k) with the corner labels c: b NULL counts their faces into
 * *nt, otherwise they are made. */
static vp_status cube(builder *b, int i, int j, int k, const uint16_t c[8], int64_t *nt)
{
    int32_t base[3] = {LAT * (i + 1), LAT * (j + 1), LAT * (k + 1)};
    if (b) memcpy(b->base, base, sizeof base);
    for (int p = 0; p < 6; p++) {
        int32_t X[4][3];
        uint16_t l[4];
        for (int v = 0; v < 4; v++) {
            int q = kuhn[p][v];
            X[v][0] = base[0] + LAT * (q & 1), X[v][1] = base[1] + LAT * (q >> 1 & 1), X[v][2] = base[2] + LAT * (q >> 2 & 1);
            l[v] = c[q];
        }
        if (!b) {
            *nt += tet_faces(l);
            continue;
        }
        vp_status s = tet(b, (const int32_t(*)[3])X, l);
        if (s) return s;
    }
    return VP_OK;
}

/* Every cube of layer k (x and y ranges of lo..hi) that is not inside one tissue, in sweep order
 * (y, then x), to cube(b, ...); zero: a row of nx zeros (voxels outside the grid). */
static vp_status layer(const uint16_t *ids, const vp_grid *g, const int lo[3], const int hi[3], int k,
                       const uint16_t *zero, builder *b, int64_t *nt)
{
    vp_status s = VP_OK;
    for (int j = lo[1]; j <= hi[1] && !s; j++) {
        const uint16_t *R[4]; /* the voxel rows (j,k), (j+1,k), (j,k+1), (j+1,k+1) */
        for (int r = 0; r < 4; r++) {
            int y = j + (r & 1), z = k + (r >> 1);
            R[r] = y >= 0 && z >= 0 && y < g->ny && z < g->nz ? ids + vp_grid_index(g, 0, y, z) : zero;
        }
        for (int i = lo[0]; i <= hi[0] && !s; i++) {
            uint16_t c[8];
            if (i >= 0 && i + 1 < g->nx) {
                uint16_t v = R[0][i];
                if (R[0][i + 1] == v && R[1][i] == v && R[1][i + 1] == v && R[2][i] == v && R[2][i + 1] == v &&
                    R[3][i] == v && R[3][i + 1] == v)
                    continue;
                for (int q = 0; q < 8; q++) c[q] = R[q >> 1][i + (q & 1)];
            } else {
                int same = 1;
                for (int q = 0; q < 8; q++) {
                    int x = i + (q & 1);
                    c[q] = x >= 0 && x < g->nx ? R[q >> 1][x] : 0;
                    same &= c[q] == c[0];
                }
                if (same) continue;
            }
            if (b) b->cell = (int64_t)(j - lo[1]) * b->W + (i - lo[0]);
            s = cube(b, i, j, k, c, nt);
        }
    }
    return s;
}

/* The slots of a cell on its lower z plane (offset 0 in z), the places shared between slabs. */
#define NPLANE 5

static void plane_slots(const slot_table *st, int plane[NPLANE])
{
    int n = 0;
    for (int e = 0; e < LUT; e++)
        if (st->lut[e] != 0xff && e % (LAT + 1) == 0 && !(st->lut[e] >> 5) && n < NPLANE) plane[n++] = st->lut[e];
}

/* The valid entries of window w on the lower plane of its cells, by place. */
static vp_status plane_collect(const builder *b, int w, plane_list *out)
{
    int plane[NPLANE];
    plane_slots(b->st, plane);
    for (int64_t c = 0; c < b->cells; c++)
        for (int q = 0; q < NPLANE; q++) {
            int32_t v = b->win[w][c * NSLOT + plane[q]];
            if (v < b->thr[w]) continue;
            if (out->n == out->cap) {
                int64_t cap = out->cap ? 2 * out->cap : 1024;
                plane_node *nv = realloc(out->v, sizeof(plane_node) * (size_t)cap);
                if (!nv) return VP_ERR_MEM;
                out->v = nv, out->cap = cap;
            }
            out->v[out->n++] = (plane_node){c * NPLANE + q, v - b->off};
        }
    return VP_OK;
}

/* Cube layers k0..k1 with the thread's window win (two layers of cells; entries below off are stale). */
static vp_status extract_slab(const uint16_t *ids, const vp_grid *g, const int lo[3], const int hi[3], int k0, int k1,
                              const uint16_t *zero, int32_t *const win[2], int32_t off, builder *b)
{
    b->W = hi[0] - lo[0] + 2, b->cells = b->W * (hi[1] - lo[1] + 2);
    b->win[0] = win[0], b->win[1] = win[1], b->off = b->thr[0] = b->thr[1] = off;
    vp_status s = VP_OK;
    for (int k = k0; k <= k1 && !s; k++) {
        if (k > k0) { /* the layer above becomes the current one; the old current one is reused above */
            if (k == k0 + 1 && (s = plane_collect(b, 0, &b->bottom))) break;
            int32_t *w = b->win[0];
            b->win[0] = b->win[1], b->thr[0] = b->thr[1];
            b->win[1] = w, b->thr[1] = off + b->np;
        }
        s = layer(ids, g, lo, hi, k, zero, b, NULL);
    }
    if (!s && k1 == k0) s = plane_collect(b, 0, &b->bottom);
    if (!s) s = plane_collect(b, 1, &b->top);
    if (!s && b->nt != b->quota) s = VP_ERR_ARG;
    b->win[0] = b->win[1] = NULL; /* the thread's */
    return s;
}

static void builder_free(builder *b)
{
    if (!b) return;
    free(b->bottom.v), free(b->top.v), free(b->X);
    free(b);
}

/* Slabs in sweep order into one mesh: a node on the plane between slabs s-1 and s that slab s-1
 * already made is dropped from slab s and its references renumbered, every other node keeps its
 * place, which gives the serial sweep's first-reference order. The faces are in place already. */
static vp_status merge(builder **B, int ns, const vp_grid *g, vp_mmesh *out)
{
    int32_t **remap = calloc((size_t)ns, sizeof *remap);
    int64_t *poff = calloc((size_t)ns + 1, sizeof *poff);
    int bad = !remap || !poff;
    for (int s = 0; s < ns && !bad; s++)
        bad = !(remap[s] = malloc(sizeof(int32_t) * (size_t)(B[s]->np ? B[s]->np : 1)));
    /* slab s's nodes on its lower plane that slab s-1 has on its upper one: remap = -2 - index there */
#pragma omp parallel for schedule(dynamic, 1) if (!bad && ns > 1)
    for (int s = 0; s < ns; s++) {
        if (bad) continue;
        const builder *b = B[s];
        int32_t *r = remap[s], dropped = 0;
        for (int32_t i = 0; i < b->np; i++) r[i] = -1;
        const plane_list *lo = &b->bottom, *up = s ? &B[s - 1]->top : NULL;
        for (int64_t p = 0, q = 0; up && p < lo->n && q < up->n;)
            if (lo->v[p].pos < up->v[q].pos)
                p++;
            else if (lo->v[p].pos > up->v[q].pos)
                q++;
            else
                r[lo->v[p++].idx] = -2 - up->v[q++].idx, dropped++;
        poff[s + 1] = b->np - dropped;
    }
    for (int s = 0; s < ns && !bad; s++) poff[s + 1] += poff[s];
    if (!bad && poff[ns] > INT32_MAX) {
        for (int q = 0; q < ns; q++) free(remap[q]);
        free(remap), free(poff);
        return vp_error_set(VP_ERR_ARG, "surface: more than %d nodes", INT32_MAX);
    }
    double *P = bad ? NULL : vp_malloc_huge(sizeof(double) * 3 * (size_t)poff[ns]);
    bad = bad || !P;
    /* new nodes numbered in slab order; then the dropped ones take their slab s-1 numbers, which
     * are final (a slab's lower-plane nodes are never on its upper plane), and faces are renumbered */
#pragma omp parallel for schedule(dynamic, 1) if (!bad && ns > 1)
    for (int s = 0; s < ns; s++) {
        if (bad) continue;
        const builder *b = B[s];
        int32_t *r = remap[s], next = (int32_t)poff[s];
        for (int32_t i = 0; i < b->np; i++)
            if (r[i] == -1) {
                /* the lattice is shifted by one voxel so that the cubes at index -1 have non-negative positions */
                const int32_t *x = b->X[i];
                vp_grid_to_world(g, (double)x[0] / LAT - 1, (double)x[1] / LAT - 1, (double)x[2] / LAT - 1,
                                 P + 3 * (size_t)next);
                r[i] = next++;
            }
    }
#pragma omp parallel for schedule(dynamic, 1) if (!bad && ns > 1)
    for (int s = 0; s < ns; s++) {
        if (bad) continue;
        const builder *b = B[s];
        int32_t *r = remap[s];
        for (int32_t i = 0; s > 0 && i < b->np; i++)
            if (r[i] <= -2) r[i] = remap[s - 1][-2 - r[i]];
        for (size_t f = 0; f < 3 * (size_t)b->nt; f++) b->t[f] = r[b->t[f]];
    }
    for (int s = 0; s < ns && remap; s++) free(remap[s]);
    free(remap);
    if (bad) {
        free(P), free(poff);
        return vp_error_set(VP_ERR_MEM, "surface: out of memory");
    }
    if (!poff[ns]) free(P), P = NULL;
    out->m.P = P, out->m.np = (int32_t)poff[ns];
    free(poff);
    return VP_OK;
}

vp_status vp_mmesh_extract_box(const uint16_t *ids, const vp_grid *g, const int lo[3], const int hi[3], int nslab,
                               vp_mmesh *out)
{
    vp_mmesh_init(out);
    if (g->nx >= (1 << 21) / LAT - 2 || g->ny >= (1 << 21) / LAT - 2 || g->nz >= (1 << 21) / LAT - 2)
        return vp_error_set(VP_ERR_ARG, "surface: grid %d x %d x %d too large", g->nx, g->ny, g->nz);
    int layers = hi[2] - lo[2] + 1;
    if (layers <= 0 || hi[0] < lo[0] || hi[1] < lo[1]) return VP_OK;
    slot_table slots;
    if (slot_table_make(&slots)) return vp_error_set(VP_ERR_ARG, "surface: internal error in the slot table");
    if (nslab <= 0) {
        int threads = 1;
#ifdef _OPENMP
        threads = omp_get_max_threads();
#endif
        nslab = threads > 1 ? 4 * threads : 1; /* several per thread: other work may hold a core */
    }
    if (nslab > layers) nslab = layers;
    /* faces per cube layer, so that the faces are written once into their place and the slabs get
     * even shares of them */
    uint16_t *zero = calloc((size_t)g->nx + 1, sizeof(uint16_t));
    int64_t *nt = calloc((size_t)layers + 1, sizeof *nt);
    int *k0 = calloc((size_t)nslab + 1, sizeof *k0);
    builder **B = calloc((size_t)nslab, sizeof *B);
    vp_status err = zero && nt && k0 && B ? VP_OK : VP_ERR_MEM;
#pragma omp parallel for schedule(dynamic, 4) if (!err && nslab > 1)
    for (int k = 0; k < layers; k++)
        if (!err) layer(ids, g, lo, hi, lo[2] + k, zero, NULL, &nt[k + 1]);
    for (int k = 0; k < layers && !err; k++) nt[k + 1] += nt[k];
    if (!err && nt[layers] > INT32_MAX) err = VP_ERR_ARG;
    if (!err && !nt[layers]) { /* one tissue everywhere: no interface */
        free(B), free(k0), free(nt), free(zero);
        return VP_OK;
    }
    if (!err && nt[layers]) {
        out->m.t = vp_malloc_huge(sizeof(int32_t) * 3 * (size_t)nt[layers]);
        out->side = vp_malloc_huge(sizeof(uint16_t) * 2 * (size_t)nt[layers]);
        if (!out->m.t || !out->side) err = VP_ERR_MEM;
    }
    /* slab s starts at the first layer whose faces start at or after s / nslab of all (every slab has
     * at least one layer) */
    if (!err) k0[0] = 0, k0[nslab] = layers;
    for (int s = 1; s < nslab && !err; s++) {
        int k = k0[s - 1] + 1;
        while (k < layers - (nslab - s) && nt[k] * nslab < nt[layers] * s) k++;
        k0[s] = k;
    }
#pragma omp parallel if (!err && nslab > 1)
    {
        /* the thread's window, reused over its slabs: -1 is below every threshold */
        int64_t cells = (int64_t)(hi[0] - lo[0] + 2) * (hi[1] - lo[1] + 2);
        int32_t *win[2] = {NULL, NULL}, off = 0;
        for (int w = 0; w < 2 && !err; w++)
            if ((win[w] = malloc(sizeof(int32_t) * NSLOT * (size_t)cells)))
                memset(win[w], 0xff, sizeof(int32_t) * NSLOT * (size_t)cells);
        int ok = !err && win[0] && win[1];
#pragma omp for schedule(dynamic, 1)
        for (int s = 0; s < nslab; s++) {
            if (!ok) {
#pragma omp atomic write
                err = VP_ERR_MEM;
                continue;
            }
            builder *b = calloc(1, sizeof *b);
            vp_status st = b ? VP_OK : VP_ERR_MEM;
            if (b) {
                b->st = &slots;
                b->t = out->m.t + 3 * (size_t)nt[k0[s]], b->side = out->side + 2 * (size_t)nt[k0[s]];
                b->quota = (int32_t)(nt[k0[s + 1]] - nt[k0[s]]);
                /* room for the nodes at once (a closed surface has about half as many as faces):
                 * doubling from small copied each slab's nodes twice and touched the copies page
                 * by page */
                int32_t cap = b->quota / 2 + 4096;
                if ((b->X = vp_malloc_huge(sizeof *b->X * (size_t)cap))) b->cap_p = cap;
                B[s] = b;
                st = extract_slab(ids, g, lo, hi, lo[2] + k0[s], lo[2] + k0[s + 1] - 1, zero, win, off, b);
                if (!st && (int64_t)off + b->np >= INT32_MAX) st = VP_ERR_ARG;
                if (!st) off += b->np;
            }
            if (st) {
#pragma omp atomic write
                err = st;
            }
        }
        free(win[0]), free(win[1]);
    }
    vp_status s = VP_OK;
    if (err == VP_ERR_ARG)
        s = vp_error_set(VP_ERR_ARG, "surface: more than %d nodes or faces", INT32_MAX);
    else if (err)
        s = vp_error_set(VP_ERR_MEM, "surface: out of memory");
    else if ((s = merge(B, nslab, g, out)) == VP_OK)
        out->m.nt = (int32_t)nt[layers];
    for (int q = 0; B && q < nslab; q++) builder_free(B[q]);
    free(B), free(k0), free(nt), free(zero);
    if (s) vp_mmesh_free(out);
    return s;
}

vp_status vp_mmesh_extract(const uint16_t *ids, const vp_grid *g, vp_mmesh *out)
{
    int lo[3] = {-1, -1, -1}, hi[3] = {g->nx - 1, g->ny - 1, g->nz - 1};
    return vp_mmesh_extract_box(ids, g, lo, hi, 0, out);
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
    /* the same interfaces as vp_mmesh_extract over the whole grid, cut to the cubes around the tissue */
    for (int a = 0; a < 3; a++) lo[a]--;
    vp_mmesh mm;
    vp_status s = vp_mmesh_extract_box(ids, g, lo, hi, 0, &mm);
    if (s) return s;
    s = vp_mmesh_tissue(&mm, id, out);
    vp_mmesh_free(&mm);
    return s;
}
