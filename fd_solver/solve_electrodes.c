/* The electrodes' boundary terms and read-outs (solve_electrodes.h). */
#include "solve_electrodes.h"

#include <math.h>
#include <stdlib.h>

#include "vp_petsc.h"
#include "vp_union_find.h"

/* sum_p len_p / sigma_p of a half cell's pieces (INFINITY where one does not conduct) */
static double half_r(const vp_half_cell *hc, const float *sigma_of_id)
{
    double r = 0;
    for (int q = 0; q < hc->n; q++) {
        const float s = sigma_of_id[hc->p[q].tissue];
        if (!(s > 0)) return INFINITY;
        r += hc->p[q].len / s;
    }
    return r;
}

double vp_electrode_outer_g(const vp_solution *sol, const float *sigma_of_id, int e, size_t i)
{
    const vp_grid *g = &sol->dom.grid;
    const vp_bc_face *f = &sol->el[e].pad.outer[i];
    const double Aoh = vp_face_area_m2(g, f->axis) / (g->spacing_mm[f->axis] * 1e-3);
    const vp_half_cell *hc = sol->el[e].outer_half ? &sol->el[e].outer_half[i] : NULL;
    if (!hc || hc->n == 0) return 2.0 * sigma_of_id[sol->el[e].outer_id[i]] * Aoh;
    const double r = half_r(hc, sigma_of_id);
    return isfinite(r) && r > 0 ? Aoh / r : 0;
}

int vp_electrode_outer_shares(const vp_solution *sol, const float *sigma_of_id, int e, size_t i, uint16_t *tissue,
                              double *share)
{
    const vp_half_cell *hc = sol->el[e].outer_half ? &sol->el[e].outer_half[i] : NULL;
    const double r = hc && hc->n ? half_r(hc, sigma_of_id) : 0;
    if (!(isfinite(r) && r > 0)) {
        tissue[0] = sol->el[e].outer_id[i], share[0] = 1;
        return 1;
    }
    int nt = 0;
    for (int q = 0; q < hc->n; q++) {
        int s = 0;
        while (s < nt && tissue[s] != hc->p[q].tissue) s++;
        if (s == nt) tissue[nt] = hc->p[q].tissue, share[nt++] = 0;
        share[s] += hc->p[q].len / sigma_of_id[hc->p[q].tissue] / r;
    }
    return nt;
}

/* The pieces outward from cell P (geometry voxel) to its neighbour Q up to the first one outside
 * the body (the true surface, where the electrode is); where the geometry puts body all the way
 * to Q's centre (the domain's labels call Q air), the half cell up to the face. 0: no body piece
 * (the cell's tissue over half a cell, as without a geometry). */
static int half_pieces(const vp_geometry *geo, const int P[3], const int Q[3], vp_half_cell *hc)
{
    float va[VP_GEOM_MAX_FIELDS], vb[VP_GEOM_MAX_FIELDS];
    vp_geom_piece pc[VP_GEOM_MAX_PIECES];
    vp_geometry_values(geo, P[0], P[1], P[2], va);
    vp_geometry_values(geo, Q[0], Q[1], Q[2], vb);
    const int np = vp_geometry_compose(geo, va, vb, pc);
    int n = 0, out = 0;
    for (int q = 0; q < np && !out; q++)
        if (!(out = pc[q].tissue == 0)) hc->p[n++] = pc[q];
    if (!out) { /* body through Q's centre: its first half only */
        double at = 0;
        int m = 0;
        while (m < n && at + hc->p[m].len < 0.5) at += hc->p[m++].len;
        if (m < n) hc->p[m].len = (float)(0.5 - at), n = m + 1;
    }
    return hc->n = (uint8_t)n;
}

vp_status vp_electrode_outer_geometry(vp_solution *sol, int e, const vp_domain *d, const int at[3], const vp_geometry *geo)
{
    const vp_pad *p = &sol->el[e].pad;
    const vp_grid *g = &sol->dom.grid;
    if (p->outer != p->contact) return VP_OK; /* the pad's faces: half a cell of saline */
    vp_half_cell *hc = calloc(p->n_outer + 1, sizeof *hc);
    if (!hc) return vp_error_set(VP_ERR_MEM, "solve: out of memory for the electrode faces");
    for (size_t i = 0; i < p->n_outer; i++) {
        const vp_bc_face *f = &p->outer[i];
        int P[3] = {(int)(f->cell % (size_t)g->nx), (int)(f->cell / (size_t)g->nx % (size_t)g->ny),
                    (int)(f->cell / ((size_t)g->nx * g->ny))};
        for (int a = 0; a < 3; a++) P[a] += d->off[a] - at[a];
        int Q[3] = {P[0], P[1], P[2]}, in = 1;
        Q[f->axis] += f->dir;
        for (int a = 0; a < 3; a++) in &= P[a] >= 0 && Q[a] >= 0 && P[a] < geo->n[a] && Q[a] < geo->n[a];
        if (in) half_pieces(geo, P, Q, &hc[i]);
    }
    free(sol->el[e].outer_half);
    sol->el[e].outer_half = hc;
    return VP_OK;
}

