/* The matrix-free 7-point operator on a span level: (A x)_c = (dg_c + sum_f g_f) x_c -
 * sum_f g_f x_nb(f). Each row is split where a neighbour row's span starts or ends, so that the
 * stencil loop over a segment has no bounds tests and vectorises (see vp_mg.h). */
#include <stdlib.h>

#include "vp_blocksum.h"
#include "vp_mg.h"

/* The cuts of row r: where a neighbour row's span starts or ends inside r's span. */
static int row_cuts(const vp_mg_level *L, size_t r, int32_t *lo_out, uint8_t *nb_out)
{
    size_t len = L->off[r + 1] - L->off[r];
    if (!len) return 0;
    const int a = L->a[r], b = a + (int)len;
    const size_t n1 = (size_t)L->n[1];
    const size_t j = r % n1, k = r / n1;
    size_t rn[4] = {r - 1, r + 1, r - n1, r + n1};
    int ok[4] = {j > 0, j + 1 < n1, k > 0, k + 1 < (size_t)L->n[2]};
    int nlo[4], nhi[4];
    int cut[10], nc = 0;
    cut[nc++] = a;
    cut[nc++] = b;
    for (int q = 0; q < 4; q++) {
        nlo[q] = nhi[q] = 0;
        if (!ok[q]) continue;
        size_t ln = L->off[rn[q] + 1] - L->off[rn[q]];
        if (!ln) {
            ok[q] = 0;
            continue;
        }
        nlo[q] = L->a[rn[q]];
        nhi[q] = nlo[q] + (int)ln;
        if (nlo[q] > a && nlo[q] < b) cut[nc++] = nlo[q];
        if (nhi[q] > a && nhi[q] < b) cut[nc++] = nhi[q];
    }
    for (int p = 1; p < nc; p++) /* insertion sort of <= 10 values */
        for (int q = p; q > 0 && cut[q - 1] > cut[q]; q--) {
            int t = cut[q];
            cut[q] = cut[q - 1];
            cut[q - 1] = t;
        }
    int ns = 0;
    for (int p = 0; p + 1 < nc; p++) {
        int lo = cut[p], hi = cut[p + 1];
        if (hi <= lo) continue;
        uint8_t m = 0;
        for (int d = 0; d < 4; d++)
            if (ok[d] && nlo[d] <= lo && hi <= nhi[d]) m |= (uint8_t)(1u << d);
        if (lo_out) lo_out[ns] = lo, nb_out[ns] = m;
        ns++;
    }
    return ns;
}

vp_status vp_mg_level_segments(vp_mg_level *L)
{
    L->seg_off = malloc((L->nrow + 1) * sizeof *L->seg_off);
    if (!L->seg_off) return VP_ERR_MEM;
    uint32_t t = 0;
    for (size_t r = 0; r < L->nrow; r++) {
        L->seg_off[r] = t;
        t += (uint32_t)row_cuts(L, r, NULL, NULL);
    }
    L->seg_off[L->nrow] = t;
    L->seg_lo = malloc(((size_t)t + 1) * sizeof *L->seg_lo);
    L->seg_nb = malloc((size_t)t + 1);
    if (!L->seg_lo || !L->seg_nb) return VP_ERR_MEM;
#pragma omp parallel for schedule(static)
    for (size_t r = 0; r < L->nrow; r++) row_cuts(L, r, L->seg_lo + L->seg_off[r], L->seg_nb + L->seg_off[r]);
    return VP_OK;
}

int vp_mg_row_segments(const vp_mg_level *L, size_t r, const float *x, vp_mg_seg seg[9])
{
    const uint32_t s0 = L->seg_off[r], ns = L->seg_off[r + 1] - s0;
    if (!ns) return 0;
    const int a = L->a[r], b = a + (int)(L->off[r + 1] - L->off[r]);
    const long base = (long)L->off[r] - a;
    const size_t n1 = (size_t)L->n[1];
    const size_t rn[4] = {r - 1, r + 1, r - n1, r + n1};
    for (uint32_t p = 0; p < ns; p++) {
        vp_mg_seg *q = &seg[p];
        const int lo = L->seg_lo[s0 + p], hi = p + 1 < ns ? L->seg_lo[s0 + p + 1] : b;
        const uint8_t m = L->seg_nb[s0 + p];
        q->lo = lo;
        q->hi = hi;
        q->s = base + lo;
        q->gx = L->g[0] + q->s;
        q->gy = L->g[1] + q->s;
        q->gz = L->g[2] + q->s;
        q->dg = L->dg + q->s;
        q->x = x + q->s;
        const float *gn[4], *xn[4];
        for (int d = 0; d < 4; d++) {
            if (m & (1u << d)) {
                long sn = (long)L->off[rn[d]] - L->a[rn[d]] + lo;
                gn[d] = L->g[1 + d / 2] + sn;
                xn[d] = x + sn;
            } else {
                gn[d] = L->zeros;
                xn[d] = L->zeros;
            }
        }
        q->gym = gn[0];
        q->xym = xn[0];
        q->xyp = xn[1];
        q->gzm = gn[2];
        q->xzm = xn[2];
        q->xzp = xn[3];
    }
    return (int)ns;
}

