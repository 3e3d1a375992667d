/* The tDCS solve: conductivities, domain and pads, the finite-difference system, boundary
 * conditions per electrode, superposition over electrodes and scaling to the requested
 * currents, then fields, metrics and voltage responses. Voltage electrodes follow Maxwell 3D and
 * SimNIBS (fixed potential on the pad's outer face, then scaled); current electrodes are the
 * Neumann condition of the study's Appendix A.1.3 B. */
#include "vp_solve.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_face_geom.h"
#include "face_links.h"
#include "vp_log.h"
#include "vp_memory.h"
#include "vp_metrics_box.h"
#include "vp_petsc.h"
#include "face_layers.h"
#include "solve_box.h"
#include "solve_electrodes.h"
#include "solve_part.h"
#include "vp_petsc_out.h"

/* Conductivity table of the solve: the volume's rows (overrides already applied) plus the
 * saline row of the pads. */
static vp_status tissues_setup(const vp_labels *v, const vp_solve_config *c, vp_solution *sol)
{
    vp_status st = vp_tissue_table_copy(&sol->tissues, &v->tissues);
    if (st) return st;
    const vp_tissue *sal = vp_tissue_table_find_name(&sol->tissues, "saline");
    uint16_t pad_id;
    if (sal) {
        pad_id = sal->id;
        if (c->pad_sigma >= 0) vp_tissue_table_find_id_mut(&sol->tissues, pad_id)->sigma = c->pad_sigma;
    } else {
        vp_tissue row = {0};
        row.id = (uint16_t)(vp_tissue_table_max_id(&sol->tissues) + 1);
        if (row.id == 0) return vp_error_set(VP_ERR_ARG, "tissue table: no free id for the pads' saline");
        snprintf(row.name, sizeof row.name, "saline");
        row.rgb[0] = 90, row.rgb[1] = 200, row.rgb[2] = 190;
        row.sigma = c->pad_sigma >= 0 ? c->pad_sigma : 2.0;
        if ((st = vp_tissue_table_add(&sol->tissues, &row))) return st;
        pad_id = row.id;
    }
    sol->dom.pad_id = pad_id;
    sol->sigma_of_id = calloc(65536, sizeof(float));
    if (!sol->sigma_of_id) return vp_error_set(VP_ERR_MEM, "solve: out of memory");
    for (int i = 0; i < sol->tissues.n; i++) {
        const vp_tissue *r = &sol->tissues.rows[i];
        if (!isfinite(r->sigma) || r->sigma < 0)
            return vp_error_set(VP_ERR_ARG, "tissue '%s': conductivity %g S/m is not a finite number >= 0", r->name, r->sigma);
        sol->sigma_of_id[r->id] = (float)r->sigma;
    }
    if (!(sol->sigma_of_id[pad_id] > 0))
        return vp_error_set(VP_ERR_ARG, "pad conductivity must be > 0 S/m (--pad-sigma)");
    return VP_OK;
}

/* With -v -v: the resident and peak memory (MB, /proc/self/status) after a stage, to trace
 * what sets the peak. */
static void log_memory(const char *stage)
{
    if (vp_log_get_level() >= VP_LOG_DEBUG)
        vp_log_debug("solve: memory after %s: resident %.1f MB, peak %.1f MB", stage, vp_memory_status_mb("VmRSS:"),
                     vp_memory_status_mb("VmHWM:"));
}

/* Gaussian width (voxels) of the smoothed tissue indicators that place sub-voxel interfaces
 * when the volume has no geometry of its own (docs/solver.md). */
#define VP_SUBVOXEL_SMOOTH 1.0

/* A box of the domain's grid (cells lo .. lo + n - 1) as the system builder sees it: its
 * labels (the domain's own array for the whole grid, a copy for a sub-box) and the offset the
 * geometry's face model adds to the box's cell coordinates. */
typedef struct {
    const vp_face_geom *fg;
    int lo[3];
} box_faces;

static double box_face_g(const void *ctx, int i, int j, int k, int axis)
{
    const box_faces *b = ctx;
    return vp_face_geom_face_g(b->fg, i + b->lo[0], j + b->lo[1], k + b->lo[2], axis);
}

static void box_face_row(const void *ctx, int i0, int n, int j, int k, const uint8_t *want, float *const g[3])
{
    const box_faces *b = ctx;
    vp_face_geom_face_row(b->fg, i0 + b->lo[0], n, j + b->lo[1], k + b->lo[2], want, g);
}

/* The system of the cells lo .. lo + n - 1 of the domain (all of it: lo 0, n the grid). One
 * assembly for the native solver (the whole grid) and the PETSc backend (each rank's sub-box,
 * vp_petsc_box): the same conductivities and face code; a sub-box's faces equal the whole
 * grid's wherever the sub-voxel window fits inside it (vp_petsc_box says how far). */
