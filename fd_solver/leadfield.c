/* Computing a leadfield (fd_solver/vp_leadfield.h): every pad placed once, the operator
 * assembled once, then one current-electrode solve per electrode (+I0 in, -I0 out of the
 * reference), each giving the electrode voltages, E on the brain voxels (the same row code as
 * solve's fields) and its region metrics. */
#include "vp_leadfield.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "vp_log.h"
#include "vp_regions.h"

/* 1 for the cells whose field the leadfield keeps: brain tissue, or any cell of a region */
static uint8_t *keep_mask(const vp_solution *sol, const vp_labels *v)
{
    uint8_t *brain = calloc(65536, 1);
    if (!brain) return NULL;
    for (int t = 0; t < sol->tissues.n; t++)
        brain[sol->tissues.rows[t].id] = (uint8_t)vp_default_region_has(2, sol->tissues.rows[t].name);
    brain[sol->dom.pad_id] = 0;
    const size_t n = vp_grid_count(&sol->dom.grid);
    uint8_t *m = malloc(n ? n : 1);
    if (m) {
        const int regions = sol->dom.regions && v->regions_table.n > 0;
        for (size_t c = 0; c < n; c++)
            m[c] = brain[sol->dom.labels[c]] || (regions && sol->dom.regions[c] && sol->dom.labels[c] &&
                                                 sol->dom.labels[c] != sol->dom.pad_id);
    }
    free(brain);
    return m;
}

/* the kept cells as voxels of their bounding box, in storage order */
static vp_status take_voxels(const vp_solution *sol, const vp_labels *v, vp_leadfield *lf)
{
    const vp_grid *g = &sol->dom.grid;
    uint8_t *m = keep_mask(sol, v);
    if (!m) return vp_error_set(VP_ERR_MEM, "leadfield: out of memory");
    int lo[3] = {g->nx, g->ny, g->nz}, hi[3] = {-1, -1, -1};
    size_t nv = 0;
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++)
            for (int i = 0; i < g->nx; i++)
                if (m[vp_grid_index(g, i, j, k)]) {
                    const int p[3] = {i, j, k};
                    for (int a = 0; a < 3; a++) lo[a] = p[a] < lo[a] ? p[a] : lo[a], hi[a] = p[a] > hi[a] ? p[a] : hi[a];
                    nv++;
                }
    if (nv == 0) {
        free(m);
        return vp_error_set(VP_ERR_ARG, "leadfield: the volume has no brain tissue (grey or white matter, cerebellum, "
                                        "...) and no regions to keep the field on");
    }
    lf->grid = *g;
    lf->grid.nx = hi[0] - lo[0] + 1, lf->grid.ny = hi[1] - lo[1] + 1, lf->grid.nz = hi[2] - lo[2] + 1;
    for (int a = 0; a < 3; a++) lf->grid.origin_mm[a] = g->origin_mm[a] + lo[a] * g->spacing_mm[a];
    lf->nv = nv;
    lf->ijk = malloc(3 * nv * sizeof *lf->ijk);
    lf->tissue = malloc(nv * sizeof *lf->tissue);
    const int regions = sol->dom.regions && v->regions_table.n > 0;
    if (regions) lf->region = malloc(nv * sizeof *lf->region);
    if (!lf->ijk || !lf->tissue || (regions && !lf->region)) {
        free(m);
        return vp_error_set(VP_ERR_MEM, "leadfield: out of memory for %zu voxels", nv);
    }
    size_t q = 0;
    for (int k = lo[2]; k <= hi[2]; k++)
        for (int j = lo[1]; j <= hi[1]; j++)
            for (int i = lo[0]; i <= hi[0]; i++) {
                const size_t c = vp_grid_index(g, i, j, k);
                if (!m[c]) continue;
                lf->ijk[3 * q] = i - lo[0], lf->ijk[3 * q + 1] = j - lo[1], lf->ijk[3 * q + 2] = k - lo[2];
                lf->tissue[q] = sol->dom.labels[c];
                if (regions) lf->region[q] = sol->dom.regions[c];
                q++;
            }
    free(m);
    return VP_OK;
}

