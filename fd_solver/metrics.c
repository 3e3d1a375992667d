/* Tissue and region metrics of a solution: volume, the study's average vertical and horizontal
 * current densities (Eq. 5.1: Jz_avg = mean |Jz|, Jxy_avg = mean sqrt(Jx^2 + Jy^2)), mean |E|
 * and |J|, and for grey matter the |E| percentiles and focality as SimNIBS reports them (volume
 * above 50% and 75% of the 99.9th percentile). One box of the grid at a time
 * (vp_solve_metrics_box, fd_solver/vp_metrics_box.h): the native solver's box is the whole grid,
 * a PETSc rank's its own part, whose sums and order statistics the caller's reduction joins. */
#include "vp_metrics_box.h"
#include "vp_regions.h"
#include "vp_solve.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static int cmp_float(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return (x > y) - (x < y);
}

static void swap_float(float *a, float *b)
{
    const float t = *a;
    *a = *b, *b = t;
}

/* Moves the k-th smallest of x[0 .. n-1] (no NaN) to x[k], the ones before it no larger and the
 * ones after it no smaller: Hoare's selection with a median-of-three pivot and a three-way
 * partition (runs of equal values, the zeros of cells without a field, end a round), qsort past
 * 64 rounds. O(n), where sorting the 2.5 M grey-matter values of the 1 mm head took a serial
 * pass of n log n for the three order statistics above the 95th percentile. */
static void select_kth(float *x, size_t n, size_t k)
{
    size_t lo = 0, hi = n;
    for (int round = 0; hi - lo > 16; round++) {
        if (round == 64) break;
        const float a = x[lo], b = x[lo + (hi - lo) / 2], c = x[hi - 1];
        const float pv = a < b ? (b < c ? b : a < c ? c : a) : (a < c ? a : b < c ? c : b);
        size_t lt = lo, i = lo, gt = hi; /* [lo, lt) < pv, [lt, i) = pv, [gt, hi) > pv */
        while (i < gt) {
            if (x[i] < pv) swap_float(&x[lt++], &x[i++]);
            else if (x[i] > pv) swap_float(&x[i], &x[--gt]);
            else i++;
        }
        if (k < lt) hi = lt;
        else if (k >= gt) lo = gt;
        else return;
    }
    qsort(x + lo, hi - lo, sizeof *x, cmp_float);
}

static float kth_sorted(void *ctx, float *x, size_t n, size_t k)
{
    (void)ctx, (void)n;
    return x[k];
}

static const vp_metrics_reduce one_box = {NULL, kth_sorted, NULL};

/* The lower of the two order statistics that percentile p of n > 0 values lies between. */
static size_t pct_low(size_t n, double p) { return (size_t)floor(p / 100.0 * (double)(n - 1)); }

/* Percentile p of the n values of all boxes by linear interpolation between order statistics
 * (x: this box's nloc values, sorted when red is one_box). */
static double percentile_kth(const vp_metrics_reduce *red, float *x, size_t nloc, size_t n, double p)
{
    if (n == 0) return NAN;
    const double pos = p / 100.0 * (double)(n - 1);
    const size_t i = pct_low(n, p);
    if (i >= n - 1) return red->kth(red->ctx, x, nloc, n - 1);
    double f = pos - (double)i;
    return (1 - f) * red->kth(red->ctx, x, nloc, i) + f * red->kth(red->ctx, x, nloc, i + 1);
}

double vp_percentile(float *x, size_t n, double p)
{
    qsort(x, n, sizeof *x, cmp_float);
    return percentile_kth(&one_box, x, n, n, p);
}

/* Sums per class (tissue row or region row): count, |Jz|, |Jxy|, |E|, |J|. */
enum { A_N, A_JZ, A_JXY, A_E, A_J, A_K };
enum { NBLK = 64 }; /* blocks of rows summed apart */