vp_status vp_solve_build_system_box(const vp_domain *dom, const vp_geometry *geo, const struct vp_face_cache *cache,
                                    const uint64_t *linked, size_t nlinked, const struct vp_face_layer *layers,
                                    size_t nlayers, const float *sigma_of_id, vp_face_scheme scheme, const int lo[3],
                                    const int n[3], vp_fd_system **sys)
{
    const vp_grid *g = &dom->grid;
    const int whole = lo[0] == 0 && lo[1] == 0 && lo[2] == 0 && n[0] == g->nx && n[1] == g->ny && n[2] == g->nz;
    const size_t nb = (size_t)n[0] * (size_t)n[1] * (size_t)n[2];
    /* a box of conductivities only where the faces come from smoothed labels (vp_sv_*): else the
     * system reads them through the table, and the whole grid needs no copy of the labels */
    const int box_sigma = scheme == VP_FACES_SUBVOXEL && !geo;
    float *sigma = box_sigma ? vp_malloc_huge(nb * sizeof(float)) : NULL;
    uint16_t *lab = whole ? NULL : vp_malloc_huge(nb * sizeof *lab);
    if ((box_sigma && !sigma) || (!whole && !lab)) {
        free(sigma), free(lab);
        return vp_error_set(VP_ERR_MEM, "solve: cannot allocate conductivities for %zu cells", nb);
    }
    if (!whole) {
#pragma omp parallel for schedule(dynamic, 4)
        for (int k = 0; k < n[2]; k++)
            for (int j = 0; j < n[1]; j++)
                memcpy(lab + (size_t)n[0] * ((size_t)j + (size_t)n[1] * (size_t)k),
                       dom->labels + vp_grid_index(g, lo[0], lo[1] + j, lo[2] + k), (size_t)n[0] * sizeof *lab);
    }
    const uint16_t *labels = whole ? dom->labels : lab;
    size_t conducting = 0;
    if (sigma) {
#pragma omp parallel for schedule(dynamic, 65536) reduction(+ : conducting)
        for (size_t c = 0; c < nb; c++) sigma[c] = sigma_of_id[labels[c]], conducting += sigma[c] > 0;
    } else if (!whole) {
#pragma omp parallel for schedule(dynamic, 65536) reduction(+ : conducting)
        for (size_t c = 0; c < nb; c++) conducting += sigma_of_id[labels[c]] > 0;
    }
    if (!whole && !conducting) { /* a sub-box in the air: no system (vp_petsc_box) */
        free(sigma), free(lab);
        *sys = NULL;
        return VP_OK;
    }
    double h[3] = {g->spacing_mm[0] * 1e-3, g->spacing_mm[1] * 1e-3, g->spacing_mm[2] * 1e-3};
    /* sub-voxel faces: from the volume's own geometry when it has one, else from the domain's
     * labels (pads included: they are a tissue too); either way face by face during the assembly */
    vp_fd_subvoxel sv;
    memset(&sv, 0, sizeof sv);
    vp_face_geom fg;
    box_faces bf = {&fg, {lo[0], lo[1], lo[2]}};
    if (geo) {
        vp_face_geom_init(&fg, geo, dom, sigma_of_id);
        vp_face_geom_use_cache(&fg, cache);
        fg.linked = linked, fg.nlinked = nlinked;
        fg.layers = layers, fg.nlayers = nlayers, fg.layered = 1; /* (made by every caller with a geometry) */
        sv.face_g = whole ? vp_face_geom_face_g : box_face_g;
        sv.face_row = whole ? vp_face_geom_face_row : box_face_row;
        sv.face_ctx = whole ? (const void *)&fg : (const void *)&bf;
    } else {
        sv.labels = labels;
        sv.smooth_vox = VP_SUBVOXEL_SMOOTH;
    }
    const vp_fd_subvoxel *svp = scheme == VP_FACES_SUBVOXEL ? &sv : NULL;
    vp_status st = sigma ? vp_fd_system_create(sys, n, h, sigma, scheme, svp)
                         : vp_fd_system_create_labels(sys, n, h, labels, sigma_of_id, scheme, svp);
    free(sigma), free(lab);
    return st;
}

static vp_status build_system(const vp_solution *sol, const float *sigma_of_id, vp_face_scheme scheme,
                              vp_fd_system **sys)
{
    const vp_grid *g = &sol->dom.grid;
    const int lo[3] = {0, 0, 0}, n[3] = {g->nx, g->ny, g->nz};
    return vp_solve_build_system_box(&sol->dom, sol->geo, sol->face_cache, NULL, 0, sol->layers, sol->n_layers, sigma_of_id,
                                     scheme, lo, n, sys);
}

/* Every pad is a conductor joined to the body only through the skin: its constant mode is
 * deflated (vp_fd_solve_opts.defl_cell), and so is that of the skin cells under it, as a set of
 * their own (the mode's drop lies across the skin: one set of both does worse than the pad alone,
 * two sets better). With current electrodes that mode is nearly free, and without deflation each
 * pad costs CG several iterations more (test_solve_deflation). A pad one cell thick on a
 * staircase skin is several conductors that touch only along edges, each with its own mode: a
 * set per piece and one for the skin under it (one pair of sets per pad took the 3 mm head 234
 * iterations, 35 now). A voltage pad's Dirichlet faces hold its mode, but the aggregates still
 * leave it to CG: deflated, the 2 mm head's C3-Fp2 takes 14 iterations to 1e-8, not 19. */
