/* Keeps node moves that are free of crossings: after a smoothing pass, the nodes of every face that
 * crosses another face go back to their positions before the pass, and the faces around the nodes
 * put back are tested again, until no face crosses (at worst every node is back, and the mesh
 * before the pass had no crossing). Faces are binned on a uniform grid as sorted (cell, face)
 * pairs; the test is vp_tris_cross. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_topology.h"

typedef struct {
    double lo[3], h;
    int64_t dim[3];
    uint64_t *key;
    int64_t *face;
    size_t n;
} bins;

/* Cells of the box of face t over the node positions P and (when P0 is not NULL) P0. */
static void cell_range(const bins *B, const double *P, const double *P0, const int32_t *t, int64_t c0[3], int64_t c1[3])
{
    for (int a = 0; a < 3; a++) {
        double lo = INFINITY, hi = -INFINITY;
        for (int k = 0; k < 3; k++) {
            double x = P[3 * (size_t)t[k] + a], y = P0 ? P0[3 * (size_t)t[k] + a] : x;
            lo = x < lo ? x : lo, hi = x > hi ? x : hi;
            lo = y < lo ? y : lo, hi = y > hi ? y : hi;
        }
        c0[a] = (int64_t)floor((lo - B->lo[a]) / B->h), c1[a] = (int64_t)floor((hi - B->lo[a]) / B->h);
        if (c0[a] < 0) c0[a] = 0;
        if (c1[a] >= B->dim[a]) c1[a] = B->dim[a] - 1;
        if (c1[a] < c0[a]) c1[a] = c0[a];
    }
}

/* Bins of every face's box over both positions of its nodes, so that they stay valid whichever
 * nodes are put back. */
static vp_status bins_build(bins *B, const vp_mesh *m, const double *P0)
{
    memset(B, 0, sizeof *B);
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, len = 0;
    for (int32_t v = 0; v < m->np; v++)
        for (int a = 0; a < 3; a++) {
            double x = m->P[3 * (size_t)v + a], y = P0[3 * (size_t)v + a];
            lo[a] = x < lo[a] ? x : lo[a], hi[a] = x > hi[a] ? x : hi[a];
            lo[a] = y < lo[a] ? y : lo[a], hi[a] = y > hi[a] ? y : hi[a];
        }
    for (int32_t f = 0; f < m->nt; f++) {
        const double *a = m->P + 3 * (size_t)m->t[3 * (size_t)f], *b = m->P + 3 * (size_t)m->t[3 * (size_t)f + 1];
        len += sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
    }
    double ext = fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2]));
    B->h = fmax(len / (m->nt ? m->nt : 1), ext / 2000.0);
    if (!(B->h > 0)) B->h = 1;
    for (int a = 0; a < 3; a++) B->lo[a] = lo[a], B->dim[a] = (int64_t)((hi[a] - lo[a]) / B->h) + 1;
    size_t n = 0;
    for (int pass = 0; pass < 2; pass++) {
        if (pass) {
            B->key = malloc(sizeof(uint64_t) * (n ? n : 1)), B->face = malloc(sizeof(int64_t) * (n ? n : 1));
            if (!B->key || !B->face) return vp_error_set(VP_ERR_MEM, "smooth: out of memory");
            n = 0;
        }
        for (int32_t f = 0; f < m->nt; f++) {
            int64_t c0[3], c1[3];
            cell_range(B, m->P, P0, m->t + 3 * (size_t)f, c0, c1);
            for (int64_t z = c0[2]; z <= c1[2]; z++)
                for (int64_t y = c0[1]; y <= c1[1]; y++)
                    for (int64_t x = c0[0]; x <= c1[0]; x++, n++)
                        if (pass) B->key[n] = (uint64_t)((z * B->dim[1] + y) * B->dim[0] + x), B->face[n] = f;
        }
    }
    B->n = n;
    return vp_sort_keys(B->key, B->face, n);
}

static size_t first_at(const bins *B, uint64_t k)
{
    size_t a = 0, b = B->n;
    while (a < b) {
        size_t c = (a + b) / 2;
        if (B->key[c] < k) a = c + 1;
        else b = c;
    }
    return a;
}

static void box_of(const double *P, const int32_t *t, double b[6])
{
    for (int a = 0; a < 3; a++) {
        b[a] = fmin(P[3 * (size_t)t[0] + a], fmin(P[3 * (size_t)t[1] + a], P[3 * (size_t)t[2] + a]));
        b[3 + a] = fmax(P[3 * (size_t)t[0] + a], fmax(P[3 * (size_t)t[1] + a], P[3 * (size_t)t[2] + a]));
    }
}

/* The first face in f's cells that f crosses, or -1. A pair counts when it crosses in any of the
 * orientations the tissues' surfaces will give it (each face as it is or reversed), because the
 * floating-point test of a pair that only touches can differ between them. */
