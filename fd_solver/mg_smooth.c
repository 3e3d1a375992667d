/* Red-black Gauss-Seidel on a span level, in place. Cells of one colour couple only to the
 * other colour, so each half-sweep is one parallel loop over rows. The sweep order (red-black
 * before, black-red after the coarse correction) makes the V/W-cycle a symmetric operator, as CG
 * requires. */
#include <stdlib.h>

#include "vp_mg.h"

/* dot != NULL: also returns b . z after the sweep (the preconditioned residual's r.z for CG,
 * saving CG a pass over r and z) */
static double half_sweep(const vp_mg_level *L, const double *b, float *z, int colour, int dot)
{
    const size_t n1 = (size_t)L->n[1];
    double bz = 0;
#pragma omp parallel if (L->ncell > VP_MG_PAR_MIN) reduction(+ : bz)
    {
        /* the update is computed for every cell of a segment (one vectorised loop) and stored for
         * one colour only: cheaper than a strided scalar loop */
        float *buf = malloc(((size_t)L->max_span + 2) * sizeof *buf);
#pragma omp for schedule(dynamic, 16)
        for (size_t r = 0; r < L->nrow; r++) {
            vp_mg_seg seg[9];
            int ns = vp_mg_row_segments(L, r, z, seg);
            const int parity = (int)((r % n1 + r / n1 + (size_t)colour) & 1);
            for (int p = 0; p < ns; p++) {
                const vp_mg_seg *q = &seg[p];
                float *zq = z + q->s;
                const double *bq = b + q->s;
                const long m = q->hi - q->lo;
#pragma omp simd
                for (long t = 0; t < m; t++) {
                    float d, o;
                    vp_mg_seg_cell_f(q, t, &d, &o);
                    const int ok = (q->dg[t] >= 0) & (d > 0);
                    const float v = ((float)bq[t] + o) / (ok ? d : 1.0f); /* no division by 0 to guard */
                    buf[t] = ok ? v : 0.0f;
                }
                const long first = (q->lo - parity) & 1;
                if (dot) {
                    double acc = 0;
#pragma omp simd reduction(+ : acc)
                    for (long t = 0; t < m; t++) acc += bq[t] * (double)((t & 1) == first ? buf[t] : q->x[t]);
                    bz += acc;
                }
                for (long t = first; t < m; t += 2) zq[t] = buf[t];
            }
        }
        free(buf);
    }
    return bz;
}

/* The first forward sweep from z = 0: the red cells see zero neighbours (z = b / diag), the
 * black ones are then a normal half-sweep; no clearing pass and no neighbour reads needed. */
void vp_mg_smooth_from_zero(const vp_mg_level *L, const double *b, float *z)
{
    const size_t n1 = (size_t)L->n[1];
    z[0] = z[L->ncell + 1] = 0;
#pragma omp parallel for schedule(dynamic, 16) if (L->ncell > VP_MG_PAR_MIN)
    for (size_t r = 0; r < L->nrow; r++) {
        vp_mg_seg seg[9];
        int ns = vp_mg_row_segments(L, r, z, seg);
        const int parity = (int)((r % n1 + r / n1) & 1);
        for (int p = 0; p < ns; p++) {
            const vp_mg_seg *q = &seg[p];
            float *zq = z + q->s;
            const double *bq = b + q->s;
            const long m = q->hi - q->lo;
            const long red = (q->lo - parity) & 1;
#pragma omp simd
            for (long t = 0; t < m; t++) {
                float d = q->dg[t] + q->gx[t - 1] + q->gx[t] + q->gym[t] + q->gy[t] + q->gzm[t] + q->gz[t];
                const int ok = (q->dg[t] >= 0) & (d > 0) & ((t & 1) == red);
                const float v = (float)bq[t] / (ok ? d : 1.0f);
                zq[t] = ok ? v : 0.0f;
            }
        }
    }
    half_sweep(L, b, z, 1, 0);
}

void vp_mg_smooth(const vp_mg_level *L, const double *b, float *z, int forward)
{
    half_sweep(L, b, z, forward ? 0 : 1, 0);
    half_sweep(L, b, z, forward ? 1 : 0, 0);
}

double vp_mg_smooth_dot(const vp_mg_level *L, const double *b, float *z, int forward)
{
    half_sweep(L, b, z, forward ? 0 : 1, 0);
    return half_sweep(L, b, z, forward ? 1 : 0, 1);
}

void vp_mg_residual(const vp_mg_level *L, const double *b, const float *z, double *w)
{
#pragma omp parallel for schedule(dynamic, 16) if (L->ncell > VP_MG_PAR_MIN)
    for (size_t r = 0; r < L->nrow; r++) {
        vp_mg_seg seg[9];
        int ns = vp_mg_row_segments(L, r, z, seg);
        for (int p = 0; p < ns; p++) {
            const vp_mg_seg *q = &seg[p];
            const long m = q->hi - q->lo;
#pragma omp simd
            for (long t = 0; t < m; t++) {
                float d, o;
                vp_mg_seg_cell_f(q, t, &d, &o);
                w[q->s + t] = q->dg[t] >= 0 ? (double)((float)b[q->s + t] - (d * q->x[t] - o)) : 0.0;
            }
        }
    }
}