static vp_status deflate_pads(const vp_solution *sol, vp_fd_solve_opts *o, size_t **cell, int32_t **set)
{
    size_t npad = 0, n = 0;
    for (int e = 0; e < sol->n_el; e++) npad += sol->el[e].pad.n_pad, n += sol->el[e].pad.n_pad + sol->el[e].pad.n_contact;
    if (npad == 0 || o->no_deflation) return VP_OK;
    *cell = malloc(n * sizeof **cell);
    *set = malloc(n * sizeof **set);
    if (!*cell || !*set) return vp_error_set(VP_ERR_MEM, "solve: out of memory for the pads' cells");
    size_t q = 0;
    int ns = 0;
    for (int e = 0; e < sol->n_el; e++) {
        const vp_pad *p = &sol->el[e].pad;
        const int m = vp_electrode_pad_pieces(&sol->dom.grid, p, *set + q, *set + q + p->n_pad);
        if (m < 0) return vp_error_set(VP_ERR_MEM, "solve: out of memory for the pads' cells");
        for (size_t i = 0; i < p->n_pad; i++) (*cell)[q] = p->pad[i], (*set)[q++] += ns;
        for (size_t i = 0; i < p->n_contact; i++) (*cell)[q] = p->contact[i].cell, (*set)[q++] += ns + m + 1;
        ns += 2 * m + 2;
    }
    o->defl_cell = *cell, o->defl_set = *set, o->n_defl_cell = q, o->n_defl = ns;
    vp_log_debug("solve: deflation of the pads' %d pieces and the skin under each", ns / 2 - sol->n_el);
    return VP_OK;
}

/* One solve: natively of sys (its boundary conditions applied) into phi; with the PETSc backend
 * (sys NULL) of the boundary conditions val on every rank's sub-box, into solution slot `slot`. */
static vp_status solve_checked(vp_fd_system *sys, const float *sigma_of_id, const vp_solve_config *c, const double *val,
                               double *phi, int slot, vp_solution *sol)
{
    vp_face_links held; /* a sub-box's links between its build and its links call */
    memset(&held, 0, sizeof held);
    const vp_solve_box_ctx bctx = {sol, sigma_of_id, c->faces, val, &held};
    vp_petsc_box box;
    vp_solve_petsc_box_init(&box, &bctx);
    size_t *planes[3] = {NULL, NULL, NULL};
    if (c->backend == VP_BACKEND_PETSC) {
        if (sol->dom.labels) vp_solve_conducting_box(sol, sigma_of_id, box.lo, box.hi, planes);
        else vp_solve_part_conducting(sol, box.lo, box.hi, planes); /* rank 0's (the same cells conduct) */
        for (int a = 0; a < 3; a++) box.planes[a] = planes[a];
        box.key = vp_solve_sigma_key(sigma_of_id, c->faces);
    }
    vp_fd_stats st;
    memset(&st, 0, sizeof st);
    vp_fd_solve_opts so = c->solve;
    size_t *dcell = NULL;
    int32_t *dset = NULL;
    vp_status s = c->backend == VP_BACKEND_PETSC ? VP_OK : deflate_pads(sol, &so, &dcell, &dset);
    if (!s) s = c->backend == VP_BACKEND_PETSC ? vp_petsc_solve_box(&box, &so, slot, &st) : vp_fd_solve_x(sys, &so, phi, &st);
    free(dcell), free(dset);
    free(planes[0]), free(planes[1]), free(planes[2]);
    vp_face_links_free(&held);
    int iters = sol->stats.iterations;
    double setup = sol->stats.setup_s, solve = sol->stats.solve_s;
    double csetup = sol->stats.cpu_setup_s, csolve = sol->stats.cpu_solve_s;
    sol->stats = st;
    sol->stats.iterations += iters;
    sol->stats.setup_s += setup;
    sol->stats.solve_s += solve;
    sol->stats.cpu_setup_s += csetup;
    sol->stats.cpu_solve_s += csolve;
    sol->n_solves++;
    if (s) return s;
    if (!st.converged)
        return vp_error_set(VP_ERR_NUMERIC,
                            "the solver did not reach --tol %g within --max-iter %d (relative residual %.3g after %d iterations)",
                            c->solve.tol, c->solve.max_iter, st.rel_residual, st.iterations);
    return VP_OK;
}

/* Solves the montage on sys: phi (V) and the electrode voltages V[e] for the specified
 * currents (with the PETSc backend, sys and phi NULL: the potential in solution slot 0, the
 * basis solutions in slots 0 .. m - 2). Voltage BC: m-1 basis solves (electrode j at 1 V, the others at 0 V), the
 * conductance matrix G from their currents, G V = I, phi = sum_j V_j phi_j. Current BC: one
 * solve with all currents (superposition is the linearity of that solve). */