double vp_electrode_face_area(const vp_grid *g, const vp_pad *p)
{
    double a = 0;
    for (size_t i = 0; i < p->n_outer; i++) a += vp_face_area_m2(g, p->outer[i].axis);
    return a;
}

/* Boundary conditions of every electrode: voltage volts[e] (voltage BC) or current amps[e], on
 * the system of the box lo .. lo + n - 1 of the grid, for the cells own_lo .. own_hi - 1 of it
 * (the whole grid for the native solver; a PETSc rank's own cells, vp_petsc_box). One call per
 * cell: its faces are merged (they belong to one electrode). */
vp_status vp_electrode_apply_bcs_box(const vp_solution *sol, vp_fd_system *sys, const float *sigma_of_id, const double *val,
                               const int lo[3], const int n[3], const int own_lo[3], const int own_hi[3])
{
    const vp_grid *g = &sol->dom.grid;
    for (int e = 0; e < sol->n_el; e++) {
        const vp_pad *p = &sol->el[e].pad;
        double area = vp_electrode_face_area(g, p);
        for (size_t i = 0; i < p->n_outer;) {
            size_t cell = p->outer[i].cell;
            double acc = 0;
            for (; i < p->n_outer && p->outer[i].cell == cell; i++)
                acc += sol->bc == VP_BC_VOLTAGE ? vp_electrode_outer_g(sol, sigma_of_id, e, i)
                                                : val[e] * vp_face_area_m2(g, p->outer[i].axis) / area;
            const int q[3] = {(int)(cell % (size_t)g->nx), (int)(cell / (size_t)g->nx % (size_t)g->ny),
                              (int)(cell / ((size_t)g->nx * (size_t)g->ny))};
            if (q[0] < own_lo[0] || q[1] < own_lo[1] || q[2] < own_lo[2] || q[0] >= own_hi[0] || q[1] >= own_hi[1] ||
                q[2] >= own_hi[2])
                continue;
            const size_t bc = (size_t)(q[0] - lo[0]) + (size_t)n[0] * ((size_t)(q[1] - lo[1]) + (size_t)n[1] * (size_t)(q[2] - lo[2]));
            vp_status st = sol->bc == VP_BC_VOLTAGE ? vp_fd_system_add_dirichlet(sys, bc, acc, val[e])
                                                    : vp_fd_system_add_current(sys, bc, acc);
            if (st) return st;
        }
    }
    return VP_OK;
}

vp_status vp_electrode_apply_bcs(const vp_solution *sol, vp_fd_system *sys, const float *sigma_of_id, const double *val)
{
    const vp_grid *g = &sol->dom.grid;
    const int lo[3] = {0, 0, 0}, n[3] = {g->nx, g->ny, g->nz};
    vp_fd_system_clear_bc(sys);
    return vp_electrode_apply_bcs_box(sol, sys, sigma_of_id, val, lo, n, lo, n);
}

/* The potential at the cells of electrode e's outer faces, po[i] for face i: from phi (storage
 * order of sol->sys) or, with the PETSc backend (phi NULL), from solution slot `slot`. */
vp_status vp_electrode_outer_phi(const vp_solution *sol, int e, const double *phi, int slot, double *po)
{
    const vp_pad *p = &sol->el[e].pad;
    if (phi) {
        for (size_t i = 0; i < p->n_outer; i++) po[i] = phi[sol->el[e].outer_x[i]];
        return VP_OK;
    }
    size_t *cell = malloc((p->n_outer + 1) * sizeof *cell);
    if (!cell) return vp_error_set(VP_ERR_MEM, "solve: out of memory");
    for (size_t i = 0; i < p->n_outer; i++) cell[i] = p->outer[i].cell;
    vp_status st = vp_petsc_values(slot, cell, p->n_outer, po);
    free(cell);
    return st;
}

