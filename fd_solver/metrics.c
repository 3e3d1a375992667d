/* Tissue and region metrics of a solution: volume, the study's average vertical and horizontal
 * current densities (Eq. 5.1: Jz_avg = mean |Jz|, Jxy_avg = mean sqrt(Jx^2 + Jy^2)), mean |E|
 * and |J|, and for grey matter the |E| percentiles and focality as SimNIBS reports them (volume
 * above 50% and 75% of the 99.9th percentile). */
#include "vp_regions.h"
#include "vp_solve.h"

#include <math.h>
#include <stdio.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static int cmp_float(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return (x > y) - (x < y);
}

static double percentile_sorted(const float *x, size_t n, double p)
{
    if (n == 0) return NAN;
    double pos = p / 100.0 * (double)(n - 1);
    size_t i = (size_t)floor(pos);
    if (i >= n - 1) return x[n - 1];
    double f = pos - (double)i;
    return (1 - f) * x[i] + f * x[i + 1];
}

double vp_percentile(float *x, size_t n, double p)
{
    qsort(x, n, sizeof *x, cmp_float);
    return percentile_sorted(x, n, p);
}

/* Sums per class (tissue row or region row): count, |Jz|, |Jxy|, |E|, |J|. */
enum { A_N, A_JZ, A_JXY, A_E, A_J, A_K };

static vp_status accumulate(const vp_solution *sol, const uint16_t *ids, const int16_t *row_of, int nr, double *out)
{
    const size_t n = vp_grid_count(&sol->dom.grid);
    int nt = omp_get_max_threads();
    double *acc = calloc((size_t)nt * nr * A_K, sizeof(double));
    if (!acc) return vp_error_set(VP_ERR_MEM, "metrics: out of memory");
    const float *J = sol->J, *E = sol->E;
#pragma omp parallel
    {
        double *my = acc + (size_t)omp_get_thread_num() * nr * A_K;
#pragma omp for schedule(static)
        for (size_t c = 0; c < n; c++) {
            int r = row_of[ids[c]];
            if (r < 0) continue;
            double jx = J[3 * c], jy = J[3 * c + 1], jz = J[3 * c + 2];
            double ex = E[3 * c], ey = E[3 * c + 1], ez = E[3 * c + 2];
            double *m = my + (size_t)r * A_K;
            m[A_N] += 1;
            if (!isfinite(jx)) continue; /* no current there: counts in the volume only */
            m[A_JZ] += fabs(jz);
            m[A_JXY] += sqrt(jx * jx + jy * jy);
            m[A_E] += sqrt(ex * ex + ey * ey + ez * ez);
            m[A_J] += sqrt(jx * jx + jy * jy + jz * jz);
        }
    }
    memset(out, 0, sizeof(double) * nr * A_K);
    for (int t = 0; t < nt; t++)
        for (int i = 0; i < nr * A_K; i++) out[i] += acc[(size_t)t * nr * A_K + i];
    free(acc);
    return VP_OK;
}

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

/* Without a regions layer: grey matter, white matter and the whole brain as regions, from the
 * tissue classes (fd_solver/vp_regions.h), one pass each (the brain overlaps the other two). */
static vp_status default_regions(const vp_solution *sol, vp_metrics *mt, int16_t *row_of, double *sums, double voxel_m3)
{
    mt->region = calloc(VP_DEFAULT_REGIONS, sizeof(vp_metric_row));
    if (!mt->region) return vp_error_set(VP_ERR_MEM, "metrics: out of memory");
    for (int r = 0; r < VP_DEFAULT_REGIONS; r++) {
        vp_metric_row *row = &mt->region[mt->n_region];
        int any = 0;
        for (int i = 0; i < 65536; i++) row_of[i] = -1;
        for (int t = 0; t < sol->tissues.n; t++)
            if (vp_default_region_has(r, sol->tissues.rows[t].name)) row_of[sol->tissues.rows[t].id] = 0, any = 1;
        if (!any) continue;
        snprintf(row->name, sizeof row->name, "%s", vp_default_region_names[r]);
        row->id = (uint16_t)(r + 1);
        row->sigma = NAN, row->S = NAN, row->S_fd = NAN, row->power_W = NAN;
        vp_status st = accumulate(sol, sol->dom.labels, row_of, 1, sums);
        if (st) return st;
        fill_row(row, sums, voxel_m3);
        mt->n_region++;
    }
    return VP_OK;
}