static vp_status solve_montage(vp_solution *sol, vp_fd_system *sys, const float *sigma_of_id, const vp_solve_config *c,
                               double *phi, double *V)
{
    const int petsc = sys == NULL;
    const size_t n = petsc ? 0 : vp_fd_system_size(sys);
    const int m = sol->n_el;
    vp_status st;
    double *val = calloc((size_t)m, sizeof(double)), *po = NULL;
    if (!val || vp_electrode_outer_alloc(sol, &po)) {
        free(val), free(po);
        return vp_error_set(VP_ERR_MEM, "solve: out of memory");
    }
    if (sol->bc == VP_BC_CURRENT) {
        for (int e = 0; e < m; e++) val[e] = sol->el[e].spec.current_A;
        if ((!petsc && (st = vp_electrode_apply_bcs(sol, sys, sigma_of_id, val))) || (st = solve_checked(sys, sigma_of_id, c, val, phi, 0, sol)))
            goto done;
        for (int e = 0; e < m; e++) {
            if ((st = vp_electrode_outer_phi(sol, e, phi, 0, po))) goto done;
            V[e] = vp_electrode_mean_phi(sol, sigma_of_id, e, po);
        }
        double ref = V[m - 1];
        for (int e = 0; e < m; e++) V[e] -= ref;
        if (petsc) {
            const double one = 1;
            st = vp_petsc_combine(0, &one, 1, -ref);
            goto done;
        }
#pragma omp parallel for schedule(static)
        for (size_t i = 0; i < n; i++) phi[i] -= ref;
        st = VP_OK;
        goto done;
    }
    int nb = m - 1;
    double **basis = calloc((size_t)nb, sizeof(double *));
    double *G = calloc((size_t)nb * nb + nb, sizeof(double));
    if (!basis || !G) {
        free(basis), free(G);
        st = vp_error_set(VP_ERR_MEM, "solve: out of memory");
        goto done;
    }
    basis[0] = phi;
    st = VP_OK;
    for (int j = 1; j < nb && !st && !petsc; j++)
        if (!(basis[j] = malloc(n * sizeof(double)))) st = vp_error_set(VP_ERR_MEM, "solve: out of memory for %d basis solutions", nb);
    for (int j = 0; j < nb && !st; j++) {
        for (int e = 0; e < m; e++) val[e] = e == j ? 1.0 : 0.0;
        if ((!petsc && (st = vp_electrode_apply_bcs(sol, sys, sigma_of_id, val))) ||
            (st = solve_checked(sys, sigma_of_id, c, val, basis[j], j, sol)))
            break;
        for (int i = 0; i < nb && !st; i++)
            if (!(st = vp_electrode_outer_phi(sol, i, basis[j], j, po)))
                G[i * nb + j] = vp_electrode_current(sol, sigma_of_id, i, i == j ? 1.0 : 0.0, po);
    }
    if (!st) {
        /* G V = I by Gaussian elimination with partial pivoting (G is small, symmetric) */
        double *rhs = G + (size_t)nb * nb;
        for (int i = 0; i < nb; i++) rhs[i] = sol->el[i].spec.current_A;
        for (int col = 0; col < nb && !st; col++) {
            int piv = col;
            for (int r = col + 1; r < nb; r++)
                if (fabs(G[r * nb + col]) > fabs(G[piv * nb + col])) piv = r;
            if (!(fabs(G[piv * nb + col]) > 0)) {
                st = vp_error_set(VP_ERR_NUMERIC, "electrode %s carries no current at all (is it on the body?)",
                                  sol->el[col].spec.name);
                break;
            }
            for (int k = 0; k < nb; k++) {
                double t = G[col * nb + k];
                G[col * nb + k] = G[piv * nb + k], G[piv * nb + k] = t;
            }
            double t = rhs[col];
            rhs[col] = rhs[piv], rhs[piv] = t;
            for (int r = col + 1; r < nb; r++) {
                double f = G[r * nb + col] / G[col * nb + col];
                for (int k = col; k < nb; k++) G[r * nb + k] -= f * G[col * nb + k];
                rhs[r] -= f * rhs[col];
            }
        }
        for (int r = nb - 1; r >= 0 && !st; r--) {
            double s = rhs[r];
            for (int k = r + 1; k < nb; k++) s -= G[r * nb + k] * V[k];
            V[r] = s / G[r * nb + r];
        }
        V[m - 1] = 0;
        if (!st && petsc) st = vp_petsc_combine(0, V, nb, 0);
        else if (!st) {
#pragma omp parallel for schedule(static)
            for (size_t i = 0; i < n; i++) {
                double s = V[0] * basis[0][i];
                for (int j = 1; j < nb; j++) s += V[j] * basis[j][i];
                phi[i] = s;
            }
        }
    }
    for (int j = 1; j < nb; j++) free(basis[j]);
    free(basis), free(G);
done:
    free(val), free(po);
    return st;
}

/* Electrode voltage V0 = sum_e I_e V_e / I_in: for two electrodes the anode-cathode voltage. */
static double montage_v0(const vp_solution *sol, const double *V)
{
    double p = 0;
    for (int e = 0; e < sol->n_el; e++) p += sol->el[e].spec.current_A * V[e];
    return p / sol->I_in;
}

/* Every electrode must reach the first through conducting tissue; parts without one are
 * left out of the solve (the solver sets phi = NAN there): say so. */
static vp_status check_connectivity(vp_solution *sol)
{
    const size_t **cell = malloc((size_t)sol->n_el * sizeof *cell);
    size_t *n = malloc((size_t)sol->n_el * sizeof *n);
    size_t left = 0;
    int parts = 0, bad = cell && n ? -1 : -2;
    for (int e = 0; bad == -1 && e < sol->n_el; e++) cell[e] = sol->el[e].outer_x, n[e] = sol->el[e].pad.n_outer;
    if (bad == -1) bad = vp_fd_system_connected(sol->sys, (const size_t *const *)cell, n, sol->n_el, &left, &parts);
    free(cell), free(n);
    if (bad == -2) return vp_error_set(VP_ERR_MEM, "solve: out of memory for the connectivity check");
    if (bad >= 0)
        return vp_error_set(VP_ERR_ARG, "electrodes %s and %s are not connected by conducting tissue", sol->el[0].spec.name,
                            bad == 0 ? "itself" : sol->el[bad].spec.name);
    sol->n_floating = left, sol->n_floating_parts = parts;
    if (parts)
        vp_log_warn("solve: %d body part(s) without an electrode (%zu voxels, %.1f mL) are left out of the solve", parts, left,
                    left * vp_grid_voxel_mm3(&sol->dom.grid) * 1e-3);
    return VP_OK;
}

