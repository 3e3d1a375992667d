/* Grid transfers of cell-centred 2x2x2 agglomeration: restriction sums the fine residual over
 * each aggregate (P^T), prolongation copies the coarse correction to its 8 cells (P, piecewise
 * constant), and the Galerkin coarse operator P^T A P is again a 7-point operator whose face
 * conductance is the sum of the 4 fine ones crossing the coarse face: exact under conductivity
 * jumps and masks, since no interpolation across an interface is ever made. */
#include <stdlib.h>
#include <string.h>

#include "vp_mg.h"

static inline size_t row_len(const vp_mg_level *L, size_t r) { return L->off[r + 1] - L->off[r]; }

VP_MG_KERNEL static void restrict_row(const vp_mg_level *F, const double *b, const float *z, const vp_mg_level *C, size_t R,
                                      double *bc, double *res)
{
    const size_t nf1 = (size_t)F->n[1], nc1 = (size_t)C->n[1];
    size_t lenc = row_len(C, R);
    if (!lenc) return;
    const long basec = (long)C->off[R] - C->a[R];
    memset(bc + C->off[R], 0, lenc * sizeof *bc);
    const size_t J = R % nc1, K = R / nc1;
    for (int dk = 0; dk < 2; dk++)
        for (int dj = 0; dj < 2; dj++) {
            size_t jf = 2 * J + (size_t)dj, kf = 2 * K + (size_t)dk;
            if (jf >= nf1 || kf >= (size_t)F->n[2]) continue;
            vp_mg_seg seg[9];
            int ns = vp_mg_row_segments(F, jf + nf1 * kf, z, seg);
            for (int p = 0; p < ns; p++) {
                const vp_mg_seg *q = &seg[p];
                const long m = q->hi - q->lo;
                const double *bq = b + q->s;
#pragma omp simd
                for (long t = 0; t < m; t++) {
                    float d, o; /* preconditioner only: float arithmetic (see vp_mg_seg_cell_f) */
                    vp_mg_seg_cell_f(q, t, &d, &o);
                    res[t] = q->dg[t] >= 0 ? (double)((float)bq[t] - (d * q->x[t] - o)) : 0.0;
                }
                long t = 0;
                double *bcq = bc + basec;
                if (q->lo & 1) bcq[q->lo / 2] += res[t++];
                /* pairs of fine cells into one coarse cell, indexed by the pair (vectorises) */
                double *bp = bcq + (q->lo + t) / 2;
                const double *rp = res + t;
                const long npair = (m - t) / 2;
                for (long u = 0; u < npair; u++) bp[u] += rp[2 * u] + rp[2 * u + 1];
                t += 2 * npair;
                if (t < m) bcq[(q->lo + t) / 2] += res[t];
            }
        }
}

void vp_mg_restrict_residual(const vp_mg_level *F, const double *b, const float *z, const vp_mg_level *C,
                             double *bc)
{
#pragma omp parallel if (F->ncell > VP_MG_PAR_MIN)
    {
        double *res = malloc(((size_t)F->max_span + 2) * sizeof *res);
#pragma omp for schedule(dynamic, 8)
        for (size_t R = 0; R < C->nrow; R++) restrict_row(F, b, z, C, R, bc, res);
        free(res);
    }
}

VP_MG_KERNEL static void prolong_row(const vp_mg_level *F, float *z, const vp_mg_level *C, const float *zc, double scale, size_t r)
{
    const size_t nf1 = (size_t)F->n[1], nc1 = (size_t)C->n[1];
    size_t len = row_len(F, r);
    if (!len) return;
    size_t R = (r % nf1) / 2 + nc1 * ((r / nf1) / 2);
    const long basec = (long)C->off[R] - C->a[R];
    const int a = F->a[r];
    const size_t s0 = F->off[r];
    const float *dg = F->dg + s0;
    float *zr = z + s0;
    const float *zcr = zc + basec;
    /* cell i takes coarse cell i / 2: an odd first cell alone, then pairs (a loop over pairs
     * vectorises; one over cells with the index (a + t) / 2 does not) */
    size_t t = 0;
    if (a & 1) {
        if (dg[0] >= 0) zr[0] += (float)(scale * zcr[a / 2]);
        t = 1;
    }
    const long I0 = (a + (long)t) / 2;
    const size_t npair = (len - t) / 2;
    float *zp = zr + t;
    const float *dp = dg + t;
    for (size_t u = 0; u < npair; u++) {
        const float v = (float)(scale * zcr[I0 + (long)u]);
        zp[2 * u] += dp[2 * u] >= 0 ? v : 0.0f;
        zp[2 * u + 1] += dp[2 * u + 1] >= 0 ? v : 0.0f;
    }
    t += 2 * npair;
    if (t < len && dg[t] >= 0) zr[t] += (float)(scale * zcr[(a + (long)t) / 2]);
}