static void fill_row(vp_metric_row *row, const double *m, double voxel_m3)
{
    row->n_cells = (size_t)m[A_N];
    row->volume_m3 = m[A_N] * voxel_m3;
    double inv = m[A_N] > 0 ? 1.0 / m[A_N] : NAN;
    row->jz_avg = m[A_JZ] * inv;
    row->jxy_avg = m[A_JXY] * inv;
    row->e_mean = m[A_E] * inv;
    row->j_mean = m[A_J] * inv;
}

static void add_cell(double *m, const float *J, const float *E)
{
    double jx = J[0], jy = J[1], jz = J[2], ex = E[0], ey = E[1], ez = E[2];
    m[A_N] += 1;
    if (!isfinite(jx)) return; /* no current there: counts in the volume only */
    m[A_JZ] += fabs(jz);
    m[A_JXY] += sqrt(jx * jx + jy * jy);
    m[A_E] += sqrt(ex * ex + ey * ey + ez * ez);
    m[A_J] += sqrt(jx * jx + jy * jy + jz * jz);
}

vp_status vp_solve_metrics_box(vp_solution *sol, const vp_labels *v, const vp_metrics_box *b,
                               const vp_metrics_reduce *red)
{
    vp_metrics *mt = &sol->metrics;
    const vp_grid *g = &sol->dom.grid;
    const vp_field_row_fn fn = b->fields;
    const void *ctx = b->fields_ctx;
    /* the owned box's rows (j, k) and cells i0 .. i1 - 1; the arrays' rows of an[0] cells */
    const int i0 = b->lo[0], i1 = b->hi[0], bny = b->hi[1] - b->lo[1], bnx = i1 - i0;
    const size_t ax = (size_t)b->an[0], axy = ax * (size_t)b->an[1];
    const double voxel_m3 = vp_grid_voxel_mm3(g) * 1e-9;
    const int nt = mt->n_tissue;
    /* without a regions layer: grey matter, white matter and the whole brain (which holds the
     * other two) as regions, from the tissue classes (fd_solver/vp_regions.h) */
    const int layer = b->regions && v->regions_table.n > 0;
    uint8_t def_of[VP_DEFAULT_REGIONS], ndef = 0;
    uint8_t *dmask = layer ? NULL : calloc(65536, 1);
    if (!layer && dmask)
        for (int r = 0; r < VP_DEFAULT_REGIONS; r++) {
            int any = 0;
            for (int t = 0; t < sol->tissues.n; t++)
                if (vp_default_region_has(r, sol->tissues.rows[t].name))
                    dmask[sol->tissues.rows[t].id] |= (uint8_t)(1u << ndef), any = 1;
            if (any) def_of[ndef++] = (uint8_t)r;
        }
    const int nreg = layer ? v->regions_table.n : ndef;
    int16_t *row_t = malloc(65536 * sizeof(int16_t)), *row_r = malloc(65536 * sizeof(int16_t));
    vp_status st = VP_OK;
    float *egm = NULL;
    size_t *gm_off = NULL;
    double *acc = NULL;
    if (!row_t || !row_r || (!layer && !dmask)) {
        st = vp_error_set(VP_ERR_MEM, "metrics: out of memory");
        goto done;
    }
    for (int i = 0; i < 65536; i++) row_t[i] = row_r[i] = -1;
    for (int r = 0; r < nt; r++) row_t[mt->tissue[r].id] = (int16_t)r;
    free(mt->region);
    mt->region = NULL, mt->n_region = 0;
    if (nreg > 0) {
        mt->region = calloc((size_t)nreg, sizeof(vp_metric_row));
        if (!mt->region) {
            st = vp_error_set(VP_ERR_MEM, "metrics: out of memory");
            goto done;
        }
        mt->n_region = nreg;
        for (int r = 0; r < nreg; r++) {
            vp_metric_row *row = &mt->region[r];
            if (layer) {
                const vp_tissue *t = &v->regions_table.rows[r];
                row_r[t->id] = (int16_t)r;
                snprintf(row->name, sizeof row->name, "%s", t->name);
                row->id = t->id;
            } else {
                snprintf(row->name, sizeof row->name, "%s", vp_default_region_names[def_of[r]]);
                row->id = (uint16_t)(def_of[r] + 1);
            }
            row->sigma = NAN, row->S = NAN, row->S_fd = NAN, row->power_W = NAN;
        }
    }
    /* grey matter |E|: each row's cells go to its own stretch of one array (order does not
     * matter: the percentiles sort it) */
    const vp_tissue *gm = vp_tissue_find_class(&sol->tissues, VP_CLASS_GM);
    const size_t nrow = bny > 0 && bnx > 0 && b->hi[2] > b->lo[2] ? (size_t)bny * (size_t)(b->hi[2] - b->lo[2]) : 0;
#define BOX_ROW(arr, r) ((arr) + (size_t)(b->lo[1] + (int)((r) % (size_t)bny) - b->alo[1]) * ax + \
                         (size_t)(b->lo[2] + (int)((r) / (size_t)bny) - b->alo[2]) * axy + (size_t)(i0 - b->alo[0]))
    size_t ngm = 0;
    if (gm) {
        gm_off = calloc(nrow + 1, sizeof *gm_off);
        if (!gm_off) {
            st = vp_error_set(VP_ERR_MEM, "metrics: out of memory");
            goto done;
        }
        for (size_t r = 0; r < nrow; r++) {
            const uint16_t *lab = BOX_ROW(b->labels, r);
            size_t c = 0;
            for (int i = 0; i < bnx; i++) c += lab[i] == gm->id;
            gm_off[r + 1] = gm_off[r] + c;
        }
        ngm = gm_off[nrow];
        if (ngm && !(egm = malloc(ngm * sizeof *egm))) {
            st = vp_error_set(VP_ERR_MEM, "metrics: out of memory");
            goto done;
        }
    }
    /* the sums of each of NBLK fixed blocks of rows, added in block order: the same bit for bit
     * on any number of threads (vp_blocksum.h) */
    const size_t W = (size_t)(nt + nreg + 1) * A_K, bs = nrow / NBLK + 1;
    if (!(acc = calloc(NBLK * W, sizeof(double)))) {
        st = vp_error_set(VP_ERR_MEM, "metrics: out of memory");
        goto done;
    }
    int oom = 0;
