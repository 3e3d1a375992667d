/* Fields at voxel centres from the solved potential, in one pass that also sums the dissipated
 * power and the exact voltage responses. Per axis, J_a at a voxel is sigma times the potential
 * difference to its same-tissue neighbours (the central difference inside a tissue; one-sided
 * where the other neighbour is another tissue, air or an electrode face), and the mean of the
 * current densities through its two faces where neither neighbour is of its tissue (thin layers);
 * E = J / sigma. Both are NaN outside the solve (air, non-conducting tissue, parts without an
 * electrode). Inside a tissue the face current is sigma A dphi / h, so this is the face current
 * density of the conserved system, read on the voxel's own side of every interface.
 * Voltage response (docs/solver.md): with fixed electrode currents, P = I^T Z I and
 * dP/dsigma_k = -sum_faces (dphi)^2 dg/dsigma_k (adjoint/Tellegen), so
 * S_k = -(sigma_k/V0) dV0/dsigma_k = sigma_k sum_faces (dphi)^2 dg/dsigma_k / P. */
#include "vp_face_geom.h"
#include "vp_solve.h"

#include <math.h>
#include <stdio.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

vp_status vp_solve_fields(vp_solution *sol)
{
    const vp_grid *g = &sol->dom.grid;
    const size_t n = vp_grid_count(g);
    const int nr = sol->tissues.n;
    const size_t stride[3] = {1, (size_t)g->nx, (size_t)g->nx * g->ny};
    const int dims[3] = {g->nx, g->ny, g->nz};
    double area[3];
    double area_h[3]; /* A / h of a face normal to each axis (m) */
    for (int a = 0; a < 3; a++) area[a] = vp_face_area_m2(g, a), area_h[a] = area[a] / (g->spacing_mm[a] * 1e-3);
    const int harmonic = sol->faces == VP_FACES_HARMONIC;

    free(sol->metrics.tissue);
    sol->metrics.tissue = calloc((size_t)nr, sizeof(vp_metric_row));
    sol->J = vp_malloc_huge(3 * n * sizeof(float));
    sol->E = vp_malloc_huge(3 * n * sizeof(float));
    int16_t *row_of = malloc(65536 * sizeof(int16_t));
    int nt = omp_get_max_threads();
    double *acc = calloc((size_t)nt * (nr + 1), sizeof(double)); /* per thread: per tissue sigma dP/dsigma, total */
    if (!sol->metrics.tissue || !sol->J || !sol->E || !row_of || !acc) {
        free(row_of), free(acc);
        return vp_error_set(VP_ERR_MEM, "fields: cannot allocate the fields of %zu cells", n);
    }
    sol->metrics.n_tissue = nr;
    for (int i = 0; i < 65536; i++) row_of[i] = -1;
    for (int r = 0; r < nr; r++) {
        row_of[sol->tissues.rows[r].id] = (int16_t)r;
        vp_metric_row *m = &sol->metrics.tissue[r];
        snprintf(m->name, sizeof m->name, "%s", sol->tissues.rows[r].name);
        m->id = sol->tissues.rows[r].id;
        m->sigma = sol->sigma_of_id[m->id];
        m->S_fd = NAN;
    }
    const double *phi = sol->phi;
    const uint16_t *lab = sol->dom.labels;
    const float *sig = sol->sigma_of_id;
    float *J = sol->J, *E = sol->E;
    const vp_fd_system *sys = sol->sys;
    vp_face_geom fgm;
    const vp_face_geom *fg = NULL;
    if (sol->geo && sol->faces == VP_FACES_SUBVOXEL) {
        vp_face_geom_init(&fgm, sol->geo, &sol->dom, sol->sigma_of_id);
        fg = &fgm;
    }

    /* pass 1: the + face of every conducting cell along each axis: its current density (half,
     * kept in E for now), the power and the responses. A face inside one tissue gives that tissue
     * sigma dg/dsigma summed over both sides = g (g is homogeneous of degree 1 in the two
     * conductivities), so only faces between tissues ask the system for dg/dsigma. The system's
     * rows give the conducting span of each box row and its face conductances: cells outside a
     * span are outside the solve (NaN). */
#pragma omp parallel
    {
        double *my = acc + (size_t)omp_get_thread_num() * (nr + 1);
        double *sens = my;
#pragma omp for collapse(2) schedule(static)
        for (int k = 0; k < dims[2]; k++)
            for (int j = 0; j < dims[1]; j++) {
                const size_t row = stride[1] * ((size_t)j + (size_t)dims[1] * k);
                int i0 = 0;
                const float *gr[3];
                const int len = vp_fd_system_row(sys, j, k, &i0, gr);
                for (int i = 0; i < dims[0]; i++)
                    if (i < i0 || i >= i0 + len)
                        for (int a = 0; a < 3; a++) E[3 * (row + (size_t)i) + a] = NAN;
                const int inner[3] = {0, j + 1 < dims[1], k + 1 < dims[2]}; /* + neighbour in the box */
                for (int t = 0; t < len; t++) {
                    const int i = i0 + t;
                    const size_t c = row + (size_t)i;
                    double pc = phi[c];
                    if (!isfinite(pc)) {
                        for (int a = 0; a < 3; a++) E[3 * c + a] = NAN;
                        continue;
                    }
                    int rc = row_of[lab[c]];
                    for (int a = 0; a < 3; a++) {
                        double fp = 0;
                        size_t nb = c + stride[a];
                        if ((a ? inner[a] : i + 1 < dims[0]) && isfinite(phi[nb])) {
                            /* inside one tissue a harmonic face is sigma A / h */
                            double gp = harmonic && lab[nb] == lab[c] ? sig[lab[c]] * area_h[a] : gr[a][t];
                            if (gp > 0) {
                                double d = pc - phi[nb];
                                fp = gp * d;
                                double w = d * d;
                                my[nr] += gp * w;
                                if (fg) {
                                    vp_face_comp cp;
                                    uint16_t tis[VP_GEOM_MAX_PIECES];
                                    double sdg[VP_GEOM_MAX_PIECES];
                                    vp_face_geom_compose(fg, i, j, k, a, &cp);
                                    int nt = vp_face_geom_sdg(fg, a, &cp, tis, sdg);
                                    for (int q = 0; q < nt; q++) sens[row_of[tis[q]]] += w * sdg[q];
                                } else if (lab[nb] == lab[c]) {
                                    sens[rc] += gp * w;
                                } else {
                                    int rn = row_of[lab[nb]];
                                    sens[rc] += w * vp_fd_system_face_dsigma(sys, a, c, 0) * sig[lab[c]];
                                    sens[rn] += w * vp_fd_system_face_dsigma(sys, a, c, 1) * sig[lab[nb]];
                                }
                            }
                        }
                        E[3 * c + a] = (float)(fp / (2 * area[a]));
                    }
                }
            }
    }
    /* boundary-condition faces: their current goes into the face slots (a face on the - side of
     * a cell uses the slot of the air cell beyond; the neighbour across is air, so such a face
     * counts as "not the voxel's tissue" below), and voltage electrodes dissipate power */
    double *sens0 = acc;
    for (int t = 1; t < nt; t++)
        for (int r = 0; r < nr + 1; r++) acc[r] += acc[(size_t)t * (nr + 1) + r];
    double P = acc[nr];
    for (int e = 0; e < sol->n_el; e++) {
        const vp_pad *p = &sol->el[e].pad;
        double atot = 0;
        for (size_t i = 0; i < p->n_outer; i++) atot += area[p->outer[i].axis];
        for (size_t i = 0; i < p->n_outer; i++) {
            const vp_bc_face *f = &p->outer[i];
            double flux_out; /* current leaving the cell through the face */
            if (sol->bc == VP_BC_VOLTAGE) {
                double gs = 2.0 * sig[lab[f->cell]] * area[f->axis] / (g->spacing_mm[f->axis] * 1e-3);
                double d = phi[f->cell] - sol->el[e].voltage_V;
                flux_out = gs * d;
                int r = row_of[lab[f->cell]];
                P += gs * d * d;
                sens0[r] += gs * d * d; /* sigma d(g_S)/d(sigma) = g_S */
            } else {
                flux_out = -sol->el[e].spec.current_A * area[f->axis] / atot;
            }
            size_t slot = f->dir > 0 ? f->cell : f->cell - stride[f->axis];
            float h = (float)(f->dir * flux_out / (2 * area[f->axis]));
            E[3 * slot + f->axis] = isfinite(E[3 * slot + f->axis]) ? E[3 * slot + f->axis] + h : h;
        }
    }
    /* pass 2: J at the centre, per axis from the half face densities h+ (own slot) and h- (the
     * - neighbour's slot): 2h on the side of a same-tissue neighbour, both where both or neither
     * neighbour is of the voxel's tissue */
#pragma omp parallel for collapse(2) schedule(static)
    for (int k = 0; k < dims[2]; k++)
        for (int j = 0; j < dims[1]; j++) {
            const size_t row = stride[1] * ((size_t)j + (size_t)dims[1] * k);
            int i0 = 0;
            const float *gr[3];
            const int len = vp_fd_system_row(sys, j, k, &i0, gr);
            int ijk[3] = {0, j, k};
            for (int i = 0; i < dims[0]; i++) {
                ijk[0] = i;
                size_t c = row + (size_t)i;
                if (i < i0 || i >= i0 + len || !isfinite(phi[c])) {
                    for (int a = 0; a < 3; a++) J[3 * c + a] = NAN;
                    continue;
                }
                for (int a = 0; a < 3; a++) {
                    float hp = E[3 * c + a], hm = 0;
                    int sp = 0, sm = 0;
                    if (ijk[a] + 1 < dims[a]) {
                        size_t nb = c + stride[a];
                        sp = lab[nb] == lab[c] && isfinite(phi[nb]);
                    }
                    if (ijk[a] > 0) {
                        size_t nb = c - stride[a];
                        float m = E[3 * nb + a];
                        if (isfinite(m)) hm = m;
                        sm = lab[nb] == lab[c] && isfinite(phi[nb]);
                    }
                    J[3 * c + a] = sp == sm ? hp + hm : sp ? 2 * hp : 2 * hm;
                }
            }
        }
    sol->power_W = P;
    for (int r = 0; r < nr; r++) {
        /* the power of a face is split between its tissues as sigma dP/dsigma splits it (g is
         * homogeneous of degree 1 in the conductivities), so power_W = S P: the split S uses */
        sol->metrics.tissue[r].power_W = sens0[r];
        sol->metrics.tissue[r].S = P > 0 ? sens0[r] / P : NAN;
    }
    /* pass 3: E = J / sigma on the stored spans (both NaN outside) */
#pragma omp parallel for collapse(2) schedule(static)
    for (int k = 0; k < dims[2]; k++)
        for (int j = 0; j < dims[1]; j++) {
            const size_t row = stride[1] * ((size_t)j + (size_t)dims[1] * k);
            int i0 = 0;
            const float *gr[3];
            const int len = vp_fd_system_row(sys, j, k, &i0, gr);
            for (int i = 0; i < dims[0]; i++) {
                const size_t c = row + (size_t)i;
                if (i < i0 || i >= i0 + len) {
                    for (int a = 0; a < 3; a++) E[3 * c + a] = NAN;
                    continue;
                }
                float sg = sig[lab[c]];
                float inv = sg > 0 ? 1.0f / sg : 0.0f;
                for (int a = 0; a < 3; a++) E[3 * c + a] = J[3 * c + a] * inv;
            }
        }
    free(row_of), free(acc);
    return VP_OK;
}