/* E of basis b on the stored voxels, row by row */
static vp_status take_field(const vp_solution *sol, vp_leadfield *lf, const int lo[3], int b)
{
    vp_field_rows *fr;
    vp_status st = vp_field_rows_init(sol, &fr);
    if (st) return st;
    /* the voxels of each box row (j,k) are one run of the storage order */
    const size_t nrow = (size_t)lf->grid.ny * lf->grid.nz;
    size_t *start = calloc(nrow + 1, sizeof *start);
    if (!start) {
        vp_field_rows_free(fr);
        return vp_error_set(VP_ERR_MEM, "leadfield: out of memory");
    }
    for (size_t v = 0; v < lf->nv; v++) start[(size_t)lf->ijk[3 * v + 1] + (size_t)lf->grid.ny * lf->ijk[3 * v + 2] + 1]++;
    for (size_t r = 0; r < nrow; r++) start[r + 1] += start[r];
    float *Eb = lf->E + (size_t)b * lf->nv * 3;
    int fail = 0;
#pragma omp parallel
    {
        float *buf = malloc(6 * (size_t)lf->grid.nx * sizeof *buf);
        if (!buf) {
#pragma omp atomic write
            fail = 1;
        }
#pragma omp for schedule(dynamic, 8)
        for (size_t r = 0; r < nrow; r++) {
            if (!buf || start[r] == start[r + 1]) continue;
            const int j = (int)(r % (size_t)lf->grid.ny), k = (int)(r / (size_t)lf->grid.ny);
            float *J = buf, *E = buf + 3 * (size_t)lf->grid.nx;
            vp_field_rows_get(fr, lo[1] + j, lo[2] + k, lo[0], lo[0] + lf->grid.nx, J, E);
            for (size_t v = start[r]; v < start[r + 1]; v++)
                for (int a = 0; a < 3; a++) {
                    float e = E[3 * (size_t)lf->ijk[3 * v] + a];
                    Eb[3 * v + a] = isfinite(e) ? e : 0.0f; /* a cell outside the solve carries no field */
                }
        }
        free(buf);
    }
    free(start);
    vp_field_rows_free(fr);
    return fail ? vp_error_set(VP_ERR_MEM, "leadfield: out of memory") : VP_OK;
}

static int same_position(const char *a, const char *b) { return strcasecmp(a, b) == 0; }

