/* Red-black Gauss-Seidel on a span level, in place. Cells of one colour couple only to the
 * other colour, so a sweep is exact whatever the order of its rows as long as every cell of the
 * second colour sees its neighbours' new first-colour values and every first-colour cell the old
 * second-colour ones. The sweep order (red-black before, black-red after the coarse correction)
 * makes the V/W-cycle a symmetric operator, as CG requires.
 *
 * One pass instead of two (a wavefront): the planes are cut into blocks; in a block, row s of the
 * second colour is updated right after row s + n1 of the first (one plane ahead), while that
 * plane's data are still in cache, so each cell is read from memory once per sweep. The first
 * colour of each block's first and last planes is updated beforehand (phase 1): the rows of the
 * neighbouring blocks that the wavefront reads across a block boundary are then final (first
 * colour) or still old (second colour), as the two-pass sweep has them, whatever order the
 * threads take the blocks in. The result is the two-pass sweep's, bit for bit. */
#include <math.h>
#include <omp.h>
#include <stdlib.h>

#include "vp_blocksum.h"
#include "vp_mg.h"

/* The half-sweep of one colour on row r (from_zero: z taken as 0 on entry, the other colour's
 * cells set to 0); with bz != NULL adds b . z of the row after the update. The loops run over the
 * cells of the colour only (stride 2: the compiler vectorises them with interleaved loads), so
 * the update of the other colour is not computed and thrown away. given: the row's ng segments
 * with z as the operand (vp_mg_row_segments), or NULL to build them. */
VP_MG_KERNEL static void row_update(const vp_mg_level *L, size_t r, const double *b, float *z, int colour, int from_zero,
                       double *bz, const vp_mg_seg *given, int ng)
{
    vp_mg_seg own[9];
    const vp_mg_seg *seg = given;
    int ns = ng;
    if (!seg) ns = vp_mg_row_segments(L, r, z, own), seg = own;
    const size_t n1 = (size_t)L->n[1];
    const int parity = (int)((r % n1 + r / n1 + (size_t)colour) & 1);
    for (int p = 0; p < ns; p++) {
        const vp_mg_seg *q = &seg[p];
        float *zq = z + q->s;
        const double *bq = b + q->s;
        const long m = q->hi - q->lo;
        const long first = (q->lo - parity) & 1;
        if (from_zero) { /* the first colour sees zero neighbours: z = b / diag */
#pragma omp simd
            for (long t = first; t < m; t += 2) {
                float d = q->dg[t] + q->gx[t - 1] + q->gx[t] + q->gym[t] + q->gy[t] + q->gzm[t] + q->gz[t];
                const int ok = (q->dg[t] >= 0) & (d > 0);
                const float v = (float)bq[t] / (ok ? d : 1.0f);
                zq[t] = ok ? v : 0.0f;
            }
#pragma omp simd
            for (long t = 1 - first; t < m; t += 2) zq[t] = 0.0f;
            continue;
        }
        /* (zq is q->x: the loop writes cells of one colour and reads only the other's) */
#pragma omp simd
        for (long t = first; t < m; t += 2) {
            float d, o;
            vp_mg_seg_cell_f(q, t, &d, &o);
            const int ok = (q->dg[t] >= 0) & (d > 0);
            const float v = ((float)bq[t] + o) / (ok ? d : 1.0f); /* no division by 0 to guard */
            zq[t] = ok ? v : 0.0f;
        }
        if (bz) {
            double acc = 0;
#pragma omp simd reduction(+ : acc)
            for (long t = 0; t < m; t++) acc += bq[t] * (double)zq[t];
            *bz += acc;
        }
    }
}

/* add += z on row r */
static void add_row(const vp_mg_level *L, const float *z, float *add, size_t r)
{
    for (size_t c = L->off[r]; c < L->off[r + 1]; c++) add[c] += z[c];
}

/* One sweep and what rides on its pass over the level. */
typedef struct {
    int c0;                 /* the colour updated first */
    int from_zero;          /* z = 0 on entry (it need not be cleared) */
    int dot;                /* return b . z after the sweep (CG's r.z, saving CG a pass) */
    double *res;            /* != NULL: res = b - A z after the sweep (a W-cycle's next visit) */
    float *add;             /* != NULL: add += z after the sweep (its correction to the first visit's) */
    const vp_mg_level *C;   /* != NULL: after the sweep bc = P^T (b - A z) on C */
    double *bc;
    const vp_mg_level *Cp;  /* != NULL: before the sweep z += scale * P zc from Cp */
    const float *zc;
    double scale;
} sweep_job;