/* The storage index of every electrode face's cell in sol->sys (0: not stored, or no system). */
static vp_status index_electrodes(vp_solution *sol)
{
    for (int e = 0; e < sol->n_el; e++) {
        const vp_pad *p = &sol->el[e].pad;
        free(sol->el[e].outer_x);
        sol->el[e].outer_x = malloc((p->n_outer ? p->n_outer : 1) * sizeof(size_t));
        if (!sol->el[e].outer_x) return vp_error_set(VP_ERR_MEM, "solve: out of memory");
        for (size_t i = 0; i < p->n_outer; i++)
            sol->el[e].outer_x[i] = sol->sys ? vp_fd_system_index(sol->sys, p->outer[i].cell) : 0;
    }
    return VP_OK;
}

static vp_status check_sensitivity(vp_solution *sol, const vp_solve_config *c)
{
    const int m = sol->n_el;
    double *V = calloc((size_t)m, sizeof(double));
    size_t n = sol->sys ? vp_fd_system_size(sol->sys) : 1;
    double *phi = vp_malloc_huge(n * sizeof(double));
    float *sig = malloc(65536 * sizeof(float));
    vp_status st = VP_OK;
    if (!V || !phi || !sig) {
        st = vp_error_set(VP_ERR_MEM, "--check-sensitivity: out of memory");
        goto done;
    }
    for (int t = 0; t < sol->metrics.n_tissue; t++) {
        vp_metric_row *row = &sol->metrics.tissue[t];
        if (row->n_cells == 0 || !(row->sigma > 0)) continue;
        memcpy(sig, sol->sigma_of_id, 65536 * sizeof(float));
        sig[row->id] = (float)(1.2 * row->sigma);
        vp_fd_system *sys = NULL; /* the PETSc backend builds each rank's own part */
        if (c->backend != VP_BACKEND_PETSC && (st = build_system(sol, sig, c->faces, &sys))) goto done;
        if (sys && (st = vp_solve_set_links(sol, sys, sig))) { /* (the links for the +20% too) */
            vp_fd_system_free(sys);
            goto done;
        }
        st = solve_montage(sol, sys, sig, c, sys ? phi : NULL, V);
        vp_fd_system_free(sys);
        if (st) goto done;
        double v0 = montage_v0(sol, V);
        row->S_fd = -(v0 - sol->V0) / (0.2 * sol->V0);
        vp_log_info("solve: %s +20%%: V0 %.6g V, S %.4f (exact %.4f)", row->name, v0, row->S_fd, row->S);
    }
done:
    free(V), free(phi), free(sig);
    return st;
}

void vp_solution_free(vp_solution *sol)
{
    vp_domain_free(&sol->dom);
    vp_tissue_table_free(&sol->tissues);
    free(sol->sigma_of_id);
    if (sol->sys) vp_fd_system_free(sol->sys);
    vp_face_cache_free(sol->face_cache);
    if (sol->links) vp_face_links_free(sol->links), free(sol->links);
    free(sol->link_faces);
    free(sol->layers);
    vp_solve_kept_free(sol->kept);
    free(sol->phi);
    for (int e = 0; e < sol->n_el; e++) vp_pad_free(&sol->el[e].pad), free(sol->el[e].outer_x), free(sol->el[e].outer_id),
                                        free(sol->el[e].outer_half);
    vp_solve_part_free(sol->part);
    free(sol->el);
    free(sol->metrics.tissue), free(sol->metrics.region);
    memset(sol, 0, sizeof *sol);
}

vp_status vp_solve_positions(const vp_labels *v, const vp_solve_config *c, vp_solution *sol, int *margin)
{
    vp_status st = VP_OK;
    *margin = 0;
    double(*table)[3] = NULL; /* the 10-10 positions, cast once for all electrodes */
    for (int e = 0; e < c->n_el; e++) {
        char what[320];
        snprintf(what, sizeof what, "electrode %s (%s)", c->el[e].name, c->el[e].position);
        if ((st = vp_position_resolve_table(v, c->el[e].position, &table, sol->el[e].position_mm))) {
            char msg[1024];
            snprintf(msg, sizeof msg, "%s", vp_error_message());
            st = vp_error_set(st, "%s: %s", what, msg);
            break;
        }
        int mg = vp_pad_margin(&v->grid, c->el[e].pad.thickness_mm);
        if (mg > *margin) *margin = mg;
    }
    free(table);
    return st;
}

/* Positions on the volume, the domain that holds the thickest pad (*margin cells) and the pads,
 * with the tissue id of every outer face's cell. */
