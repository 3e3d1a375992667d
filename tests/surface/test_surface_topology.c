/* The mesh-topology helpers and the untangling of surface/ against plain references: the parallel
 * radix sort against a stable qsort (duplicates, constant digits, sizes around the threaded path),
 * node faces and junction edges against brute force on a random multi-material mesh with
 * degenerate faces, and vp_mesh_untangle against an all-pairs version of its rule on that mesh
 * with nodes moved at random until faces cross. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_topology.h"
#include "vp_surface.h"
#include "vp_test.h"

static uint64_t rng_state = 88172645463325252ull;
static uint64_t rnd(void)
{
    rng_state ^= rng_state << 13, rng_state ^= rng_state >> 7, rng_state ^= rng_state << 17;
    return rng_state;
}

typedef struct {
    uint64_t k;
    int64_t v;
    size_t i;
} kv;

static int kv_cmp(const void *a, const void *b)
{
    const kv *x = a, *y = b;
    return x->k != y->k ? (x->k < y->k ? -1 : 1) : (x->i < y->i ? -1 : x->i > y->i);
}

static void check_sort(size_t n, uint64_t mask, uint64_t base)
{
    uint64_t *k = malloc(sizeof(uint64_t) * (n + 1));
    int64_t *v = malloc(sizeof(int64_t) * (n + 1));
    kv *r = malloc(sizeof(kv) * (n + 1));
    for (size_t i = 0; i < n; i++) {
        k[i] = base | (rnd() & mask), v[i] = (int64_t)(rnd() >> 1);
        r[i] = (kv){k[i], v[i], i};
    }
    qsort(r, n, sizeof(kv), kv_cmp);
    VP_CHECK_OK(vp_sort_keys(k, v, n));
    size_t bad = 0;
    for (size_t i = 0; i < n; i++) bad += k[i] != r[i].k || v[i] != r[i].v;
    if (bad) fprintf(stderr, "sort n %zu mask %llx: %zu entries differ\n", n, (unsigned long long)mask, bad);
    VP_CHECK(bad == 0);
    free(k), free(v), free(r);
}

/* The boxes of faces f and g overlap. */
static int boxes_meet(const vp_mesh *m, int32_t f, int32_t g)
{
    for (int a = 0; a < 3; a++) {
        double lf = INFINITY, hf = -INFINITY, lg = INFINITY, hg = -INFINITY;
        for (int k = 0; k < 3; k++) {
            double x = m->P[3 * (size_t)m->t[3 * (size_t)f + k] + a], y = m->P[3 * (size_t)m->t[3 * (size_t)g + k] + a];
            lf = fmin(lf, x), hf = fmax(hf, x), lg = fmin(lg, y), hg = fmax(hg, y);
        }
        if (lf > hg || lg > hf) return 0;
    }
    return 1;
}

/* Faces f and g cross in one of the four orientations (as vp_mesh_untangle counts). */
static int cross4(const vp_mesh *m, int32_t f, int32_t g)
{
    const int32_t *t = m->t + 3 * (size_t)f, *u = m->t + 3 * (size_t)g;
    const double *A[3] = {m->P + 3 * (size_t)t[0], m->P + 3 * (size_t)t[1], m->P + 3 * (size_t)t[2]};
    const double *C[3] = {m->P + 3 * (size_t)u[0], m->P + 3 * (size_t)u[1], m->P + 3 * (size_t)u[2]};
    const double *Ar[3] = {A[0], A[2], A[1]}, *Cr[3] = {C[0], C[2], C[1]};
    return vp_tris_cross(A, C) || vp_tris_cross(Ar, C) || vp_tris_cross(A, Cr) || vp_tris_cross(Ar, Cr);
}

static void box3(const double *P, const double *P0, const int32_t *t, double lo[3], double hi[3])
{
    for (int a = 0; a < 3; a++) {
        lo[a] = INFINITY, hi[a] = -INFINITY;
        for (int k = 0; k < 3; k++) {
            double x = P[3 * (size_t)t[k] + a], y = P0 ? P0[3 * (size_t)t[k] + a] : x;
            lo[a] = fmin(lo[a], fmin(x, y)), hi[a] = fmax(hi[a], fmax(x, y));
        }
    }
}

