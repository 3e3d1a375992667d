/* Keeps node moves that are free of crossings: after a smoothing pass, the nodes of every face that
 * crosses another face go back to their positions before the pass, and the faces around the nodes
 * put back are tested again, until no face crosses (at worst every node is back, and the mesh
 * before the pass had no crossing). Faces are binned on a uniform grid, each row of cells (y, z)
 * holding its (x, face) entries sorted, built by counting in parallel; the test is vp_tris_cross. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_topology.h"
#include "vp_log.h"
#include "vp_memory.h"

/* An entry: x << 53 | face << 22 | eighths << 4 | flags. Flag bit a is set when the cell is the
 * first of the face's cells along axis a, so that a query meets each face once, in the first cell
 * the two share. The eighths (3 bits each: x from, x to, y from, ..., z to) say which part of the
 * cell the face's box covers, at a resolution of an eighth of a cell, so that most faces in a
 * query's cells are passed over without reading them. */
#define ENT_X(e) ((int64_t)((e) >> 53))
#define ENT_FACE(e) ((int32_t)(((e) >> 22) & 0x7fffffffu))
#define ENT_EIGHTHS(e, i) ((int64_t)((e) >> (4 + 3 * (i))) & 7)

typedef struct {
    double lo[3], h;
    int64_t dim[3];
    size_t *row;   /* dim[1] dim[2] + 1: where the entries of row (y, z) start */
    uint64_t *ent; /* sorted within each row, hence by (cell, face) */
    float *box;    /* 6 per face: its box over the current positions, rounded outwards */
} bins;

/* Cells of the box of face t over the node positions P and (when P0 is not NULL) P0; e0, e1: the
 * box's ends in eighths of a cell (floor of 8 times the coordinate in cells). */
static void cell_range(const bins *B, const double *P, const double *P0, const int32_t *t, int64_t c0[3], int64_t c1[3],
                       int64_t e0[3], int64_t e1[3])
{
    for (int a = 0; a < 3; a++) {
        double lo = INFINITY, hi = -INFINITY;
        for (int k = 0; k < 3; k++) {
            double x = P[3 * (size_t)t[k] + a], y = P0 ? P0[3 * (size_t)t[k] + a] : x;
            lo = x < lo ? x : lo, hi = x > hi ? x : hi;
            lo = y < lo ? y : lo, hi = y > hi ? y : hi;
        }
        double u0 = (lo - B->lo[a]) / B->h, u1 = (hi - B->lo[a]) / B->h;
        c0[a] = (int64_t)floor(u0), c1[a] = (int64_t)floor(u1);
        e0[a] = (int64_t)floor(8 * u0), e1[a] = (int64_t)floor(8 * u1);
        if (c0[a] < 0) c0[a] = 0;
        if (c1[a] >= B->dim[a]) c1[a] = B->dim[a] - 1;
        if (c1[a] < c0[a]) c1[a] = c0[a];
    }
}

/* Where in cell c (0..7) a box end at e eighths lies: 0 before the cell, 7 after it. */
static inline int64_t eighth_in(int64_t e, int64_t c)
{
    int64_t q = e - 8 * c;
    return q < 0 ? 0 : q > 7 ? 7 : q;
}

static void box_of(const double *P, const int32_t *t, double b[6])
{
    for (int a = 0; a < 3; a++) {
        double x = P[3 * (size_t)t[0] + a], y = P[3 * (size_t)t[1] + a], z = P[3 * (size_t)t[2] + a];
        double lo = x < y ? x : y, hi = x > y ? x : y;
        b[a] = z < lo ? z : lo, b[3 + a] = z > hi ? z : hi;
    }
}

static void box_store(bins *B, const vp_mesh *m, int32_t f)
{
    double b[6];
    box_of(m->P, m->t + 3 * (size_t)f, b);
    float *o = B->box + 6 * (size_t)f;
    for (int a = 0; a < 3; a++) o[a] = vp_float_down(b[a]), o[3 + a] = vp_float_up(b[3 + a]);
}

/* Sorts a row's entries (keys unique: any sort gives the one order): quicksort on the median of
 * three, the pivot left out of both parts, insertion sort below 16. */