static vp_status place_electrodes(const vp_labels *v, vp_labels *take, const vp_solve_config *c, vp_solution *sol,
                                  int *margin)
{
    double t0 = vp_time_now(), c0 = vp_fd_cpu_now();
    vp_status st = vp_solve_positions(v, c, sol, margin);
    if (st) return st;
    if ((st = take ? vp_domain_build_taking(take, *margin, sol->dom.pad_id, &sol->dom)
                   : vp_domain_build(v, *margin, sol->dom.pad_id, &sol->dom)))
        return st;
    /* with a geometry, every cell takes the tissue at its centre from it (the labels may differ
     * where a shell thinner than a voxel was closed for its topology, voxelize/vp_topology.h),
     * so that a cell's conductivity is the one its faces were composed with */
    if (sol->geo) vp_solve_geometry_tissues(sol->geo, &sol->dom);
    sol->times.t_domain = vp_time_now() - t0;
    sol->cpu.t_domain = vp_fd_cpu_now() - c0;
    vp_log_debug("solve: positions and domain %.2f s (%.2f s CPU)", sol->times.t_domain, sol->cpu.t_domain);
    log_memory("the domain");
    double t1 = vp_time_now(), c1 = vp_fd_cpu_now();
    for (int e = 0; e < c->n_el; e++) {
        char what[320];
        snprintf(what, sizeof what, "electrode %s (%s)", c->el[e].name, c->el[e].position);
        if (c->bc == VP_BC_VOLTAGE && c->el[e].pad.thickness_mm <= 0)
            vp_log_debug("%s: no pad: the fixed voltage acts on the skin", what);
        if ((st = vp_pad_build(&sol->dom, sol->sigma_of_id, e, what, sol->el[e].position_mm, &c->el[e].pad, &sol->el[e].pad)))
            return st;
        const vp_pad *p = &sol->el[e].pad;
        vp_log_debug("solve: %s at (%.1f, %.1f, %.1f) mm: %zu contact faces (%.2f cm^2), %zu pad voxels", what, p->skin_mm[0],
                     p->skin_mm[1], p->skin_mm[2], p->n_contact, p->contact_area_m2 * 1e4, p->n_pad);
        if (!(sol->el[e].outer_id = malloc((p->n_outer + 1) * sizeof *sol->el[e].outer_id)))
            return vp_error_set(VP_ERR_MEM, "solve: out of memory");
        for (size_t i = 0; i < p->n_outer; i++) sol->el[e].outer_id[i] = sol->dom.labels[p->outer[i].cell];
        const int at[3] = {0, 0, 0};
        if (sol->geo && sol->faces == VP_FACES_SUBVOXEL && (st = vp_electrode_outer_geometry(sol, e, &sol->dom, at, sol->geo)))
            return st;
    }
    /* the owner marks only keep pads apart while they are placed */
    free(sol->dom.owner), sol->dom.owner = NULL;
    sol->times.t_pads = vp_time_now() - t1;
    sol->cpu.t_pads = vp_fd_cpu_now() - c1;
    log_memory("the pads");
    return VP_OK;
}

/* take: v itself, whose voxel arrays the domain may take, or NULL */
static vp_status prepare(const vp_labels *v, vp_labels *take, const vp_solve_config *c, vp_solution *sol)
{
    memset(sol, 0, sizeof *sol);
    log_memory("reading the volume");
    vp_status st;
    if ((st = vp_montage_check(c))) return st;
    sol->bc = c->bc;
    sol->faces = c->faces;
    if (c->faces == VP_FACES_SUBVOXEL && v->geometry) {
        const vp_geometry *geo = v->geometry;
        if (geo->n[0] != v->grid.nx || geo->n[1] != v->grid.ny || geo->n[2] != v->grid.nz)
            return vp_error_set(VP_ERR_ARG, "the volume's geometry (%dx%dx%d) is not on its label grid (%dx%dx%d)", geo->n[0],
                                geo->n[1], geo->n[2], v->grid.nx, v->grid.ny, v->grid.nz);
        sol->geo = geo;
    }
    sol->n_el = c->n_el;
    sol->el = calloc((size_t)c->n_el, sizeof *sol->el);
    if (!sol->el) return vp_error_set(VP_ERR_MEM, "solve: out of memory");
    for (int e = 0; e < c->n_el; e++) sol->el[e].spec = c->el[e];
    if ((st = tissues_setup(v, c, sol))) goto fail;
    /* read by box: no rank holds the whole volume (each its tables only); rank 0 places the
     * domain and the pads from a streamed pass and boxes of the file, and every rank learns them
     * (solve_part.h) */
    int margin = 0;
    if (vp_solve_part_wanted(c)) {
        st = vp_solve_part_place(sol, v, c);
        log_memory("the domain");
    } else
        st = place_electrodes(v, take, c, sol, &margin);
    if (st) goto fail;
    return VP_OK;
fail:
    vp_solution_free(sol);
    return st;
}

vp_status vp_solve_prepare(const vp_labels *v, const vp_solve_config *c, vp_solution *sol)
{
    return prepare(v, NULL, c, sol);
}

vp_status vp_solve_prepare_taking(vp_labels *v, const vp_solve_config *c, vp_solution *sol)
{
    return prepare(v, v, c, sol);
}