vp_status vp_leadfield_compute(const vp_labels *v, const char *labels_path, const vp_leadfield_opts *o, vp_leadfield *lf)
{
    vp_leadfield_init(lf);
    vp_solve_config c = o->base;
    c.bc = VP_BC_CURRENT;
    c.check_sensitivity = 0;
    /* the electrodes, the reference last */
    int has_ref = 0;
    for (int e = 0; e < o->n; e++) has_ref |= same_position(o->pos[e], o->reference);
    c.n_el = o->n + !has_ref;
    if (c.n_el < 2) return vp_error_set(VP_ERR_ARG, "leadfield: needs at least one electrode besides the reference %s", o->reference);
    c.el = calloc((size_t)c.n_el, sizeof *c.el);
    if (!c.el) return vp_error_set(VP_ERR_MEM, "leadfield: out of memory");
    int q = 0;
    for (int e = 0; e < o->n; e++) {
        if (same_position(o->pos[e], o->reference)) continue;
        for (int p = 0; p < q; p++)
            if (same_position(c.el[p].position, o->pos[e])) {
                free(c.el);
                return vp_error_set(VP_ERR_ARG, "leadfield: electrode %s is listed twice", o->pos[e]);
            }
        vp_electrode_spec_default(&c.el[q]);
        snprintf(c.el[q].position, sizeof c.el[q].position, "%s", o->pos[e]);
        snprintf(c.el[q].name, sizeof c.el[q].name, "%.60s", o->pos[e]);
        c.el[q].pad = o->pad;
        q++;
    }
    vp_electrode_spec_default(&c.el[q]);
    snprintf(c.el[q].position, sizeof c.el[q].position, "%s", o->reference);
    snprintf(c.el[q].name, sizeof c.el[q].name, "%.60s", o->reference);
    c.el[q].pad = o->pad;
    const double I0 = 1e-3;
    c.el[0].current_A = I0, c.el[q].current_A = -I0;

    vp_solution sol;
    vp_status st = vp_solve_prepare(v, &c, &sol);
    if (!st) st = vp_solve_assemble(&sol);
    if (!st) st = take_voxels(&sol, v, lf);
    const int ne = c.n_el, nb = ne - 1;
    lf->n_el = ne, lf->I0_A = I0, lf->half = o->half;
    if (!st) {
        lf->name = calloc((size_t)ne, sizeof *lf->name);
        lf->pos_mm = calloc((size_t)ne, sizeof *lf->pos_mm);
        lf->area_m2 = calloc((size_t)ne, sizeof *lf->area_m2);
        lf->V = calloc((size_t)nb * ne, sizeof *lf->V);
        lf->E = malloc((size_t)nb * lf->nv * 3 * sizeof *lf->E);
        if (!lf->name || !lf->pos_mm || !lf->area_m2 || !lf->V || !lf->E)
            st = vp_error_set(VP_ERR_MEM, "leadfield: out of memory for %d x %zu field vectors", nb, lf->nv);
    }
    for (int e = 0; !st && e < ne; e++) {
        snprintf(lf->name[e], VP_NAME_MAX, "%.63s", c.el[e].position);
        memcpy(lf->pos_mm[e], sol.el[e].pad.skin_mm, sizeof lf->pos_mm[e]);
        lf->area_m2[e] = sol.el[e].pad.area_m2;
    }
    if (!st) st = vp_tissue_table_copy(&lf->tissues, &sol.tissues);
    if (!st && lf->region) st = vp_tissue_table_copy(&lf->regions, &v->regions_table);
    int lo[3] = {0, 0, 0};
    for (int a = 0; a < 3; a++) lo[a] = (int)lround((lf->grid.origin_mm[a] - sol.dom.grid.origin_mm[a]) / sol.dom.grid.spacing_mm[a]);
    vp_progress prog = vp_progress_start("leadfield solves", (size_t)nb);
    if (!o->progress) prog.enabled = 0;
    for (int b = 0; !st && b < nb; b++) {
        for (int e = 0; e < ne; e++) sol.el[e].spec.current_A = e == b ? I0 : (e == ne - 1 ? -I0 : 0);
        st = vp_solve_currents(&sol, &c, NULL);
        /* the leadfield keeps the voltages, E and the region metrics, none of the per-tissue power
         * and S that vp_solve_power adds (a pass over every face, as long as a solve): the first
         * basis makes the tissue rows the metrics fill, the others only refill them */
        if (!st) st = b == 0 ? vp_solve_finish(&sol, v) : vp_solve_metrics(&sol, v);
        if (!st) st = take_field(&sol, lf, lo, b);
        for (int e = 0; !st && e < ne; e++) lf->V[(size_t)b * ne + e] = sol.el[e].voltage_V;
        if (!st && b == 0 && sol.metrics.n_region) {
            lf->n_mrow = sol.metrics.n_region;
            lf->mrow = calloc((size_t)lf->n_mrow, sizeof *lf->mrow);
            lf->metric = calloc((size_t)nb * lf->n_mrow * 4, sizeof *lf->metric);
            if (!lf->mrow || !lf->metric) st = vp_error_set(VP_ERR_MEM, "leadfield: out of memory");
            for (int r = 0; !st && r < lf->n_mrow; r++) snprintf(lf->mrow[r], VP_NAME_MAX, "%s", sol.metrics.region[r].name);
        }
        for (int r = 0; !st && r < lf->n_mrow; r++) {
            const vp_metric_row *m = &sol.metrics.region[r];
            double *d = lf->metric + ((size_t)b * lf->n_mrow + r) * 4;
            d[0] = m->jz_avg, d[1] = m->jxy_avg, d[2] = m->e_mean, d[3] = m->j_mean;
        }
        vp_progress_note(&prog, lf->name[b]);
        vp_progress_step(&prog, (size_t)b + 1);
    }
    vp_progress_end(&prog);
    if (!st) {
        vp_log_info("leadfield: %d solves, %d CG iterations in all, %zu brain voxels", nb, sol.stats.iterations, lf->nv);
        snprintf(lf->source, sizeof lf->source, "%s", labels_path ? labels_path : "");
        const vp_pad_spec *p = &o->pad;
        if (p->shape == VP_PAD_DISC) snprintf(lf->pad, sizeof lf->pad, "disc %g mm, %g mm thick", p->size_mm[0], p->thickness_mm);
        else snprintf(lf->pad, sizeof lf->pad, "rect %gx%g mm, %g mm thick", p->size_mm[0], p->size_mm[1], p->thickness_mm);
        lf->src_dims[0] = v->grid.nx, lf->src_dims[1] = v->grid.ny, lf->src_dims[2] = v->grid.nz;
        memcpy(lf->src_spacing_mm, v->grid.spacing_mm, sizeof lf->src_spacing_mm);
        memcpy(lf->src_origin_mm, v->grid.origin_mm, sizeof lf->src_origin_mm);
    }
    vp_solution_free(&sol);
    free(c.el);
    if (st) vp_leadfield_free(lf);
    return st;
}