/* One cell's term of x . A x in single precision: dgc x_c^2 (0 outside the solve, dgc < 0) and its
 * three + faces' g (x_c - x_nb)^2, in this order (vp_mg_energy forms link cells' terms again with
 * the same operations) */
static inline float energy_term(float dgc, float xc, float gx, float gy, float gz, float xx, float xy, float xz)
{
    const float dx = xc - xx, dy = xc - xy, dz = xc - xz;
    const float c = dgc >= 0 ? dgc * xc * xc : 0.0f;
    return c + gx * dx * dx + gy * dy * dy + gz * dz * dz;
}

/* x . A x as the sum over faces of g (x_i - x_j)^2 plus dg x^2: every term is positive, so single
 * precision per cell loses nothing to cancellation (A x itself cancels: diag x_c against its
 * neighbours), and each cell visits only its three + faces. */
VP_MG_KERNEL static double energy_row(const vp_mg_level *L, const float *x, size_t r)
{
    double e = 0;
    vp_mg_seg seg[9];
    int ns = vp_mg_row_segments(L, r, x, seg);
    for (int p = 0; p < ns; p++) {
        /* a copy of the segment: read through seg[] inside a reduction loop, its pointers are
         * not hoisted and gcc leaves the loop scalar */
        const vp_mg_seg Q = seg[p], *q = &Q;
        const long m = q->hi - q->lo;
#pragma omp simd reduction(+ : e)
        for (long t = 0; t < m; t++)
            e += (double)energy_term(q->dg[t], q->x[t], q->gx[t], q->gy[t], q->gz[t], q->x[t + 1], q->xyp[t], q->xzp[t]);
    }
    return e;
}

typedef struct {
    const vp_mg_level *L;
    const float *p;
    double alpha, *x, *r;
} row_job;

static void energy_block(void *ctx, size_t lo, size_t hi, double *acc)
{
    const row_job *j = ctx;
    double e = 0;
    for (size_t r = lo; r < hi; r++) e += energy_row(j->L, j->p, r);
    *acc = e;
}

double vp_mg_energy(const vp_mg_level *L, const float *x)
{
    row_job j = {.L = L, .p = x};
    double e;
    vp_blocksum(L->nrow, 16, 1, L->ncell > VP_MG_PAR_MIN, energy_block, &j, &e);
    /* The edge links. dg holds (1 + VP_MG_LINK_DAMP) g of each at its cells (mg_links.c), and the
     * energy of a nearly constant x (CG's late search directions: the body's potential against
     * the pads) is small beside dg x^2 there: taken off in double, its float rounding was most of
     * p . A p and CG stalled (the 2 mm head's V0 1.7e-5 off at 1e-8). So each link cell's term is
     * taken back as energy_row formed it, the same float operations, and formed again with its dg
     * before the links; the links' energy is added as g (x_a - x_c)^2. In list order. */
    for (size_t q = 0; q < L->nlinkcell; q++) {
        const size_t *c = L->link_cell + 4 * q, x0 = c[0];
        const float gx = L->g[0][x0], gy = L->g[1][x0], gz = L->g[2][x0], dg = L->dg[x0];
        /* (dg0 where dg >= 0: a cell outside the solve keeps its 0) */
        const float own = energy_term(dg >= 0 ? L->link_dg0[q] : dg, x[x0], gx, gy, gz, x[c[1]], x[c[2]], x[c[3]]);
        e += (double)own - (double)energy_term(dg, x[x0], gx, gy, gz, x[c[1]], x[c[2]], x[c[3]]);
    }
    for (size_t q = 0; q < L->nlink; q++) {
        const double d = (double)x[L->link_a[q]] - x[L->link_c[q]];
        e += L->link_g[q] * d * d;
    }
    return e;
}

/* x += alpha p, r -= alpha A p with A p computed here, in double (the recursive residual must
 * follow the true one to the tolerance): CG keeps no q = A p vector (8 bytes per cell), and this
 * pass reads g, dg and p (20 bytes) where storing q and reading it back moved 16. */