void vp_mg_prolong_add(const vp_mg_level *F, float *z, const vp_mg_level *C, const float *zc, double scale)
{
#pragma omp parallel for schedule(dynamic, 16) if (F->ncell > VP_MG_PAR_MIN)
    for (size_t r = 0; r < F->nrow; r++) prolong_row(F, z, C, zc, scale, r);
}

vp_status vp_mg_coarsen(const vp_mg_level *F, vp_mg_level *C)
{
    int nc[3];
    for (int d = 0; d < 3; d++) nc[d] = (F->n[d] + 1) / 2;
    const size_t nrowc = (size_t)nc[1] * (size_t)nc[2], nf1 = (size_t)F->n[1];
    int32_t *a = malloc((nrowc ? nrowc : 1) * sizeof *a), *len = malloc((nrowc ? nrowc : 1) * sizeof *len);
    if (!a || !len) {
        free(a);
        free(len);
        return vp_error_set(VP_ERR_MEM, "solver: out of memory coarsening a grid level");
    }
#pragma omp parallel for schedule(static)
    for (size_t R = 0; R < nrowc; R++) {
        int lo = nc[0], hi = -1;
        size_t J = R % (size_t)nc[1], K = R / (size_t)nc[1];
        for (int dk = 0; dk < 2; dk++)
            for (int dj = 0; dj < 2; dj++) {
                size_t jf = 2 * J + (size_t)dj, kf = 2 * K + (size_t)dk;
                if (jf >= nf1 || kf >= (size_t)F->n[2]) continue;
                size_t r = jf + nf1 * kf, l = row_len(F, r);
                if (!l) continue;
                int a0 = F->a[r] / 2, a1 = (F->a[r] + (int)l - 1) / 2;
                if (a0 < lo) lo = a0;
                if (a1 > hi) hi = a1;
            }
        a[R] = hi >= lo ? lo : 0;
        len[R] = hi >= lo ? hi - lo + 1 : 0;
    }
    vp_status st = vp_mg_level_alloc(C, nc, a, len);
    free(a);
    free(len);
    if (st) return st;
    size_t nact = 0;
#pragma omp parallel reduction(+ : nact)
    {
        double *acc = malloc((size_t)(C->max_span + 1) * 4 * sizeof(double));
        char *act = malloc((size_t)C->max_span + 1);
#pragma omp for schedule(dynamic, 8)
        for (size_t R = 0; R < nrowc; R++) {
            size_t lc = row_len(C, R);
            if (!lc) continue;
            memset(acc, 0, lc * 4 * sizeof(double));
            memset(act, 0, lc);
            const int ac = C->a[R];
            size_t J = R % (size_t)nc[1], K = R / (size_t)nc[1];
            for (int dk = 0; dk < 2; dk++)
                for (int dj = 0; dj < 2; dj++) {
                    size_t jf = 2 * J + (size_t)dj, kf = 2 * K + (size_t)dk;
                    if (jf >= nf1 || kf >= (size_t)F->n[2]) continue;
                    size_t r = jf + nf1 * kf, l = row_len(F, r);
                    const int af = F->a[r];
                    for (size_t t = 0; t < l; t++) {
                        size_t c = F->off[r] + t;
                        if (F->dg[c] < 0) continue;
                        int i = af + (int)t, I = i / 2 - ac;
                        act[I] = 1;
                        acc[4 * I + 3] += F->dg[c];
                        if (i & 1) acc[4 * I + 0] += F->g[0][c];
                        if (dj) acc[4 * I + 1] += F->g[1][c];
                        if (dk) acc[4 * I + 2] += F->g[2][c];
                    }
                }
            const size_t s0 = C->off[R];
            for (size_t t = 0; t < lc; t++) {
                for (int d = 0; d < 3; d++) C->g[d][s0 + t] = (float)acc[4 * t + (size_t)d];
                C->dg[s0 + t] = act[t] ? (float)acc[4 * t + 3] : -1.0f;
                nact += act[t];
            }
        }
        free(acc);
        free(act);
    }
    C->n_active = nact;
    return VP_OK;
}

/* The row kernels for the fused sweeps (mg_smooth.c) through plain functions: a cloned
 * (VP_MG_KERNEL) function with external linkage gets an ifunc resolver of default visibility
 * whatever -fvisibility says, which would leave libvoxphantom.so; one call per row costs nothing
 * beside the row's work. */
void vp_mg_restrict_row(const vp_mg_level *F, const double *b, const float *z, const vp_mg_level *C, size_t R, double *bc,
                        double *res)
{
    restrict_row(F, b, z, C, R, bc, res);
}

void vp_mg_prolong_row(const vp_mg_level *F, float *z, const vp_mg_level *C, const float *zc, double scale, size_t r)
{
    prolong_row(F, z, C, zc, scale, r);
}
