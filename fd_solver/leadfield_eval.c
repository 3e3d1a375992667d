/* A montage from a leadfield (fd_solver/vp_leadfield.h): the weights of the basis solves are the
 * montage's currents over the basis current (the reference takes the balance); the electrode
 * voltages and E are the same weighted sums; the metrics come from solve's own metrics code
 * (vp_solve_metrics_from) run on a solution made of the stored voxels, so that the definitions
 * cannot drift apart. */
#include "vp_leadfield.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

typedef struct {
    const vp_leadfield *lf;
    const double *w;     /* n_el - 1 basis weights */
    const size_t *start; /* voxels of box row r = j + ny k: start[r] .. start[r+1] */
    const float *sigma_of_id;
} eval_rows;

static void eval_row(const void *ctx, int j, int k, int i0, int i1, float *J, float *E)
{
    const eval_rows *x = ctx;
    const vp_leadfield *lf = x->lf;
    for (int i = i0; i < i1; i++)
        for (int a = 0; a < 3; a++) J[3 * (i - i0) + a] = E[3 * (i - i0) + a] = NAN;
    const size_t r = (size_t)j + (size_t)lf->grid.ny * k, nb = (size_t)lf->n_el - 1;
    for (size_t v = x->start[r]; v < x->start[r + 1]; v++) {
        const int i = lf->ijk[3 * v];
        if (i < i0 || i >= i1) continue;
        double e[3] = {0, 0, 0};
        for (size_t b = 0; b < nb; b++) {
            if (x->w[b] == 0) continue;
            const float *Eb = lf->E + (b * lf->nv + v) * 3;
            for (int a = 0; a < 3; a++) e[a] += x->w[b] * Eb[a];
        }
        const double s = x->sigma_of_id[lf->tissue[v]];
        for (int a = 0; a < 3; a++) E[3 * (i - i0) + a] = (float)e[a], J[3 * (i - i0) + a] = (float)(s * e[a]);
    }
}

/* index of the leadfield electrode at position `pos` (case-insensitive), -1 when none */
static int find_electrode(const vp_leadfield *lf, const char *pos)
{
    for (int e = 0; e < lf->n_el; e++)
        if (strcasecmp(lf->name[e], pos) == 0) return e;
    return -1;
}

static vp_status not_found(const vp_leadfield *lf, const vp_electrode_spec *s)
{
    char list[512];
    size_t len = 0;
    list[0] = '\0';
    for (int e = 0; e < lf->n_el && len + VP_NAME_MAX + 8 < sizeof list; e++)
        len += (size_t)snprintf(list + len, sizeof list - len, "%s%s", e ? " " : "", lf->name[e]);
    return vp_error_set(VP_ERR_ARG, "electrode %s at %s is not in the leadfield (its electrodes: %s%s)", s->name, s->position,
                        list, len + VP_NAME_MAX + 8 >= sizeof list ? " ..." : "");
}

/* the solution made of the stored voxels: box labels and regions, the table, the electrodes */
static vp_status mock_solution(const vp_leadfield *lf, const double *I, vp_solution *sol)
{
    memset(sol, 0, sizeof *sol);
    sol->bc = VP_BC_CURRENT;
    sol->dom.grid = lf->grid;
    const size_t n = vp_grid_count(&lf->grid);
    sol->dom.labels = calloc(n, sizeof *sol->dom.labels);
    if (lf->region) sol->dom.regions = calloc(n, sizeof *sol->dom.regions);
    sol->sigma_of_id = calloc(65536, sizeof *sol->sigma_of_id);
    sol->el = calloc((size_t)lf->n_el, sizeof *sol->el);
    sol->metrics.tissue = calloc((size_t)lf->tissues.n + 1, sizeof *sol->metrics.tissue);
    if (!sol->dom.labels || (lf->region && !sol->dom.regions) || !sol->sigma_of_id || !sol->el || !sol->metrics.tissue)
        return vp_error_set(VP_ERR_MEM, "leadfield: out of memory for the %d x %d x %d voxel box", lf->grid.nx, lf->grid.ny,
                            lf->grid.nz);
    for (size_t v = 0; v < lf->nv; v++) {
        const size_t c = vp_grid_index(&lf->grid, lf->ijk[3 * v], lf->ijk[3 * v + 1], lf->ijk[3 * v + 2]);
        sol->dom.labels[c] = lf->tissue[v];
        if (lf->region) sol->dom.regions[c] = lf->region[v];
    }
    vp_status st = vp_tissue_table_copy(&sol->tissues, &lf->tissues);
    if (st) return st;
    sol->metrics.n_tissue = lf->tissues.n;
    for (int t = 0; t < lf->tissues.n; t++) {
        const vp_tissue *row = &lf->tissues.rows[t];
        sol->sigma_of_id[row->id] = (float)row->sigma;
        vp_metric_row *m = &sol->metrics.tissue[t];
        snprintf(m->name, sizeof m->name, "%s", row->name);
        m->id = row->id, m->sigma = row->sigma;
        m->power_W = m->S = m->S_fd = NAN; /* these need the whole body */
    }
    sol->n_el = lf->n_el;
    for (int e = 0; e < lf->n_el; e++) {
        vp_electrode_state *s = &sol->el[e];
        vp_electrode_spec_default(&s->spec);
        snprintf(s->spec.name, sizeof s->spec.name, "%s", lf->name[e]);
        snprintf(s->spec.position, sizeof s->spec.position, "%s", lf->name[e]);
        s->spec.current_A = I[e];
        memcpy(s->position_mm, lf->pos_mm[e], sizeof s->position_mm);
        memcpy(s->pad.skin_mm, lf->pos_mm[e], sizeof s->pad.skin_mm);
        s->pad.area_m2 = lf->area_m2[e];
    }
    return VP_OK;
}