vp_status vp_solve_assemble(vp_solution *sol)
{
    double t1 = vp_time_now(), c1 = vp_fd_cpu_now();
    vp_status st = VP_OK;
    if (sol->geo && sol->faces == VP_FACES_SUBVOXEL && !sol->face_cache) {
        /* the edge links first: the cut faces round their edges keep no deficit of the linked
         * tissue (the links carry it) */
        uint64_t *keys = NULL;
        size_t nkeys = 0;
        st = vp_solve_domain_links(sol, &keys, &nkeys);
        /* every face composed once: the system, the power pass and later assemblies read them */
        vp_face_geom fg;
        vp_face_geom_init(&fg, sol->geo, &sol->dom, sol->sigma_of_id);
        fg.linked = keys, fg.nlinked = nkeys;
        if (!st) st = vp_face_cache_build(&fg, &sol->face_cache);
        free(keys);
        /* the layers between the centres, from the cached compositions (before the values go) */
        vp_face_geom_use_cache(&fg, sol->face_cache);
        if (!st) st = vp_face_layers_build(&fg, &sol->layers, &sol->n_layers);
        size_t giving = 0;
        for (size_t q = 0; !st && q < sol->n_layers; q++) giving += vp_face_layer_gives(&sol->layers[q], sol->sigma_of_id);
        if (!st) vp_log_debug("solve: %zu candidates of layers between the centres, %zu give", sol->n_layers, giving);
        /* every face the system, the solve and the power pass ask for is kept (between conducting cells) */
        if (!st && sol->release_geometry == sol->geo) vp_geometry_release_values(sol->release_geometry);
        vp_log_debug("solve: face cache %.2f s (%.2f s CPU)", vp_time_now() - t1, vp_fd_cpu_now() - c1);
        log_memory("the face cache");
    }
    if (!st && sol->sys && sol->geo && sol->faces == VP_FACES_SUBVOXEL) {
        /* the same cells and pads: only the face conductances change with the conductivities */
        vp_face_geom fg;
        vp_face_geom_init(&fg, sol->geo, &sol->dom, sol->sigma_of_id);
        vp_face_geom_use_cache(&fg, sol->face_cache);
        fg.layers = sol->layers, fg.nlayers = sol->n_layers, fg.layered = 1;
        st = vp_fd_system_set_faces(sol->sys, vp_face_geom_face_row, &fg);
    } else if (!st) {
        if (sol->sys) vp_fd_system_free(sol->sys), sol->sys = NULL;
        const double t2 = vp_time_now(), c2 = vp_fd_cpu_now();
        st = build_system(sol, sol->sigma_of_id, sol->faces, &sol->sys);
        const double t3 = vp_time_now(), c3 = vp_fd_cpu_now();
        if (!st) st = index_electrodes(sol);
        if (!st) st = check_connectivity(sol);
        vp_log_debug("solve: system %.2f s (%.2f s CPU), connectivity %.2f s (%.2f s CPU)", t3 - t2, c3 - c2,
                     vp_time_now() - t3, vp_fd_cpu_now() - c3);
    }
    if (!st) st = vp_solve_set_links(sol, sol->sys, sol->sigma_of_id);
    sol->times.t_assembly += vp_time_now() - t1;
    sol->cpu.t_assembly += vp_fd_cpu_now() - c1;
    log_memory("the assembly");
    return st;
}

/* I_in, J_in, the electrode voltages, V0 and the impedance of the currents in sol->el after V */
void vp_solution_set_voltages(vp_solution *sol, const double *V)
{
    sol->I_in = 0;
    double anode_area = 0;
    for (int e = 0; e < sol->n_el; e++) {
        sol->el[e].voltage_V = V[e];
        if (sol->el[e].spec.current_A > 0) sol->I_in += sol->el[e].spec.current_A, anode_area += sol->el[e].pad.area_m2;
    }
    /* J_in: the injected current over the anodes' nominal area (Table 5.3: 2 mA on 25 cm^2) */
    sol->J_in = anode_area > 0 ? sol->I_in / anode_area : NAN;
    sol->V0 = montage_v0(sol, V);
    sol->impedance = sol->V0 / sol->I_in;
}

vp_status vp_solve_currents(vp_solution *sol, const vp_solve_config *c, const double *x0)
{
    size_t n = vp_fd_system_size(sol->sys);
    if (!sol->phi && !(sol->phi = vp_malloc_huge(n * sizeof(double))))
        return vp_error_set(VP_ERR_MEM, "solve: cannot allocate the potential (%zu cells)", n);
    double *V = calloc((size_t)sol->n_el, sizeof(double));
    if (!V) return vp_error_set(VP_ERR_MEM, "solve: out of memory");
    vp_solve_config cc = *c;
    cc.solve.x0 = x0;
    const double s0 = sol->stats.setup_s, v0 = sol->stats.solve_s, cs0 = sol->stats.cpu_setup_s, cv0 = sol->stats.cpu_solve_s;
    vp_status st = solve_montage(sol, sol->sys, sol->sigma_of_id, &cc, sol->phi, V);
    log_memory("the solve");
    if (!st) vp_solution_set_voltages(sol, V);
    free(V);
    sol->times.t_setup += sol->stats.setup_s - s0, sol->times.t_solve += sol->stats.solve_s - v0;
    sol->cpu.t_setup += sol->stats.cpu_setup_s - cs0, sol->cpu.t_solve += sol->stats.cpu_solve_s - cv0;
    if (!st)
        vp_log_debug("solve: %d solve(s), %d iterations, V0 = %.6g V, impedance %.6g ohm", sol->n_solves,
                     sol->stats.iterations, sol->V0, sol->impedance);
    return st;
}

vp_status vp_solve_set_potential(vp_solution *sol, const double *phi)
{
    if (sol->bc != VP_BC_CURRENT) return vp_error_set(VP_ERR_ARG, "solve: a potential can be given for current electrodes only");
    size_t n = vp_fd_system_size(sol->sys);
    if (!sol->phi && !(sol->phi = vp_malloc_huge(n * sizeof(double))))
        return vp_error_set(VP_ERR_MEM, "solve: cannot allocate the potential (%zu cells)", n);
    double *V = calloc((size_t)sol->n_el, sizeof(double));
    if (!V) return vp_error_set(VP_ERR_MEM, "solve: out of memory");
    if (phi != sol->phi) memcpy(sol->phi, phi, n * sizeof(double));
    double *po = NULL;
    vp_status st = vp_electrode_outer_alloc(sol, &po);
    for (int e = 0; e < sol->n_el && !st; e++)
        if (!(st = vp_electrode_outer_phi(sol, e, sol->phi, 0, po))) V[e] = vp_electrode_mean_phi(sol, sol->sigma_of_id, e, po);
    free(po);
    if (st) {
        free(V);
        return st;
    }
    const double ref = V[sol->n_el - 1];
    for (int e = 0; e < sol->n_el; e++) V[e] -= ref;
#pragma omp parallel for schedule(static)
    for (size_t i = 0; i < n; i++) sol->phi[i] -= ref;
    vp_solution_set_voltages(sol, V);
    free(V);
    return VP_OK;
}