vp_status vp_electrode_outer_alloc(const vp_solution *sol, double **po) /* room for any electrode's po */
{
    size_t m = 1;
    for (int e = 0; e < sol->n_el; e++) m = sol->el[e].pad.n_outer > m ? sol->el[e].pad.n_outer : m;
    *po = malloc(m * sizeof **po);
    return *po ? VP_OK : vp_error_set(VP_ERR_MEM, "solve: out of memory");
}

/* Current into the body from electrode e (voltage BC, electrode at volts; po: outer_phi). */
double vp_electrode_current(const vp_solution *sol, const float *sigma_of_id, int e, double volts, const double *po)
{
    const vp_pad *p = &sol->el[e].pad;
    double I = 0;
    for (size_t i = 0; i < p->n_outer; i++)
        I += vp_electrode_outer_g(sol, sigma_of_id, e, i) * (volts - po[i]);
    return I;
}

/* Potential of a current electrode: the face-area-weighted mean of the potential on its faces,
 * each the cell's potential plus the drop of its share of the current across the outer half
 * cell (as the Dirichlet conductance of a voltage electrode covers it), which makes sum_e I_e V_e
 * the dissipated power exactly (discrete Tellegen). */
double vp_electrode_mean_phi(const vp_solution *sol, const float *sigma_of_id, int e, const double *po)
{
    const vp_pad *p = &sol->el[e].pad;
    const vp_grid *g = &sol->dom.grid;
    double s = 0, a = 0;
    for (size_t i = 0; i < p->n_outer; i++) a += vp_face_area_m2(g, p->outer[i].axis);
    const double J = sol->el[e].spec.current_A / a; /* A/m^2 into the body */
    for (size_t i = 0; i < p->n_outer; i++) {
        const vp_bc_face *f = &p->outer[i];
        const double fa = vp_face_area_m2(g, f->axis), drop = J * fa / vp_electrode_outer_g(sol, sigma_of_id, e, i);
        s += fa * (po[i] + drop);
    }
    return s / a;
}

/* A pad cell and its place in the pad's list, sorted by cell to find a cell's neighbours. */
typedef struct {
    size_t cell;
    int32_t at; /* its place in the pad's list */
} pad_cell;

static int pad_cell_cmp(const void *a, const void *b)
{
    const size_t x = ((const pad_cell *)a)->cell, y = ((const pad_cell *)b)->cell;
    return (x > y) - (x < y);
}

int vp_electrode_pad_pieces(const vp_grid *g, const vp_pad *p, int32_t *piece, int32_t *contact_piece)
{
    if (p->n_pad == 0) return 0;
    pad_cell *s = malloc(p->n_pad * sizeof *s);
    int32_t *root = malloc(p->n_pad * sizeof *root);
    if (!s || !root) {
        free(s), free(root);
        return -1;
    }
    for (size_t i = 0; i < p->n_pad; i++) s[i] = (pad_cell){p->pad[i], (int32_t)i}, root[i] = (int32_t)i;
    qsort(s, p->n_pad, sizeof *s, pad_cell_cmp);
    const size_t step[3] = {1, (size_t)g->nx, (size_t)g->nx * g->ny};
    for (size_t i = 0; i < p->n_pad; i++) {
        const size_t c = s[i].cell;
        const int x[3] = {(int)(c % (size_t)g->nx), (int)(c / (size_t)g->nx % (size_t)g->ny), (int)(c / step[2])};
        const int n[3] = {g->nx, g->ny, g->nz};
        for (int a = 0; a < 3; a++) { /* the + neighbour along each axis, if a pad cell */
            if (x[a] + 1 >= n[a]) continue;
            const pad_cell key = {c + step[a], 0};
            const pad_cell *nb = bsearch(&key, s, p->n_pad, sizeof *s, pad_cell_cmp);
            if (nb) vp_uf_union(root, s[i].at, nb->at);
        }
    }
    int m = 0;
    for (size_t i = 0; i < p->n_pad; i++) { /* roots first in list order: numbered as met */
        const int32_t r = vp_uf_find(root, (int32_t)i);
        piece[i] = r == (int32_t)i ? m++ : piece[r];
    }
    /* a contact face's skin cell goes with the piece over it (m: no pad cell over it) */
    for (size_t i = 0; i < p->n_contact; i++) {
        const vp_bc_face *f = &p->contact[i];
        const pad_cell key = {f->dir > 0 ? f->cell + step[f->axis] : f->cell - step[f->axis], 0};
        const pad_cell *nb = bsearch(&key, s, p->n_pad, sizeof *s, pad_cell_cmp);
        contact_piece[i] = nb ? piece[nb->at] : m;
    }
    free(s), free(root);
    return m;
}