vp_status vp_leadfield_eval(const vp_leadfield *lf, const vp_solve_config *m, vp_solution *sol, float **magE)
{
    memset(sol, 0, sizeof *sol);
    if (magE) *magE = NULL;
    vp_status st = vp_montage_check(m);
    if (st) return st;
    const int ne = lf->n_el, nb = ne - 1;
    double *I = calloc((size_t)ne, sizeof *I), *w = calloc((size_t)ne, sizeof *w), *V = calloc((size_t)ne, sizeof *V);
    size_t *start = calloc((size_t)lf->grid.ny * lf->grid.nz + 1, sizeof *start);
    if (!I || !w || !V || !start) st = vp_error_set(VP_ERR_MEM, "leadfield: out of memory");
    for (int e = 0; !st && e < m->n_el; e++) {
        int k = find_electrode(lf, m->el[e].position);
        if (k < 0) st = not_found(lf, &m->el[e]);
        else I[k] += m->el[e].current_A;
    }
    /* basis b carries +I0 at b and -I0 at the reference, so the montage is sum_b (I_b / I0) basis_b */
    for (int b = 0; !st && b < nb; b++) w[b] = I[b] / lf->I0_A;
    for (int e = 0; !st && e < ne; e++)
        for (int b = 0; b < nb; b++) V[e] += w[b] * lf->V[(size_t)b * ne + e];
    if (!st) st = mock_solution(lf, I, sol);
    if (!st) {
        vp_solution_set_voltages(sol, V);
        sol->power_W = sol->V0 * sol->I_in; /* sum_e I_e V_e, exactly the dissipated power */
        /* the voxels are in storage order: the runs of the box rows */
        for (size_t v = 0; v < lf->nv; v++) {
            const size_t r = (size_t)lf->ijk[3 * v + 1] + (size_t)lf->grid.ny * lf->ijk[3 * v + 2];
            if (v > 0) {
                const size_t rp = (size_t)lf->ijk[3 * v - 2] + (size_t)lf->grid.ny * lf->ijk[3 * v - 1];
                if (r < rp || (r == rp && lf->ijk[3 * v] <= lf->ijk[3 * v - 3])) {
                    st = vp_error_set(VP_ERR_FORMAT, "leadfield: its voxels are not in storage order (voxel %zu)", v);
                    break;
                }
            }
            start[r + 1]++;
        }
        for (size_t r = 0; !st && r < (size_t)lf->grid.ny * lf->grid.nz; r++) start[r + 1] += start[r];
    }
    if (!st) {
        eval_rows x = {lf, w, start, sol->sigma_of_id};
        vp_labels vm;
        memset(&vm, 0, sizeof vm);
        vm.grid = lf->grid;
        vm.regions_table = lf->regions; /* borrowed: only read */
        st = vp_solve_metrics_from(sol, &vm, eval_row, &x);
        if (!st && magE) {
            const size_t n = vp_grid_count(&lf->grid);
            float *out = calloc(n, sizeof *out);
            if (!out) st = vp_error_set(VP_ERR_MEM, "leadfield: out of memory for |E|");
            for (size_t v = 0; out && v < lf->nv; v++) {
                double e[3] = {0, 0, 0};
                for (int b = 0; b < nb; b++)
                    for (int a = 0; a < 3 && w[b] != 0; a++) e[a] += w[b] * lf->E[((size_t)b * lf->nv + v) * 3 + a];
                out[vp_grid_index(&lf->grid, lf->ijk[3 * v], lf->ijk[3 * v + 1], lf->ijk[3 * v + 2])] =
                    (float)sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
            }
            *magE = out;
        }
    }
    free(I), free(w), free(V), free(start);
    if (st) vp_solution_free(sol);
    return st;
}
