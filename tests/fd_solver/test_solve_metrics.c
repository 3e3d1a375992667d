/* Metrics on synthetic fields with known answers (Eq. 5.1 averages, |E| percentiles by linear
 * interpolation of order statistics, focality volumes), and the montage/option parsers: pad
 * sizes, conductivity overrides (NaN, negative, unknown tissue rejected), current checks and a
 * montage JSON file. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_solve.h"
#include "vp_test.h"
#include "vp_test_tissue.h"

/* The synthetic fields, given to the metrics as rows (as the solution's field rows are) */
typedef struct {
    const vp_grid *g;
    const float *J, *E;
} synth;

static void synth_rows(const void *ctx, int j, int k, int i0, int i1, float *J, float *E)
{
    const synth *s = ctx;
    size_t c = vp_grid_index(s->g, i0, j, k);
    memcpy(J, s->J + 3 * c, 3 * (size_t)(i1 - i0) * sizeof *J);
    if (E) memcpy(E, s->E + 3 * c, 3 * (size_t)(i1 - i0) * sizeof *E);
}

static void test_metrics(void)
{
    vp_solution sol;
    memset(&sol, 0, sizeof sol);
    vp_grid g = {10, 10, 10, {1, 1, 1}, {0, 0, 0}};
    sol.dom.grid = g;
    size_t n = vp_grid_count(&g);
    sol.dom.labels = calloc(n, sizeof(uint16_t));
    sol.dom.regions = calloc(n, sizeof(uint16_t));
    float *Jf = calloc(3 * n, sizeof(float)), *Ef = calloc(3 * n, sizeof(float));
    vp_tissue_table_init(&sol.tissues);
    vp_test_add_tissue(&sol.tissues, 1, "grey_matter", 0.5);
    vp_test_add_tissue(&sol.tissues, 2, "skin", 0.25);
    vp_labels v;
    vp_labels_init(&v);
    vp_tissue r;
    memset(&r, 0, sizeof r);
    r.id = 1;
    snprintf(r.name, sizeof r.name, "motor");
    VP_CHECK_OK(vp_tissue_table_add(&v.regions_table, &r));
    sol.metrics.n_tissue = 2;
    sol.metrics.tissue = calloc(2, sizeof(vp_metric_row));
    sol.metrics.tissue[0].id = 1, sol.metrics.tissue[1].id = 2;
    /* grey matter: x < 5 (500 cells) with |E| = rank 1..500 along x; skin: J = (1, 2, -3) */
    int rank = 0;
    for (int k = 0; k < 10; k++)
        for (int j = 0; j < 10; j++)
            for (int i = 0; i < 10; i++) {
                size_t c = vp_grid_index(&g, i, j, k);
                if (i < 5) {
                    sol.dom.labels[c] = 1;
                    rank++;
                    Ef[3 * c] = (float)rank;
                    Jf[3 * c] = (float)(0.5 * rank);
                } else {
                    sol.dom.labels[c] = 2;
                    Jf[3 * c] = 1, Jf[3 * c + 1] = 2, Jf[3 * c + 2] = -3;
                    Ef[3 * c] = 4, Ef[3 * c + 1] = 8, Ef[3 * c + 2] = -12;
                }
                sol.dom.regions[c] = k < 5 ? 1 : 0;
            }
    synth src = {&g, Jf, Ef};
    VP_CHECK_OK(vp_solve_metrics_from(&sol, &v, synth_rows, &src));
    const vp_metric_row *gm = &sol.metrics.tissue[0], *sk = &sol.metrics.tissue[1];
    VP_CHECK(gm->n_cells == 500 && sk->n_cells == 500);
    VP_CHECK_REL(gm->volume_m3, 500e-9, 1e-12);
    VP_CHECK_REL(sk->jz_avg, 3, 1e-6);
    VP_CHECK_REL(sk->jxy_avg, sqrt(5), 1e-6);
    VP_CHECK_REL(sk->j_mean, sqrt(14), 1e-6);
    VP_CHECK_REL(sk->e_mean, 4 * sqrt(14), 1e-6);
    VP_CHECK_NEAR(gm->jz_avg, 0, 1e-12);
    VP_CHECK_REL(gm->jxy_avg, 0.5 * 250.5, 1e-6);
    VP_CHECK(sol.metrics.have_gm);
    VP_CHECK_REL(sol.metrics.gm_p95, 475.05, 1e-6);
    VP_CHECK_REL(sol.metrics.gm_p99, 495.01, 1e-6);
    VP_CHECK_REL(sol.metrics.gm_p999, 499.501, 1e-6);
    VP_CHECK_REL(sol.metrics.gm_focal50_m3, 251e-9, 1e-9);
    VP_CHECK_REL(sol.metrics.gm_focal75_m3, 126e-9, 1e-9);
    /* the region "motor" = k < 5: half of each tissue */
    VP_CHECK(sol.metrics.n_region == 1 && sol.metrics.region[0].n_cells == 500);
    VP_CHECK_REL(sol.metrics.region[0].jz_avg, 0.5 * 3, 1e-6);
    float x[5] = {5, 1, 4, 2, 3};
    VP_CHECK_REL(vp_percentile(x, 5, 50), 3, 1e-12);
    VP_CHECK_REL(vp_percentile(x, 5, 90), 4.6, 1e-6);
    vp_labels_free(&v);
    vp_solution_free(&sol);
    free(Jf), free(Ef);
}