vp_status vp_solve_metrics(vp_solution *sol, const vp_labels *v)
{
    vp_metrics *mt = &sol->metrics;
    const size_t n = vp_grid_count(&sol->dom.grid);
    const double voxel_m3 = vp_grid_voxel_mm3(&sol->dom.grid) * 1e-9;
    int16_t *row_of = malloc(65536 * sizeof(int16_t));
    int nmax = mt->n_tissue > v->regions_table.n ? mt->n_tissue : v->regions_table.n;
    double *sums = malloc(sizeof(double) * (size_t)(nmax > 0 ? nmax : 1) * A_K);
    vp_status st = VP_OK;
    if (!row_of || !sums) {
        st = vp_error_set(VP_ERR_MEM, "metrics: out of memory");
        goto done;
    }
    /* tissues (rows were made by vp_solve_fields, in table order) */
    for (int i = 0; i < 65536; i++) row_of[i] = -1;
    for (int r = 0; r < mt->n_tissue; r++) row_of[mt->tissue[r].id] = (int16_t)r;
    if ((st = accumulate(sol, sol->dom.labels, row_of, mt->n_tissue, sums))) goto done;
    for (int r = 0; r < mt->n_tissue; r++) fill_row(&mt->tissue[r], sums + (size_t)r * A_K, voxel_m3);
    /* regions */
    free(mt->region);
    mt->region = NULL, mt->n_region = 0;
    if (sol->dom.regions && v->regions_table.n > 0) {
        mt->region = calloc((size_t)v->regions_table.n, sizeof(vp_metric_row));
        if (!mt->region) {
            st = vp_error_set(VP_ERR_MEM, "metrics: out of memory");
            goto done;
        }
        mt->n_region = v->regions_table.n;
        for (int i = 0; i < 65536; i++) row_of[i] = -1;
        for (int r = 0; r < mt->n_region; r++) {
            const vp_tissue *t = &v->regions_table.rows[r];
            row_of[t->id] = (int16_t)r;
            snprintf(mt->region[r].name, sizeof mt->region[r].name, "%s", t->name);
            mt->region[r].id = t->id;
            mt->region[r].sigma = NAN, mt->region[r].S = NAN, mt->region[r].S_fd = NAN, mt->region[r].power_W = NAN;
        }
        if ((st = accumulate(sol, sol->dom.regions, row_of, mt->n_region, sums))) goto done;
        for (int r = 0; r < mt->n_region; r++) fill_row(&mt->region[r], sums + (size_t)r * A_K, voxel_m3);
    } else if ((st = default_regions(sol, mt, row_of, sums, voxel_m3))) {
        goto done;
    }
    /* grey matter |E|: percentiles and focality */
    mt->have_gm = 0;
    const vp_tissue *gm = vp_tissue_find_class(&sol->tissues, VP_CLASS_GM);
    size_t ngm = 0;
    for (int r = 0; gm && r < mt->n_tissue; r++)
        if (mt->tissue[r].id == gm->id) ngm = mt->tissue[r].n_cells;
    if (ngm > 0) {
        float *e = malloc(ngm * sizeof(float));
        if (!e) {
            st = vp_error_set(VP_ERR_MEM, "metrics: out of memory");
            goto done;
        }
        size_t k = 0;
        for (size_t c = 0; c < n && k < ngm; c++)
            if (sol->dom.labels[c] == gm->id) {
                double ex = sol->E[3 * c], ey = sol->E[3 * c + 1], ez = sol->E[3 * c + 2];
                double em = sqrt(ex * ex + ey * ey + ez * ez);
                e[k++] = isfinite(em) ? (float)em : 0.0f;
            }
        qsort(e, k, sizeof *e, cmp_float);
        mt->have_gm = 1;
        mt->gm_cells = k;
        mt->gm_p95 = percentile_sorted(e, k, 95);
        mt->gm_p99 = percentile_sorted(e, k, 99);
        mt->gm_p999 = percentile_sorted(e, k, 99.9);
        size_t n50 = 0, n75 = 0;
        for (size_t i = 0; i < k; i++) {
            n50 += e[i] >= 0.5 * mt->gm_p999;
            n75 += e[i] >= 0.75 * mt->gm_p999;
        }
        mt->gm_focal50_m3 = n50 * voxel_m3;
        mt->gm_focal75_m3 = n75 * voxel_m3;
        free(e);
    }
done:
    free(row_of), free(sums);
    return st;
}