static int32_t crosses_any(const bins *B, const vp_mesh *m, const uint8_t *test, int32_t f)
{
    const int32_t *t = m->t + 3 * (size_t)f;
    const double *A[3] = {m->P + 3 * (size_t)t[0], m->P + 3 * (size_t)t[1], m->P + 3 * (size_t)t[2]};
    const double *Ar[3] = {A[0], A[2], A[1]};
    double bf[6], bg[6], nA[3], e1[3], e2[3];
    box_of(m->P, t, bf);
    for (int a = 0; a < 3; a++) e1[a] = A[1][a] - A[0][a], e2[a] = A[2][a] - A[0][a];
    nA[0] = e1[1] * e2[2] - e1[2] * e2[1], nA[1] = e1[2] * e2[0] - e1[0] * e2[2], nA[2] = e1[0] * e2[1] - e1[1] * e2[0];
    double tol = 1e-6 * sqrt(nA[0] * nA[0] + nA[1] * nA[1] + nA[2] * nA[2]) * B->h;
    int64_t c0[3], c1[3];
    cell_range(B, m->P, NULL, t, c0, c1);
    for (int64_t z = c0[2]; z <= c1[2]; z++)
        for (int64_t y = c0[1]; y <= c1[1]; y++)
            for (int64_t x = c0[0]; x <= c1[0]; x++)
                for (size_t i = first_at(B, (uint64_t)((z * B->dim[1] + y) * B->dim[0] + x));
                     i < B->n && B->key[i] == (uint64_t)((z * B->dim[1] + y) * B->dim[0] + x); i++) {
                    int32_t g = (int32_t)B->face[i];
                    if (g == f || (test[g] && g < f)) continue; /* a pair of tested faces: once */
                    const int32_t *u = m->t + 3 * (size_t)g;
                    box_of(m->P, u, bg);
                    if (bf[0] > bg[3] || bg[0] > bf[3] || bf[1] > bg[4] || bg[1] > bf[4] || bf[2] > bg[5] || bg[2] > bf[5])
                        continue;
                    const double *C[3] = {m->P + 3 * (size_t)u[0], m->P + 3 * (size_t)u[1], m->P + 3 * (size_t)u[2]};
                    /* g's own nodes all clearly on one side of f's plane: g meets that plane at most in
                     * nodes shared with f, on f's border, so neither can pass through the other */
                    int above = 0, below = 0, other = 0;
                    for (int k = 0; k < 3; k++) {
                        if (u[k] == t[0] || u[k] == t[1] || u[k] == t[2]) continue;
                        double d = nA[0] * (C[k][0] - A[0][0]) + nA[1] * (C[k][1] - A[0][1]) + nA[2] * (C[k][2] - A[0][2]);
                        other++, above += d > tol, below += d < -tol;
                    }
                    if (other && (above == other || below == other)) continue;
                    const double *Cr[3] = {C[0], C[2], C[1]};
                    if (vp_tris_cross(A, C) || vp_tris_cross(Ar, C) || vp_tris_cross(A, Cr) || vp_tris_cross(Ar, Cr))
                        return g;
                }
    return -1;
}

vp_status vp_mesh_untangle(vp_mesh *m, const double *P0, int64_t *reverted)
{
    uint8_t *test = malloc((size_t)(m->nt ? m->nt : 1));
    int32_t *bad = malloc(sizeof(int32_t) * (size_t)(m->nt ? m->nt : 1));
    uint8_t *back = calloc((size_t)(m->np ? m->np : 1), 1);
    int32_t *fs = NULL, *fl = NULL;
    vp_status s = test && bad && back ? vp_node_faces(m, &fs, &fl) : vp_error_set(VP_ERR_MEM, "smooth: out of memory");
    int64_t nrev = 0;
    /* first round: the faces with a node that moved */
    for (int32_t f = 0; !s && f < m->nt; f++) {
        test[f] = 0;
        for (int k = 0; k < 3; k++) {
            const double *p = m->P + 3 * (size_t)m->t[3 * (size_t)f + k], *q = P0 + 3 * (size_t)m->t[3 * (size_t)f + k];
            if (p[0] != q[0] || p[1] != q[1] || p[2] != q[2]) test[f] = 1;
        }
    }
    bins B;
    memset(&B, 0, sizeof B);
    if (!s) s = bins_build(&B, m, P0);
    for (int round = 0; !s; round++) {
        int64_t nbad = 0;
#pragma omp parallel for schedule(dynamic, 4096) reduction(+ : nbad)
        for (int32_t f = 0; f < m->nt; f++) {
            bad[f] = test[f] ? crosses_any(&B, m, test, f) : -1;
            nbad += bad[f] >= 0;
        }
        if (!nbad) break;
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
    }
    free(B.key), free(B.face);
    free(test), free(bad), free(back), free(fs), free(fl);
    if (reverted) *reverted = nrev;
    return s;
}