static void sum_block(void *ctx, size_t lo, size_t hi, double *acc)
{
    const double *v = ctx;
    double s = 0;
    for (size_t i = lo; i < hi; i++) s += v[i];
    *acc = s;
}

size_t vp_mg_plane_blocks(const vp_mg_level *L, int par, size_t *nb)
{
    const size_t n2 = (size_t)L->n[2], nt = par ? (size_t)omp_get_max_threads() : 1;
    size_t bk = (n2 + 4 * nt - 1) / (4 * nt);
    if (bk < 8) bk = 8;
    bk += bk & 1;
    *nb = (n2 + bk - 1) / bk;
    return bk;
}

/* The rows of the prolongation: a block's first two and last two planes before the sweep (phase
 * 0: what phase 1 reads across block boundaries), the others two planes ahead of the second
 * colour on the wavefront. The restriction: the coarse rows of a block's inner coarse planes
 * one plane behind the second colour, those of its first and last coarse planes after the sweep
 * (phase 3: their fine rows need the neighbouring blocks' final z). The residual needs a row's six
 * neighbours final: one plane behind the second colour, a block's first and last planes after
 * the sweep (phase 3). add += z needs the row itself final: right after its second colour. */
static double sweep(const vp_mg_level *L, const double *b, float *z, const sweep_job *w)
{
    const size_t n1 = (size_t)L->n[1], n2 = (size_t)L->n[2], nc1 = w->C ? (size_t)w->C->n[1] : 0;
    const int par = L->ncell > VP_MG_PAR_MIN, c0 = w->c0;
    size_t nb;
    const size_t bk = vp_mg_plane_blocks(L, par, &nb);
    if (w->from_zero) z[0] = z[L->ncell + 1] = 0;
    /* b . z row by row, added up in row order afterwards (the same on any number of threads) */
    double *row_bz = w->dot ? calloc(L->nrow ? L->nrow : 1, sizeof *row_bz) : NULL;
#pragma omp parallel if (par)
    {
        double *res = w->C ? malloc(((size_t)L->max_span + 2) * sizeof *res) : NULL;
        /* the segments of the rows whose first colour runs on the wavefront, kept for their second
         * colour n1 rows later: a ring of n1 + 1 rows (building them costs about 200 instructions
         * per row and call; without the memory each call builds its own) */
        vp_mg_seg(*ring)[9] = malloc((n1 + 1) * sizeof *ring);
        int *ring_ns = ring ? malloc((n1 + 1) * sizeof *ring_ns) : NULL;
        if (!ring_ns) free(ring), ring = NULL;
        if (w->Cp) { /* phase 0 */
#pragma omp for schedule(dynamic, 16)
            for (size_t q = 0; q < 4 * nb * n1; q++) {
                const size_t blk = q / (4 * n1), k0 = blk * bk, k1 = k0 + bk < n2 ? k0 + bk : n2;
                const size_t which = (q / n1) % 4, k = which < 2 ? k0 + which : k1 + which - 4;
                if (k >= k1 || (which >= 2 && k < k0 + 2)) continue; /* (outside, or done as which 0, 1) */
                vp_mg_prolong_row(L, z, w->Cp, w->zc, w->scale, q % n1 + n1 * k);
            }
        }
        /* phase 1: the first colour on the first and last plane of every block */
#pragma omp for schedule(dynamic, 16)
        for (size_t q = 0; q < 2 * nb * n1; q++) {
            const size_t r = vp_mg_edge_row(L, bk, q);
            if (r != (size_t)-1) row_update(L, r, b, z, c0, w->from_zero, NULL, NULL, 0);
        }
        /* phase 2: the wavefront, the first colour one plane ahead of the second */
#pragma omp for schedule(dynamic, 1)
        for (size_t blk = 0; blk < nb; blk++) {
            const size_t k0 = blk * bk, k1 = k0 + bk < n2 ? k0 + bk : n2;
            const size_t r0 = k0 * n1, r1 = k1 * n1;
            for (size_t s = r0, ss = 0; s < r1; s++, ss = ss == n1 ? 0 : ss + 1) {
                if (w->Cp && s + 4 * n1 < r1) vp_mg_prolong_row(L, z, w->Cp, w->zc, w->scale, s + 2 * n1);
                /* the ring slot of row s + n1 ((s + n1 - r0) mod (n1 + 1); that of row s is ss) */
                const size_t sa = ss ? ss - 1 : n1;
                if (s + 2 * n1 < r1) {
                    const vp_mg_seg *g = NULL;
                    if (ring) ring_ns[sa] = vp_mg_row_segments(L, s + n1, z, ring[sa]), g = ring[sa];
                    row_update(L, s + n1, b, z, c0, w->from_zero, NULL, g, ring_ns ? ring_ns[sa] : 0);
                }
                /* row s's segments are in the ring when its first colour ran on this wavefront */
                const int kept = ring && s >= r0 + n1 && s + n1 < r1;
                row_update(L, s, b, z, 1 - c0, 0, row_bz ? row_bz + s : NULL, kept ? ring[ss] : NULL,
                           kept ? ring_ns[ss] : 0);
                if (w->add) add_row(L, z, w->add, s);
                if (s < r0 + n1) continue;
                if (w->res && s >= r0 + 2 * n1) vp_mg_residual_row(L, b, z, w->res, s - n1);
                if (!w->C) continue;
                /* fine row f = s - n1 and its neighbours are final: when f is the last fine row of
                 * a coarse row of an inner coarse plane (fine planes k0 + 2 .. k1 - 2), restrict it */
                const size_t f = s - n1, jf = f % n1, kf = f / n1;
                if ((kf & 1) && kf >= k0 + 3 && kf + 2 <= k1 && ((jf & 1) || jf + 1 == n1))
                    vp_mg_restrict_row(L, b, z, w->C, jf / 2 + nc1 * (kf / 2), w->bc, res);
            }
        }
        if (w->C) { /* phase 3 */
#pragma omp for schedule(dynamic, 16)
            for (size_t q = 0; q < 2 * nb * nc1; q++) {
                const size_t blk = q / (2 * nc1), k0 = blk * bk, k1 = k0 + bk < n2 ? k0 + bk : n2;
                const size_t K = (q / nc1) & 1 ? (k1 - 1) / 2 : k0 / 2;
                if ((q / nc1) & 1 && K == k0 / 2) continue;
                vp_mg_restrict_row(L, b, z, w->C, q % nc1 + nc1 * K, w->bc, res);
            }
        }
        if (w->res) { /* phase 3 of the residual: every block's first and last plane */
#pragma omp for schedule(dynamic, 16)
            for (size_t q = 0; q < 2 * nb * n1; q++) {
                const size_t r = vp_mg_edge_row(L, bk, q);
                if (r != (size_t)-1) vp_mg_residual_row(L, b, z, w->res, r);
            }
        }
        free(res);
        free(ring), free(ring_ns);
    }
    double bz = NAN; /* (no memory for the rows' sums: the caller takes a separate pass) */
    if (row_bz) vp_blocksum(L->nrow, 16, 1, par, sum_block, row_bz, &bz);
    free(row_bz);
    return bz;
}