#pragma omp parallel reduction(| : oom)
    {
        float *J = malloc(6 * (size_t)bnx * sizeof *J), *E = J ? J + 3 * (size_t)bnx : NULL;
        oom = !J;
#pragma omp for schedule(dynamic, 1)
        for (size_t blk = 0; blk < NBLK; blk++) {
            for (size_t r = blk * bs; J && r < nrow && r < blk * bs + bs; r++) {
                double *my = acc + blk * W;
                const int j = b->lo[1] + (int)(r % (size_t)bny), k = b->lo[2] + (int)(r / (size_t)bny);
                const uint16_t *lab = BOX_ROW(b->labels, r);
                const uint16_t *reg = layer ? BOX_ROW(b->regions, r) : NULL;
                int any = 0;
                for (int i = 0; i < bnx && !any; i++) any = row_t[lab[i]] >= 0 || (reg && row_r[reg[i]] >= 0);
                if (!any) continue;
                fn(ctx, j, k, i0, i1, J, E);
                size_t q = gm ? gm_off[r] : 0;
                for (int i = 0; i < bnx; i++) {
                    const float *Jc = J + 3 * (size_t)i, *Ec = E + 3 * (size_t)i;
                    if (row_t[lab[i]] >= 0) add_cell(my + (size_t)row_t[lab[i]] * A_K, Jc, Ec);
                    if (reg && row_r[reg[i]] >= 0) add_cell(my + (size_t)(nt + row_r[reg[i]]) * A_K, Jc, Ec);
                    if (dmask)
                        for (unsigned m = dmask[lab[i]]; m; m &= m - 1)
                            add_cell(my + (size_t)(nt + __builtin_ctz(m)) * A_K, Jc, Ec);
                    if (gm && lab[i] == gm->id) {
                        double em = sqrt((double)Ec[0] * Ec[0] + (double)Ec[1] * Ec[1] + (double)Ec[2] * Ec[2]);
                        egm[q++] = isfinite(em) ? (float)em : 0.0f;
                    }
                }
            }
        }
        free(J);
    }