static void test_parsers(void)
{
    vp_pad_spec p;
    VP_CHECK_OK(vp_pad_size_parse("50x35", &p));
    VP_CHECK(p.size_mm[0] == 50 && p.size_mm[1] == 35);
    VP_CHECK_OK(vp_pad_size_parse("10", &p));
    VP_CHECK(p.size_mm[0] == 10 && p.size_mm[1] == 10);
    VP_CHECK(vp_pad_size_parse("50x", &p) == VP_ERR_ARG);
    VP_CHECK(vp_pad_size_parse("-5", &p) == VP_ERR_ARG);

    vp_tissue_table t;
    vp_tissue_table_init(&t);
    vp_test_add_tissue(&t, 1, "skin", 0.0002);
    vp_test_add_tissue(&t, 2, "csf", 2);
    VP_CHECK_OK(vp_sigma_overrides_apply(&t, "skin=0.25,CSF=1.79"));
    VP_CHECK(t.rows[0].sigma == 0.25 && t.rows[1].sigma == 1.79);
    VP_CHECK(vp_sigma_overrides_apply(&t, "skin=nan") == VP_ERR_ARG);
    VP_CHECK(vp_sigma_overrides_apply(&t, "skin=-1") == VP_ERR_ARG);
    VP_CHECK(vp_sigma_overrides_apply(&t, "bone=1") == VP_ERR_ARG);
    VP_CHECK(vp_sigma_overrides_apply(&t, "skin") == VP_ERR_ARG);
    VP_CHECK(t.rows[0].sigma == 0.25);
    vp_tissue_table_free(&t);

    vp_solve_config c;
    vp_solve_config_default(&c);
    FILE *fp = fopen("montage.json", "w");
    fputs("{\"bc\": \"current\", \"electrodes\": [\n"
          " {\"name\": \"a\", \"position\": \"C3\", \"current\": \"2mA\", \"shape\": \"disc\", \"size\": 20},\n"
          " {\"name\": \"b\", \"position\": \"0,0,95\", \"current\": -0.001, \"thickness\": 0},\n"
          " {\"position\": \"Fp2\", \"current\": \"-1mA\", \"size\": \"30x40\", \"angle\": 45}]}\n",
          fp);
    fclose(fp);
    vp_pad_spec def = {VP_PAD_RECT, {50, 50}, 3, 0};
    VP_CHECK_OK(vp_montage_read("montage.json", &def, &c));
    VP_CHECK(c.n_el == 3 && c.bc == VP_BC_CURRENT);
    if (c.n_el == 3) {
        VP_CHECK_REL(c.el[0].current_A, 0.002, 1e-12);
        VP_CHECK(c.el[0].pad.shape == VP_PAD_DISC && c.el[0].pad.size_mm[0] == 20 && c.el[0].pad.thickness_mm == 3);
        VP_CHECK(c.el[1].pad.thickness_mm == 0 && c.el[1].pad.size_mm[0] == 50);
        VP_CHECK(strcmp(c.el[2].name, "e3") == 0 && c.el[2].pad.angle_deg == 45 && c.el[2].pad.size_mm[1] == 40);
        VP_CHECK_REL(c.el[2].current_A, -0.001, 1e-12);
        VP_CHECK_OK(vp_montage_check(&c));
        c.el[2].current_A = -0.002;
        VP_CHECK(vp_montage_check(&c) == VP_ERR_ARG);
        c.el[0].current_A = c.el[1].current_A = c.el[2].current_A = 0;
        VP_CHECK(vp_montage_check(&c) == VP_ERR_ARG);
    }
    vp_solve_config_free(&c);
    fp = fopen("bad.json", "w");
    fputs("{\"electrodes\": [{\"position\": \"C3\"}, {\"position\": \"Fp2\", \"current\": 1}]}", fp);
    fclose(fp);
    vp_solve_config_default(&c);
    VP_CHECK(vp_montage_read("bad.json", &def, &c) == VP_ERR_FORMAT);
    VP_CHECK(strstr(vp_error_message(), "current") != NULL);
    vp_solve_config_free(&c);
}

int main(void)
{
    test_metrics();
    test_parsers();
    VP_TEST_END();
}