/* The rule of vp_mesh_untangle with every pair tried: a tested face f is bad with the crossing
 * face g met first in the order of the grid (the first cell the two share, then the index), a pair
 * passed over when g's own nodes are clearly on one side of f's plane; the nodes of both go back,
 * the faces around them are tested next round. */
static int64_t untangle_ref(vp_mesh *m, const double *P0)
{
    int32_t nt = m->nt, np = m->np;
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, len = 0;
    for (int32_t v = 0; v < np; v++)
        for (int a = 0; a < 3; a++) {
            lo[a] = fmin(lo[a], fmin(m->P[3 * v + a], P0[3 * v + a]));
            hi[a] = fmax(hi[a], fmax(m->P[3 * v + a], P0[3 * v + a]));
        }
    for (int32_t f = 0; f < nt; f++) {
        const double *a = m->P + 3 * (size_t)m->t[3 * f], *b = m->P + 3 * (size_t)m->t[3 * f + 1];
        len += sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
    }
    double h = fmax(len / nt, fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2])) / 2000.0);
    int64_t dim[3];
    for (int a = 0; a < 3; a++) dim[a] = (int64_t)((hi[a] - lo[a]) / h) + 1;
    int64_t *c0b = malloc(sizeof(int64_t) * 3 * (size_t)nt); /* first cell of each face's bins */
    for (int32_t f = 0; f < nt; f++) {
        double bl[3], bh[3];
        box3(m->P, P0, m->t + 3 * (size_t)f, bl, bh);
        for (int a = 0; a < 3; a++) c0b[3 * f + a] = (int64_t)floor((bl[a] - lo[a]) / h);
    }
    uint8_t *test = calloc((size_t)nt, 1), *back = calloc((size_t)np, 1);
    int32_t *bad = malloc(sizeof(int32_t) * (size_t)nt);
    for (int32_t f = 0; f < nt; f++)
        for (int k = 0; k < 3; k++)
            test[f] |= memcmp(m->P + 3 * (size_t)m->t[3 * f + k], P0 + 3 * (size_t)m->t[3 * f + k], sizeof(double) * 3) != 0;
    int64_t nrev = 0;
    for (;;) {
        int any = 0;
        for (int32_t f = 0; f < nt; f++) {
            bad[f] = -1;
            if (!test[f]) continue;
            const int32_t *t = m->t + 3 * (size_t)f;
            double fl[3], fh[3], e1[3], e2[3], n[3];
            box3(m->P, NULL, t, fl, fh);
            int64_t c0f[3];
            for (int a = 0; a < 3; a++) c0f[a] = (int64_t)floor((fl[a] - lo[a]) / h);
            const double *A0 = m->P + 3 * (size_t)t[0];
            for (int a = 0; a < 3; a++) e1[a] = m->P[3 * (size_t)t[1] + a] - A0[a], e2[a] = m->P[3 * (size_t)t[2] + a] - A0[a];
            n[0] = e1[1] * e2[2] - e1[2] * e2[1], n[1] = e1[2] * e2[0] - e1[0] * e2[2], n[2] = e1[0] * e2[1] - e1[1] * e2[0];
            double tol = 1e-6 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) * h, best = INFINITY;
            for (int32_t g = 0; g < nt; g++) {
                if (g == f || (test[g] && g < f)) continue;
                const int32_t *u = m->t + 3 * (size_t)g;
                double gl[3], gh[3];
                box3(m->P, NULL, u, gl, gh);
                if (fl[0] > gh[0] || gl[0] > fh[0] || fl[1] > gh[1] || gl[1] > fh[1] || fl[2] > gh[2] || gl[2] > fh[2]) continue;
                int above = 0, below = 0, other = 0;
                for (int k = 0; k < 3; k++) {
                    if (u[k] == t[0] || u[k] == t[1] || u[k] == t[2]) continue;
                    const double *C = m->P + 3 * (size_t)u[k];
                    double d = n[0] * (C[0] - A0[0]) + n[1] * (C[1] - A0[1]) + n[2] * (C[2] - A0[2]);
                    other++, above += d > tol, below += d < -tol;
                }
                if (other && (above == other || below == other)) continue;
                if (!cross4(m, f, g)) continue;
                int64_t c[3];
                for (int a = 0; a < 3; a++) {
                    c[a] = c0f[a] > c0b[3 * g + a] ? c0f[a] : c0b[3 * g + a];
                    if (c[a] < 0) c[a] = 0;
                    if (c[a] >= dim[a]) c[a] = dim[a] - 1;
                }
                double key = ((double)((c[2] * dim[1] + c[1]) * dim[0] + c[0])) * nt + g;
                if (key < best) best = key, bad[f] = g;
            }
            any |= bad[f] >= 0;
        }
        if (!any) break;
        memset(test, 0, (size_t)nt);
        for (int32_t f = 0; f < nt; f++) {
            if (bad[f] < 0) continue;
            for (int k = 0; k < 6; k++) {
                int32_t v = m->t[3 * (size_t)(k < 3 ? f : bad[f]) + k % 3];
                if (back[v]) continue;
                back[v] = 1, nrev++;
                memcpy(m->P + 3 * (size_t)v, P0 + 3 * (size_t)v, sizeof(double) * 3);
                for (int32_t g = 0; g < nt; g++)
                    for (int j = 0; j < 3; j++) test[g] |= m->t[3 * (size_t)g + j] == v;
            }
        }
    }
    free(c0b), free(test), free(back), free(bad);
    return nrev;
}