static void sort_u64(uint64_t *a, size_t n)
{
    while (n > 16) {
        size_t m = n / 2, z = n - 1;
        size_t k = a[0] < a[m] ? (a[m] < a[z] ? m : a[0] < a[z] ? z : 0) : (a[0] < a[z] ? 0 : a[m] < a[z] ? z : m);
        uint64_t p = a[k], x;
        a[k] = a[z], a[z] = p;
        size_t s = 0;
        for (size_t i = 0; i < z; i++)
            if (a[i] < p) x = a[i], a[i] = a[s], a[s++] = x;
        a[z] = a[s], a[s] = p;
        /* [0, s) < p < (s, n): recurse into the smaller part, loop on the larger */
        if (s < n - s - 1) sort_u64(a, s), a += s + 1, n -= s + 1;
        else sort_u64(a + s + 1, n - s - 1), n = s;
    }
    for (size_t i = 1; i < n; i++) {
        uint64_t x = a[i];
        size_t j = i;
        for (; j > 0 && a[j - 1] > x; j--) a[j] = a[j - 1];
        a[j] = x;
    }
}

/* Bins of every face's box over both positions of its nodes, so that they stay valid whichever
 * nodes are put back: count per row, place, sort each row. */
static vp_status bins_build(bins *B, const vp_mesh *m, const double *P0)
{
    memset(B, 0, sizeof *B);
    double l0 = INFINITY, l1 = INFINITY, l2 = INFINITY, h0 = -INFINITY, h1 = -INFINITY, h2 = -INFINITY, len = 0;
#pragma omp parallel for schedule(static) reduction(min : l0, l1, l2) reduction(max : h0, h1, h2)
    for (int32_t v = 0; v < m->np; v++) {
        const double *p = m->P + 3 * (size_t)v, *q = P0 + 3 * (size_t)v;
        l0 = fmin(l0, fmin(p[0], q[0])), l1 = fmin(l1, fmin(p[1], q[1])), l2 = fmin(l2, fmin(p[2], q[2]));
        h0 = fmax(h0, fmax(p[0], q[0])), h1 = fmax(h1, fmax(p[1], q[1])), h2 = fmax(h2, fmax(p[2], q[2]));
    }
    double lo[3] = {l0, l1, l2}, hi[3] = {h0, h1, h2};
    /* the mean edge in face order (the sum's rounding fixes the cells, hence which pair is found first) */
    for (int32_t f = 0; f < m->nt; f++) {
        const double *a = m->P + 3 * (size_t)m->t[3 * (size_t)f], *b = m->P + 3 * (size_t)m->t[3 * (size_t)f + 1];
        len += sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
    }
    double ext = fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2]));
    B->h = fmax(len / (m->nt ? m->nt : 1), ext / 2000.0);
    if (!(B->h > 0)) B->h = 1;
    for (int a = 0; a < 3; a++) B->lo[a] = lo[a], B->dim[a] = (int64_t)((hi[a] - lo[a]) / B->h) + 1;
    size_t nrow = (size_t)(B->dim[1] * B->dim[2]), nt = (size_t)m->nt;
    B->row = vp_calloc_huge(nrow + 1, sizeof(size_t));
    B->box = vp_malloc_huge(sizeof(float) * 6 * (nt ? nt : 1));
    if (!B->row || !B->box) return vp_error_set(VP_ERR_MEM, "smooth: out of memory");
    size_t *row = B->row;
#pragma omp parallel for schedule(static)
    for (int32_t f = 0; f < m->nt; f++) {
        int64_t c0[3], c1[3], e0[3], e1[3];
        cell_range(B, m->P, P0, m->t + 3 * (size_t)f, c0, c1, e0, e1);
        size_t nx = (size_t)(c1[0] - c0[0] + 1);
        for (int64_t z = c0[2]; z <= c1[2]; z++)
            for (int64_t y = c0[1]; y <= c1[1]; y++) {
#pragma omp atomic
                row[z * B->dim[1] + y + 1] += nx;
            }
        box_store(B, m, f);
    }
    for (size_t r = 0; r < nrow; r++) row[r + 1] += row[r];
    B->ent = vp_malloc_huge(sizeof(uint64_t) * (row[nrow] ? row[nrow] : 1));
    if (!B->ent) return vp_error_set(VP_ERR_MEM, "smooth: out of memory");
    /* place with row[r] as the cursor of row r (it ends at the start of row r + 1), then shift */
