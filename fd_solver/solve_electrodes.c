/* The electrodes' boundary terms and read-outs (solve_electrodes.h). */
#include "solve_electrodes.h"

#include <stdlib.h>

#include "vp_petsc.h"

/* Conductance (S) of the half cell between a cell centre and its face along axis. */
double vp_electrode_half_cell_g(const vp_grid *g, const float *sigma_of_id, uint16_t id, const vp_bc_face *f)
{
    return 2.0 * sigma_of_id[id] * vp_face_area_m2(g, f->axis) / (g->spacing_mm[f->axis] * 1e-3);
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
                acc += sol->bc == VP_BC_VOLTAGE ? vp_electrode_half_cell_g(g, sigma_of_id, sol->el[e].outer_id[i], &p->outer[i])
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
        I += vp_electrode_half_cell_g(&sol->dom.grid, sigma_of_id, sol->el[e].outer_id[i], &p->outer[i]) * (volts - po[i]);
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
        double fa = vp_face_area_m2(g, f->axis), h = g->spacing_mm[f->axis] * 1e-3;
        double drop = J * h / (2 * sigma_of_id[sol->el[e].outer_id[i]]);
        s += fa * (po[i] + drop);
    }
    return s / a;
}