#undef BOX_ROW
    if (oom) {
        st = vp_error_set(VP_ERR_MEM, "metrics: out of memory");
        goto done;
    }
    for (size_t t = 1; t < NBLK; t++)
        for (size_t i = 0; i < W; i++) acc[i] += acc[t * W + i];
    /* the other boxes' sums, and the grey-matter cells of all of them (in the spare row) */
    double *all_gm = acc + (size_t)(nt + nreg) * A_K;
    all_gm[0] = (double)ngm;
    if (red->sum) red->sum(red->ctx, acc, (size_t)(nt + nreg + 1) * A_K);
    const size_t ngm_all = (size_t)all_gm[0];
    for (int r = 0; r < nt; r++) fill_row(&mt->tissue[r], acc + (size_t)r * A_K, voxel_m3);
    for (int r = 0; r < nreg; r++) fill_row(&mt->region[r], acc + (size_t)(nt + r) * A_K, voxel_m3);
    /* grey matter |E|: percentiles and focality */
    mt->have_gm = 0;
    if (ngm_all > 0) {
        if (red->kth == kth_sorted) { /* one box: the values from the 95th percentile's lower order statistic
                                         up sorted, then read (percentile_kth reads no lower one) */
            const size_t k95 = pct_low(ngm, 95);
            select_kth(egm, ngm, k95);
            qsort(egm + k95, ngm - k95, sizeof *egm, cmp_float);
        }
        mt->have_gm = 1;
        mt->gm_cells = ngm_all;
        mt->gm_p95 = percentile_kth(red, egm, ngm, ngm_all, 95);
        mt->gm_p99 = percentile_kth(red, egm, ngm, ngm_all, 99);
        mt->gm_p999 = percentile_kth(red, egm, ngm, ngm_all, 99.9);
        double n[2] = {0, 0};
        for (size_t i = 0; i < ngm; i++) {
            n[0] += egm[i] >= 0.5 * mt->gm_p999;
            n[1] += egm[i] >= 0.75 * mt->gm_p999;
        }
        if (red->sum) red->sum(red->ctx, n, 2);
        mt->gm_focal50_m3 = (size_t)n[0] * voxel_m3;
        mt->gm_focal75_m3 = (size_t)n[1] * voxel_m3;
    }
done:
    free(row_t), free(row_r), free(acc), free(egm), free(gm_off), free(dmask);
    return st;
}

vp_status vp_solve_metrics_from(vp_solution *sol, const vp_labels *v, vp_field_row_fn fn, const void *ctx)
{
    const vp_grid *g = &sol->dom.grid;
    const vp_metrics_box b = {{0, 0, 0}, {g->nx, g->ny, g->nz}, {0, 0, 0}, {g->nx, g->ny, g->nz},
                              sol->dom.labels, sol->dom.regions, fn, ctx};
    return vp_solve_metrics_box(sol, v, &b, &one_box);
}

typedef struct {
    const vp_field_rows *fr;
    const vp_solution *sol;
} rows_ctx;

/* the solution's rows, whose |E| the writer may keep (vp_solve_output_prepare) */
static void rows_fn(const void *ctx, int j, int k, int i0, int i1, float *J, float *E)
{
    const rows_ctx *r = ctx;
    vp_field_rows_get(r->fr, j, k, i0, i1, J, E);
    vp_solve_kept_put(r->sol, j, k, i0, i1, E);
}

vp_status vp_solve_metrics(vp_solution *sol, const vp_labels *v)
{
    vp_field_rows *fr;
    vp_status st = vp_field_rows_init(sol, &fr);
    if (st) return st;
    const rows_ctx r = {fr, sol};
    if (!(st = vp_solve_kept_alloc(sol))) st = vp_solve_metrics_from(sol, v, rows_fn, &r);
    vp_field_rows_free(fr);
    return st;
}