#pragma omp parallel for schedule(static)
    for (int32_t f = 0; f < m->nt; f++) {
        int64_t c0[3], c1[3], e0[3], e1[3];
        cell_range(B, m->P, P0, m->t + 3 * (size_t)f, c0, c1, e0, e1);
        for (int64_t z = c0[2]; z <= c1[2]; z++)
            for (int64_t y = c0[1]; y <= c1[1]; y++) {
                size_t at, nx = (size_t)(c1[0] - c0[0] + 1);
#pragma omp atomic capture
                {
                    at = row[z * B->dim[1] + y];
                    row[z * B->dim[1] + y] += nx;
                }
                uint64_t yz = (uint64_t)(y == c0[1]) << 1 | (uint64_t)(z == c0[2]) << 2 |
                              (uint64_t)eighth_in(e0[1], y) << 10 | (uint64_t)eighth_in(e1[1], y) << 13 |
                              (uint64_t)eighth_in(e0[2], z) << 16 | (uint64_t)eighth_in(e1[2], z) << 19;
                for (int64_t x = c0[0]; x <= c1[0]; x++)
                    B->ent[at++] = (uint64_t)x << 53 | (uint64_t)f << 22 | yz | (uint64_t)(x == c0[0]) |
                                   (uint64_t)eighth_in(e0[0], x) << 4 | (uint64_t)eighth_in(e1[0], x) << 7;
            }
    }
    memmove(row + 1, row, sizeof(size_t) * nrow);
    row[0] = 0;
#pragma omp parallel for schedule(dynamic, 256)
    for (size_t r = 0; r < nrow; r++) sort_u64(B->ent + row[r], row[r + 1] - row[r]);
    return VP_OK;
}

static void bins_free(bins *B) { free(B->row), free(B->ent), free(B->box); }

/* What the pair test needs of a face: its nodes and their positions, its box, its normal (unit
 * length not needed) and the tolerance of the plane test below. */
typedef struct {
    const int32_t *t;
    const double *A[3];
    double box[6], n[3], tol;
} face_rec;

static void face_rec_make(const bins *B, const vp_mesh *m, int32_t f, face_rec *F)
{
    F->t = m->t + 3 * (size_t)f;
    for (int k = 0; k < 3; k++) F->A[k] = m->P + 3 * (size_t)F->t[k];
    box_of(m->P, F->t, F->box);
    double e1[3], e2[3];
    for (int a = 0; a < 3; a++) e1[a] = F->A[1][a] - F->A[0][a], e2[a] = F->A[2][a] - F->A[0][a];
    F->n[0] = e1[1] * e2[2] - e1[2] * e2[1], F->n[1] = e1[2] * e2[0] - e1[0] * e2[2], F->n[2] = e1[0] * e2[1] - e1[1] * e2[0];
    F->tol = 1e-6 * sqrt(F->n[0] * F->n[0] + F->n[1] * F->n[1] + F->n[2] * F->n[2]) * B->h;
}

/* Do face F and face g cross in any of the orientations the tissues' surfaces will give them (each
 * face as it is or reversed)? A pair counts then, because the floating-point test of a pair that
 * only touches can differ between them. */
static int pair_crosses(const vp_mesh *m, const face_rec *F, int32_t g)
{
    const int32_t *u = m->t + 3 * (size_t)g, *t = F->t;
    const double *bf = F->box, *const *A = F->A;
    double bg[6];
    box_of(m->P, u, bg);
    if (bf[0] > bg[3] || bg[0] > bf[3] || bf[1] > bg[4] || bg[1] > bf[4] || bf[2] > bg[5] || bg[2] > bf[5]) return 0;
    const double *C[3] = {m->P + 3 * (size_t)u[0], m->P + 3 * (size_t)u[1], m->P + 3 * (size_t)u[2]};
    /* g's own nodes all clearly on one side of F's plane: g meets that plane at most in nodes
     * shared with F, on F's border, so neither can pass through the other */
    int above = 0, below = 0, other = 0;
    for (int k = 0; k < 3; k++) {
        if (u[k] == t[0] || u[k] == t[1] || u[k] == t[2]) continue;
        double d = F->n[0] * (C[k][0] - A[0][0]) + F->n[1] * (C[k][1] - A[0][1]) + F->n[2] * (C[k][2] - A[0][2]);
        other++, above += d > F->tol, below += d < -F->tol;
    }
    return !(other && (above == other || below == other)) && vp_tris_cross_any(A, C);
}

/* The first face in f's cells that f crosses (pair_crosses), or -1. The faces are met in the order
 * of the cells (z, y, x), each once (in the first cell the two share), and by index within a cell. */