void vp_mg_smooth_from_zero(const vp_mg_level *L, const double *b, float *z)
{
    const sweep_job w = {.c0 = 0, .from_zero = 1};
    sweep(L, b, z, &w);
}

void vp_mg_smooth(const vp_mg_level *L, const double *b, float *z, int forward)
{
    const sweep_job w = {.c0 = !forward};
    sweep(L, b, z, &w);
}

void vp_mg_smooth_post(const vp_mg_level *L, const double *b, float *z, int forward, const vp_mg_post *post)
{
    const vp_mg_post none = {0}, *o = post ? post : &none;
    const sweep_job w = {.c0 = !forward, .dot = o->bz != NULL, .res = o->res, .add = o->add};
    const double bz = sweep(L, b, z, &w);
    if (o->bz) *o->bz = bz;
}

void vp_mg_smooth_restrict(const vp_mg_level *L, const double *b, float *z, int from_zero, const vp_mg_level *C,
                           double *bc)
{
    const sweep_job w = {.c0 = 0, .from_zero = from_zero, .C = C, .bc = bc};
    sweep(L, b, z, &w);
}

void vp_mg_prolong_smooth(const vp_mg_level *L, const double *b, float *z, const vp_mg_level *C, const float *zc,
                          double scale, const vp_mg_post *post)
{
    const vp_mg_post none = {0}, *o = post ? post : &none;
    const sweep_job w = {.c0 = 1, .dot = o->bz != NULL, .res = o->res, .add = o->add, .Cp = C, .zc = zc,
                         .scale = scale};
    const double bz = sweep(L, b, z, &w);
    if (o->bz) *o->bz = bz;
}

VP_MG_KERNEL static void residual_row(const vp_mg_level *L, const double *b, const float *z, double *w, size_t r)
{
    {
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

void vp_mg_residual_row(const vp_mg_level *L, const double *b, const float *z, double *w, size_t r)
{
    residual_row(L, b, z, w, r);
}

void vp_mg_residual(const vp_mg_level *L, const double *b, const float *z, double *w)
{
#pragma omp parallel for schedule(dynamic, 16) if (L->ncell > VP_MG_PAR_MIN)
    for (size_t r = 0; r < L->nrow; r++) residual_row(L, b, z, w, r);
}