VP_MG_KERNEL static double update_row(const vp_mg_level *L, const float *p, double alpha, double *x, double *rv,
                                      size_t r)
{
    double rr = 0;
    vp_mg_seg seg[9];
    int ns = vp_mg_row_segments(L, r, p, seg);
    for (int k = 0; k < ns; k++) {
        const vp_mg_seg Q = seg[k], *q = &Q; /* (a copy: see energy_row) */
        double *xq = x + q->s, *rq = rv + q->s;
        const long m = q->hi - q->lo;
#pragma omp simd reduction(+ : rr)
        for (long t = 0; t < m; t++) {
            double d, o;
            vp_mg_seg_cell(q, t, &d, &o);
            const double v = q->dg[t] >= 0 ? d * q->x[t] - o : 0.0;
            xq[t] += alpha * q->x[t];
            const double rn = rq[t] - alpha * v;
            rq[t] = rn;
            rr += rn * rn;
        }
    }
    return rr;
}

static void update_block(void *ctx, size_t lo, size_t hi, double *acc)
{
    const row_job *j = ctx;
    double rr = 0;
    for (size_t k = lo; k < hi; k++) rr += update_row(j->L, j->p, j->alpha, j->x, j->r, k);
    *acc = rr;
}

double vp_mg_cg_update(const vp_mg_level *L, const float *p, double alpha, double *x, double *r)
{
    row_job j = {.L = L, .p = p, .alpha = alpha, .x = x, .r = r};
    double rr;
    vp_blocksum(L->nrow, 16, 1, L->ncell > VP_MG_PAR_MIN, update_block, &j, &rr);
    /* the edge links: A p at a less g (al p_a + p_c) than dg's (1 + al) g gave (al =
     * VP_MG_LINK_DAMP), likewise at c, and r . r
     * corrected for the cells they change (in list order: the same sum on any number of
     * threads) */
    for (size_t q = 0; q < L->nlink; q++) {
        const size_t a = L->link_a[q], c = L->link_c[q];
        const double al = VP_MG_LINK_DAMP, ga = alpha * L->link_g[q];
        const double ra = r[a] + ga * (al * p[a] + p[c]), rc = r[c] + ga * (al * p[c] + p[a]);
        rr += ra * ra - r[a] * r[a] + rc * rc - r[c] * r[c];
        r[a] = ra, r[c] = rc;
    }
    return rr;
}

/* y = A x with x in double (the true residual, a warm start's A x0). The segments are built on
 * dg, a float array indexed as x is, so that q->x* - dg is a neighbour's storage index and the
 * level's zero row stands for an absent neighbour; the double operand reads those indices, and
 * zd (max_span + 2 zeros) where the row is absent. The sums run in the order of the stencil's
 * faces, as vp_fd_stencil lists them. */
VP_MG_KERNEL static void apply_double_row(const vp_mg_level *L, const double *x, const double *zd, double *y, size_t r)
{
    vp_mg_seg seg[9];
    const int ns = vp_mg_row_segments(L, r, L->dg, seg);
    for (int k = 0; k < ns; k++) {
        const vp_mg_seg Q = seg[k], *q = &Q; /* (a copy: see energy_row) */
        const double *xc = x + q->s;
#define NB(P) ((P) == L->zeros ? zd : x + ((P) - L->dg))
        const double *xym = NB(q->xym), *xyp = NB(q->xyp), *xzm = NB(q->xzm), *xzp = NB(q->xzp);
#undef NB
        double *yq = y + q->s;
        const long m = q->hi - q->lo;
#pragma omp simd
        for (long t = 0; t < m; t++) {
            const double gxm = q->gx[t - 1], gxp = q->gx[t], gym = q->gym[t], gyp = q->gy[t], gzm = q->gzm[t],
                         gzp = q->gz[t];
            const double d = (double)q->dg[t] + gxm + gxp + gym + gyp + gzm + gzp;
            const double o = gxm * xc[t - 1] + gxp * xc[t + 1] + gym * xym[t] + gyp * xyp[t] + gzm * xzm[t] + gzp * xzp[t];
            yq[t] = q->dg[t] >= 0 ? d * xc[t] - o : 0.0;
        }
    }
}

vp_status vp_mg_apply_double(const vp_mg_level *L, const double *x, double *y)
{
    double *zd = calloc((size_t)L->max_span + 2, sizeof *zd);
    if (!zd) return vp_error_set(VP_ERR_MEM, "solver: out of memory for A x");
    y[0] = y[L->ncell + 1] = 0;
#pragma omp parallel for schedule(dynamic, 16) if (L->ncell > VP_MG_PAR_MIN)
    for (size_t r = 0; r < L->nrow; r++) apply_double_row(L, x, zd, y, r);
    for (size_t q = 0; q < L->nlink; q++) { /* the edge links: g (al x_a + x_c) off dg's (1 + al) g at a */
        const size_t a = L->link_a[q], c = L->link_c[q];
        const double g = L->link_g[q], al = VP_MG_LINK_DAMP;
        y[a] -= g * (al * x[a] + x[c]), y[c] -= g * (al * x[c] + x[a]);
    }
    free(zd);
    return VP_OK;
}