static int32_t crosses_any(const bins *B, const vp_mesh *m, const uint8_t *test, int32_t f)
{
    face_rec F;
    face_rec_make(B, m, f, &F);
    const double *bf = F.box;
    int64_t c0[3], c1[3], q0[3], q1[3];
    cell_range(B, m->P, NULL, F.t, c0, c1, q0, q1);
    for (int64_t z = c0[2]; z <= c1[2]; z++)
        for (int64_t y = c0[1]; y <= c1[1]; y++) {
            const uint64_t *e = B->ent + B->row[z * B->dim[1] + y], *end = B->ent + B->row[z * B->dim[1] + y + 1];
            uint64_t need = ((uint64_t)(y == c0[1]) ? 0 : 2) | ((uint64_t)(z == c0[2]) ? 0 : 4);
            int64_t ylo = eighth_in(q0[1], y), yhi = eighth_in(q1[1], y), zlo = eighth_in(q0[2], z), zhi = eighth_in(q1[2], z);
            for (size_t n = (size_t)(end - e); n > 0;) { /* first entry at x >= c0[0] */
                size_t half = n / 2;
                if (ENT_X(e[half]) < c0[0]) e += half + 1, n -= half + 1;
                else n = half;
            }
            for (; e < end && ENT_X(*e) <= c1[0]; e++) {
                int64_t x = ENT_X(*e);
                uint64_t fl = *e & 7, nd = need | (x == c0[0] ? 0 : 1);
                /* met in an earlier cell, or the two boxes apart within this one */
                if ((fl & nd) != nd) continue;
                if ((ENT_EIGHTHS(*e, 0) > eighth_in(q1[0], x)) | (eighth_in(q0[0], x) > ENT_EIGHTHS(*e, 1)) |
                    (ENT_EIGHTHS(*e, 2) > yhi) | (ylo > ENT_EIGHTHS(*e, 3)) | (ENT_EIGHTHS(*e, 4) > zhi) |
                    (zlo > ENT_EIGHTHS(*e, 5)))
                    continue;
                int32_t g = ENT_FACE(*e);
                if (g == f || (test[g] && g < f)) continue; /* a pair of tested faces: once */
                const float *gb = B->box + 6 * (size_t)g;
                if (bf[0] > gb[3] || gb[0] > bf[3] || bf[1] > gb[4] || gb[1] > bf[4] || bf[2] > gb[5] || gb[2] > bf[5])
                    continue;
                if (pair_crosses(m, &F, g)) return g;
            }
        }
    return -1;
}

/* Does any face cross another with one of the two tested? The same answer as crosses_any >= 0 for
 * some tested face, found cell by cell: each pair of a cell's entries once, in the first cell the
 * two faces' boxes share (the cell at the larger of their first cells along each axis, where one
 * of the two has its flag), after the eighths, the test flags and the float boxes; the record of
 * the first face of a pair is made once for all its pairs in the cell. The face-by-face scan meets
 * each pair from both faces (and reads the neighbour's data each time); at 1 mm the first round
 * finds nothing, so this answer alone ends the untangling there. */
static int any_crossing(const bins *B, const vp_mesh *m, const uint8_t *test)
{
    int found = 0;
    const size_t nrow = (size_t)(B->dim[1] * B->dim[2]);
#pragma omp parallel for schedule(dynamic, 64)
    for (size_t r = 0; r < nrow; r++) {
        const uint64_t *e = B->ent + B->row[r], *end = B->ent + B->row[r + 1];
        while (e < end && !__atomic_load_n(&found, __ATOMIC_RELAXED)) {
            size_t n = 1;
            while (e + n < end && ENT_X(e[n]) == ENT_X(*e)) n++;
            for (size_t i = 0; i + 1 < n && !__atomic_load_n(&found, __ATOMIC_RELAXED); i++) {
                int32_t f = ENT_FACE(e[i]);
                const float *bf = B->box + 6 * (size_t)f;
                face_rec F; /* made at f's first pair past the filters */
                int made = 0;
                for (size_t j = i + 1; j < n; j++) {
                    uint64_t a = e[i], b = e[j];
                    if (((a | b) & 7) != 7) continue; /* not the first cell the two share */
                    if ((ENT_EIGHTHS(a, 0) > ENT_EIGHTHS(b, 1)) | (ENT_EIGHTHS(b, 0) > ENT_EIGHTHS(a, 1)) |
                        (ENT_EIGHTHS(a, 2) > ENT_EIGHTHS(b, 3)) | (ENT_EIGHTHS(b, 2) > ENT_EIGHTHS(a, 3)) |
                        (ENT_EIGHTHS(a, 4) > ENT_EIGHTHS(b, 5)) | (ENT_EIGHTHS(b, 4) > ENT_EIGHTHS(a, 5)))
                        continue;
                    int32_t g = ENT_FACE(b);
                    if (!test[f] && !test[g]) continue;
                    const float *gb = B->box + 6 * (size_t)g;
                    if (bf[0] > gb[3] || gb[0] > bf[3] || bf[1] > gb[4] || gb[1] > bf[4] || bf[2] > gb[5] || gb[2] > bf[5])
                        continue;
                    if (!made) face_rec_make(B, m, f, &F), made = 1;
                    if (pair_crosses(m, &F, g)) {
                        __atomic_store_n(&found, 1, __ATOMIC_RELAXED);
                        break;
                    }
                }
            }
            e += n;
        }
    }
    return found;
}