vp_status vp_solve_finish(vp_solution *sol, const vp_labels *v)
{
    double t1 = vp_time_now(), c1 = vp_fd_cpu_now();
    /* several ranks: each its own box of the grid, the sums reduced (vp_petsc_out.h) */
    const int dist = vp_petsc_size() > 1;
    vp_status st = dist ? vp_petsc_power(sol) : vp_solve_power(sol);
    sol->times.t_fields = vp_time_now() - t1;
    sol->cpu.t_fields = vp_fd_cpu_now() - c1;
    t1 = vp_time_now();
    c1 = vp_fd_cpu_now();
    if (!st) st = dist ? vp_petsc_metrics(sol, v) : vp_solve_metrics(sol, v);
    sol->times.t_metrics = vp_time_now() - t1;
    sol->cpu.t_metrics = vp_fd_cpu_now() - c1;
    log_memory("the fields and metrics");
    return st;
}

/* The electrode indices of this file for solve_petsc_out.c (solve_box.h). */
vp_status vp_solve_index_electrodes(vp_solution *sol)
{
    return index_electrodes(sol);
}

/* vp_solve_currents with the PETSc backend: no rank builds the whole grid's system (for the
 * solves each builds its own sub-box's, vp_petsc_box); afterwards the operator is freed, the
 * potential kept in its slot, and each rank builds the system of its own box and a halo and
 * receives that box's potential, for the field and metric code, which reads the rank's own box
 * and reduces over the ranks (the sensitivity re-solves need the metrics on every rank too). */
static vp_status petsc_currents(vp_solution *sol, const vp_solve_config *c)
{
    double *V = calloc((size_t)sol->n_el, sizeof(double));
    if (!V) return vp_error_set(VP_ERR_MEM, "solve: out of memory");
    const double s0 = sol->stats.setup_s, v0 = sol->stats.solve_s, cs0 = sol->stats.cpu_setup_s, cv0 = sol->stats.cpu_solve_s;
    vp_status st = solve_montage(sol, NULL, sol->sigma_of_id, c, NULL, V);
    if (!st) vp_solution_set_voltages(sol, V);
    free(V);
    sol->times.t_setup += sol->stats.setup_s - s0, sol->times.t_solve += sol->stats.solve_s - v0;
    sol->cpu.t_setup += sol->stats.cpu_setup_s - cs0, sol->cpu.t_solve += sol->stats.cpu_solve_s - cv0;
    if (st) return st;
    sol->n_floating = sol->stats.n_floating, sol->n_floating_parts = sol->stats.n_floating_parts;
    /* electrodes on parts apart fail after the solves, as natively */
    const double one = 1;
    if ((st = vp_solve_petsc_connectivity(sol)) || (st = vp_petsc_agree(vp_petsc_combine(VP_PETSC_KEPT, &one, 1, 0)))) return st;
    vp_petsc_release(VP_PETSC_KEPT);
    const double t1 = vp_time_now(), c1 = vp_fd_cpu_now();
    /* labels read by box: each rank takes its own box of the domain again, for its system and
     * for the field and metric code (vp_solve_domain_view) */
    st = vp_solve_petsc_box_output(sol);
    sol->times.t_assembly += vp_time_now() - t1;
    sol->cpu.t_assembly += vp_fd_cpu_now() - c1;
    log_memory("the rank's output box");
    return st;
}

vp_status vp_solve_run(const vp_labels *v, const vp_solve_config *c, vp_solution *sol)
{
    vp_status st = vp_solve_prepare(v, c, sol);
    return st ? st : vp_solve_run_prepared(v, c, sol);
}

vp_status vp_solve_run_prepared(const vp_labels *v, const vp_solve_config *c, vp_solution *sol)
{
    vp_status st;
    if (c->backend == VP_BACKEND_PETSC) {
        /* every rank computes the fields and metrics of its own box of the grid, reduced over
         * the ranks (vp_solve_finish, vp_petsc_out.h), from its own box's system and potential */
        if ((st = petsc_currents(sol, c)) || (st = vp_solve_finish(sol, v))) goto fail;
    } else if ((st = vp_solve_assemble(sol)) || (st = vp_solve_currents(sol, c, NULL)) || (st = vp_solve_finish(sol, v)))
        goto fail;
    if (!c->check_sensitivity) {
        /* the power pass was the cache's last reader: its memory goes to writing the fields */
        vp_face_cache_free(sol->face_cache);
        sol->face_cache = NULL;
    }
    if (c->check_sensitivity) {
        double t1 = vp_time_now(), c1 = vp_fd_cpu_now();
        /* the re-solves' statistics are reported apart: the solver's are those of the solve */
        const vp_fd_stats keep = sol->stats;
        const int keep_solves = sol->n_solves;
        st = check_sensitivity(sol, c);
        sol->sens_solves = sol->n_solves - keep_solves, sol->sens_iterations = sol->stats.iterations - keep.iterations;
        sol->stats = keep, sol->n_solves = keep_solves;
        if (st) goto fail;
        sol->times.t_sensitivity = vp_time_now() - t1;
        sol->cpu.t_sensitivity = vp_fd_cpu_now() - c1;
    }
    return VP_OK;
fail:
    vp_solution_free(sol);
    return st;
}
