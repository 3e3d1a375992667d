/* The benchmark models (see bench_model.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_model.h"
#include "vp_log.h"
#include "vp_phantom.h"

static int is_surface(const bench_model *m, int i, int j, int k)
{
    const int d[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (int q = 0; q < 6; q++) {
        int a = i + d[q][0], b = j + d[q][1], c = k + d[q][2];
        if (a < 0 || b < 0 || c < 0 || a >= m->n[0] || b >= m->n[1] || c >= m->n[2]) return 1;
        if (!(m->sigma[(size_t)a + (size_t)m->n[0] * ((size_t)b + (size_t)m->n[1] * c)] > 0)) return 1;
    }
    return 0;
}

/* surface cells within 20 mm of a landmark */
static void add_pad(bench_model *m, const vp_labels *v, const char *name, double volts)
{
    const vp_landmark *L = vp_labels_find_landmark(v, name);
    if (!L) return;
    double ijk[3];
    vp_grid_to_index(&v->grid, L->xyz_mm, ijk);
    const double rad = 20.0 / v->grid.spacing_mm[0];
    for (int k = (int)(ijk[2] - rad) - 1; k <= (int)(ijk[2] + rad) + 1; k++)
        for (int j = (int)(ijk[1] - rad) - 1; j <= (int)(ijk[1] + rad) + 1; j++)
            for (int i = (int)(ijk[0] - rad) - 1; i <= (int)(ijk[0] + rad) + 1; i++) {
                if (i < 0 || j < 0 || k < 0 || i >= m->n[0] || j >= m->n[1] || k >= m->n[2]) continue;
                double d2 = (i - ijk[0]) * (i - ijk[0]) + (j - ijk[1]) * (j - ijk[1]) + (k - ijk[2]) * (k - ijk[2]);
                size_t c = (size_t)i + (size_t)m->n[0] * ((size_t)j + (size_t)m->n[1] * k);
                if (d2 > rad * rad || !(m->sigma[c] > 0) || !is_surface(m, i, j, k)) continue;
                m->pad = realloc(m->pad, (m->npad + 1) * sizeof *m->pad);
                m->pad_v = realloc(m->pad_v, (m->npad + 1) * sizeof *m->pad_v);
                m->pad[m->npad] = c;
                m->pad_v[m->npad++] = volts;
            }
}

int bench_model_make(bench_model *m, const char *kind, double res_mm)
{
    memset(m, 0, sizeof *m);
    vp_labels v;
    vp_status st;
    if (!strcmp(kind, "shell")) {
        const double r[4] = {80, 83, 89, 95}, s[4] = {0.33, 1.79, 0.01, 0.43};
        st = vp_phantom_sphere(r, s, NULL, 4, res_mm, &v);
    } else {
        st = vp_phantom_head(res_mm, &v);
    }
    if (st) {
        fprintf(stderr, "bench: %s phantom: %s\n", kind, vp_error_message());
        return -1;
    }
    m->n[0] = v.grid.nx, m->n[1] = v.grid.ny, m->n[2] = v.grid.nz;
    m->h = res_mm * 1e-3;
    size_t N = vp_grid_count(&v.grid);
    float *lut = calloc(65536, sizeof *lut);
    for (int t = 0; t < v.tissues.n; t++) lut[v.tissues.rows[t].id] = (float)v.tissues.rows[t].sigma;
    m->sigma = malloc(N * sizeof *m->sigma);
    for (size_t c = 0; c < N; c++) m->sigma[c] = lut[v.labels[c]];
    free(lut);
    add_pad(m, &v, "vertex", 1.0);
    add_pad(m, &v, "nasion", 0.0);
    vp_labels_free(&v);
    return m->npad > 0 ? 0 : -1;
}

void bench_model_free(bench_model *m)
{
    free(m->sigma), free(m->pad), free(m->pad_v);
    memset(m, 0, sizeof *m);
}