vp_status vp_mesh_untangle(vp_mesh *m, const double *P0, int64_t *reverted)
{
    uint8_t *test = vp_malloc_huge((size_t)(m->nt ? m->nt : 1));
    int32_t *bad = vp_malloc_huge(sizeof(int32_t) * (size_t)(m->nt ? m->nt : 1));
    uint8_t *back = vp_calloc_huge((size_t)(m->np ? m->np : 1), 1);
    int32_t *fs = NULL, *fl = NULL;
    vp_status s = test && bad && back ? VP_OK : vp_error_set(VP_ERR_MEM, "smooth: out of memory");
    int64_t nrev = 0;
    /* first round: the faces with a node that moved */
#pragma omp parallel for schedule(static)
    for (int32_t f = 0; f < (s ? 0 : m->nt); f++) {
        test[f] = 0;
        for (int k = 0; k < 3; k++) {
            const double *p = m->P + 3 * (size_t)m->t[3 * (size_t)f + k], *q = P0 + 3 * (size_t)m->t[3 * (size_t)f + k];
            if (p[0] != q[0] || p[1] != q[1] || p[2] != q[2]) test[f] = 1;
        }
    }
    bins B;
    memset(&B, 0, sizeof B);
    double t0 = vp_time_now();
    if (!s) s = bins_build(&B, m, P0);
    vp_log_debug("untangle: bins %.2f s, %zu entries", vp_time_now() - t0, B.row ? B.row[B.dim[1] * B.dim[2]] : 0);
    for (int round = 0; !s; round++) {
        t0 = vp_time_now();
        int64_t nbad = 0;
        /* the first round: whether any pair crosses at all, known sooner cell by cell */
        int none = round == 0 && !any_crossing(&B, m, test);
#pragma omp parallel for schedule(dynamic, 4096) reduction(+ : nbad)
        for (int32_t f = 0; f < (none ? 0 : m->nt); f++) {
            bad[f] = test[f] ? crosses_any(&B, m, test, f) : -1;
            nbad += bad[f] >= 0;
        }
        vp_log_debug("untangle: round %d: %lld crossing face(s), %.2f s", round, (long long)nbad, vp_time_now() - t0);
        if (!nbad) break;
        if (!fs && (s = vp_node_faces(m, &fs, &fl))) break; /* needed once a face crosses */
        /* every new crossing has a face with a node moved since the last test (the tested faces),
         * and two faces with all nodes put back do not cross: put back the nodes of both faces of
         * each pair found, then test the faces around them; each round puts back a node or ends */
        memset(test, 0, (size_t)m->nt);
        for (int32_t f = 0; f < m->nt; f++) {
            if (bad[f] < 0) continue;
            for (int k = 0; k < 6; k++) {
                int32_t v = m->t[3 * (size_t)(k < 3 ? f : bad[f]) + k % 3];
                if (back[v]) continue;
                back[v] = 1, nrev++;
                memcpy(m->P + 3 * (size_t)v, P0 + 3 * (size_t)v, sizeof(double) * 3);
                for (int32_t i = fs[v]; i < fs[v + 1]; i++) test[fl[i]] = 1;
            }
        }
        for (int32_t f = 0; f < m->nt; f++)
            if (test[f]) box_store(&B, m, f); /* the faces around the nodes put back */
    }
    bins_free(&B);
    free(test), free(bad), free(back), free(fs), free(fl);
    if (reverted) *reverted = nrev;
    return s;
}