int main(void)
{
    /* radix sort: sizes below and above the threaded path, few and many distinct keys, digits that
     * are the same everywhere (skipped), the top digit alone */
    size_t sizes[] = {0, 1, 2, 17, 1000, 65535, 65536, 70001, 300000};
    for (size_t i = 0; i < sizeof sizes / sizeof *sizes; i++) {
        check_sort(sizes[i], 0xf, 0);
        check_sort(sizes[i], ~0ull, 0);
        check_sort(sizes[i], 0xffff0000ffffull, 0x5a00000000000000ull);
        check_sort(sizes[i], 0xffull << 56, 7);
        check_sort(sizes[i], 0, 42);
    }

    /* a random multi-material mesh (every tetrahedron configuration), with two degenerate faces */
    vp_grid g = {6, 6, 5, {1, 1, 1}, {0, 0, 0}};
    uint16_t *ids = malloc(vp_grid_count(&g) * sizeof(uint16_t));
    srand(11);
    for (size_t i = 0; i < vp_grid_count(&g); i++) ids[i] = (uint16_t)(rand() % 4);
    vp_mmesh mm;
    VP_CHECK_OK(vp_mmesh_extract(ids, &g, &mm));
    vp_mesh *m = &mm.m;
    int32_t nt0 = m->nt;
    fprintf(stderr, "random mesh: %d faces, %d nodes\n", m->nt, m->np);
    VP_CHECK(nt0 > 1000);

    /* node faces: every face once per node it has, in face order */
    {
        vp_mesh d;
        VP_CHECK_OK(vp_mesh_alloc(&d, m->np, m->nt + 2, 0));
        memcpy(d.P, m->P, sizeof(double) * 3 * (size_t)m->np);
        memcpy(d.t, m->t, sizeof(int32_t) * 3 * (size_t)m->nt);
        int32_t *x = d.t + 3 * (size_t)m->nt, a = m->t[0], b = m->t[1];
        x[0] = a, x[1] = a, x[2] = b, x[3] = b, x[4] = a, x[5] = b; /* (a a b), (b a b) */
        int32_t *start, *list;
        VP_CHECK_OK(vp_node_faces(&d, &start, &list));
        int bad = 0;
        for (int32_t v = 0; v < d.np; v++) {
            int32_t q = start[v];
            for (int32_t f = 0; f < d.nt; f++) {
                const int32_t *t = d.t + 3 * (size_t)f;
                if (t[0] != v && t[1] != v && t[2] != v) continue;
                bad += q >= start[v + 1] || list[q] != f;
                q++;
            }
            bad += q != start[v + 1];
        }
        VP_CHECK(bad == 0 && start[0] == 0);
        free(start), free(list), vp_mesh_free(&d);
    }

    /* junction edges: against sorting the half-edges with qsort and reading the groups */
    {
        size_t n = 3 * (size_t)m->nt;
        kv *r = malloc(sizeof(kv) * n);
        for (size_t h = 0; h < n; h++) {
            uint32_t a = (uint32_t)m->t[h], b = (uint32_t)m->t[3 * (h / 3) + (h % 3 + 1) % 3];
            r[h] = (kv){a < b ? (uint64_t)a << 32 | b : (uint64_t)b << 32 | a, (int64_t)h, h};
        }
        qsort(r, n, sizeof(kv), kv_cmp);
        uint64_t *key;
        uint8_t *junc;
        size_t ne;
        VP_CHECK_OK(vp_mmesh_edges(&mm, &key, &junc, &ne));
        size_t e = 0, bad = 0, nj = 0;
        int *njn = calloc((size_t)m->np, sizeof(int));
        for (size_t i = 0; i < n; e++) {
            size_t j = i;
            while (j < n && r[j].k == r[i].k) j++;
            int regular = 0;
            if (j - i == 2) {
                int64_t h0 = r[i].v, h1 = r[i + 1].v;
                regular = m->t[h0] != m->t[h1] && mm.side[2 * (h0 / 3)] == mm.side[2 * (h1 / 3)] &&
                          mm.side[2 * (h0 / 3) + 1] == mm.side[2 * (h1 / 3) + 1];
            }
            if (!regular) njn[r[i].k >> 32]++, njn[r[i].k & 0xffffffffu]++, nj++;
            bad += e >= ne || key[e] != r[i].k || junc[e] != !regular;
            i = j;
        }
        fprintf(stderr, "edges: %zu (%zu junction), vp_mmesh_edges %zu\n", e, nj, ne);
        VP_CHECK(bad == 0 && e == ne && nj > 0);
        uint8_t *kind = malloc((size_t)m->np);
        VP_CHECK_OK(vp_mmesh_node_kinds(&mm, kind));
        int kbad = 0;
        for (int32_t v = 0; v < m->np; v++)
            kbad += kind[v] != (njn[v] == 0 ? VP_MM_REGULAR : njn[v] == 2 ? VP_MM_CURVE : VP_MM_CORNER);
        VP_CHECK(kbad == 0);
        free(r), free(key), free(junc), free(njn), free(kind);
    }

    /* untangling: nodes moved at random by up to 0.15 voxel (float positions, as smoothing
     * leaves them), some left in place; the grid version and the all-pairs rule put back the same
     * nodes, and what they leave has no crossing */
    {
        size_t n3 = 3 * (size_t)m->np;
        double *P0 = malloc(sizeof(double) * n3), *Pr = malloc(sizeof(double) * n3);
        memcpy(P0, m->P, sizeof(double) * n3);
        for (int32_t v = 0; v < m->np; v++)
            if (rnd() % 4)
                for (int a = 0; a < 3; a++)
                    m->P[3 * v + a] = (double)(float)(m->P[3 * v + a] + 0.3 * ((double)(rnd() >> 11) / 9007199254740992.0 - 0.5));
        int crossing = 0;
        for (int32_t f = 0; f < m->nt && crossing < 20; f++)
            for (int32_t h2 = f + 1; h2 < m->nt; h2++) crossing += boxes_meet(m, f, h2) && cross4(m, f, h2);
        fprintf(stderr, "untangle: at least %d crossing pairs before\n", crossing);
        VP_CHECK(crossing >= 20);
        memcpy(Pr, m->P, sizeof(double) * n3);
        vp_mesh ref = *m;
        ref.P = Pr;
        int64_t back = -1, back_ref = untangle_ref(&ref, P0);
        VP_CHECK_OK(vp_mesh_untangle(m, P0, &back));
        fprintf(stderr, "untangle: %lld nodes put back (all-pairs rule %lld)\n", (long long)back, (long long)back_ref);
        VP_CHECK(back == back_ref && back > 0);
        VP_CHECK(memcmp(m->P, Pr, sizeof(double) * n3) == 0);
        int left = 0;
        for (int32_t f = 0; f < m->nt; f++)
            for (int32_t h2 = f + 1; h2 < m->nt; h2++) left += boxes_meet(m, f, h2) && cross4(m, f, h2);
        VP_CHECK(left == 0);
        free(P0), free(Pr);
    }
    vp_mmesh_free(&mm);
    free(ids);
    VP_TEST_END();
}
