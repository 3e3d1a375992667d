/* The domain placed without the whole label volume (solve_part.h, vp_solve_part_place): what the
 * whole-volume placement of solve_run.c reads the volume for, each from what it needs only, with
 * the same results (docs/scaling.md, "What limits it"):
 * - the domain's box (vp_domain_build: the body's box grown by the pads' margin) from the
 *   streamed pass's body box;
 * - the 10-10 positions (scalp arcs and rays, which ask only whether a cell is body) from the
 *   pass's body mask (vp_body_mask, read through vp_labels.body by vp_body_inside);
 * - each pad (vp_pad_build) on a box of the file around its position, the window vp_pad_window
 *   gives, in which the earlier pads are painted: the pad code reads the window's cells at their
 *   whole-grid addresses, so its cells, faces and arithmetic are the whole domain's;
 * - the conducting box and its planes' counts (the DMDA's split) from slabs of the domain read by
 *   box, every rank its own, with the geometry's tissues and the pads as on the whole domain, the
 *   counts summed over the ranks. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "solve_box.h"
#include "solve_electrodes.h"
#include "solve_part.h"
#include "vp_labels_scan.h"
#include "vp_log.h"
#include "vp_petsc.h"
#include "vp_petsc_out.h" /* vp_petsc_sum */

/* Slabs of the domain the planes are counted on, at least: a slab holds 1/16 of the domain or
 * less, whatever the number of ranks. Its read holds about three times its labels and regions
 * for a while (OpenVDB's 4-byte grids of the box, their dense copy, the box of the domain) and
 * its level sets: about 0.4 of the domain's labels and regions on the 2 mm head, against 0.65
 * with 8 slabs (docs/scaling.md), for a read of the file per slab and rank. */
#define PLACE_SLABS 16

/* The pads of electrodes 0 .. e - 1 marked in w's window as vp_pad_build leaves them in the
 * domain (their owner on the pad's and the contact's cells); their pad_id labels are painted
 * by the box read (vp_solve_part_box). */
static void mark_owners(const vp_solution *sol, int e, vp_domain *w)
{
    const vp_grid *g = &w->grid;
    for (int q = 0; q < e; q++) {
        const vp_pad *p = &sol->el[q].pad;
        for (size_t t = 0; t < p->n_pad + p->n_contact; t++) {
            const size_t c = t < p->n_pad ? p->pad[t] : p->contact[t - p->n_pad].cell;
            const int x[3] = {(int)(c % (size_t)g->nx), (int)(c / (size_t)g->nx % (size_t)g->ny),
                              (int)(c / ((size_t)g->nx * g->ny))};
            int in = 1;
            for (int a = 0; a < 3; a++) in &= x[a] >= w->win_lo[a] && x[a] < w->win_lo[a] + w->win_n[a];
            if (in) w->owner[vp_domain_at(w, c)] = (uint8_t)(q + 1);
        }
    }
}

/* Electrode e's pad on a window of the domain read by box; the window grows when the skin may lie
 * beyond it (a position off the body: its message gives the distance to the nearest skin, the
 * whole domain's). The box read is dropped afterwards. */
static vp_status place_pad(vp_solution *sol, const vp_solve_config *c, int e)
{
    char what[320];
    snprintf(what, sizeof what, "electrode %s (%s)", c->el[e].name, c->el[e].position);
    const vp_grid *g = &sol->dom.grid;
    const int dims[3] = {g->nx, g->ny, g->nz};
    vp_pad *pad = &sol->el[e].pad;
    double reach = 0;
    for (;;) {
        int lo[3], hi[3], n[3], plo[3];
        /* off the grid: the pad code's message needs no cell, and no wider window */
        int whole = !vp_pad_window(g, &c->el[e].pad, sol->el[e].position_mm, &reach, lo, hi);
        for (int a = 0; a < 3; a++) n[a] = hi[a] - lo[a] + 1;
        const vp_domain *box;
        const vp_geometry *geo;
        vp_solve_part_drop(sol); /* a box held from before does not hold the pads placed since */
        vp_status st = vp_solve_part_box(sol, lo, n, &box, &geo, plo);
        if (st) return st;
        /* the box's cells at the domain's addresses: the window of a domain on the whole grid */
        vp_domain w = {.grid = *g, .labels = box->labels, .pad_id = sol->dom.pad_id};
        memcpy(w.off, sol->dom.off, sizeof w.off), memcpy(w.win_lo, plo, sizeof w.win_lo);
        w.win_n[0] = box->grid.nx, w.win_n[1] = box->grid.ny, w.win_n[2] = box->grid.nz;
        int all = 1;
        for (int a = 0; a < 3; a++) all &= plo[a] == 0 && w.win_n[a] == dims[a];
        whole |= all;
        if (!(w.owner = calloc(vp_grid_count(&box->grid), 1))) return vp_error_set(VP_ERR_MEM, "solve: out of memory");
        mark_owners(sol, e, &w);
        if (!(st = vp_pad_build(&w, sol->sigma_of_id, e, what, sol->el[e].position_mm, &c->el[e].pad, pad))) {
            /* the outer faces' tissues, after the pad's claim (its own cells: pad_id) */
            if (!(sol->el[e].outer_id = malloc((pad->n_outer + 1) * sizeof *sol->el[e].outer_id)))
                st = vp_error_set(VP_ERR_MEM, "solve: out of memory");
            for (size_t i = 0; !st && i < pad->n_outer; i++)
                sol->el[e].outer_id[i] = w.labels[vp_domain_at(&w, pad->outer[i].cell)];
            /* the faces' half cells from the box's geometry, as the whole domain's would give them */
            if (!st && geo && c->faces == VP_FACES_SUBVOXEL) st = vp_electrode_outer_geometry(sol, e, box, plo, geo);
            if (!st)
                vp_log_debug("solve: %s at (%.1f, %.1f, %.1f) mm: %zu contact faces (%.2f cm^2), %zu pad voxels, on a box of "
                             "%dx%dx%d cells",
                             what, pad->skin_mm[0], pad->skin_mm[1], pad->skin_mm[2], pad->n_contact,
                             pad->contact_area_m2 * 1e4, pad->n_pad, w.win_n[0], w.win_n[1], w.win_n[2]);
            free(w.owner);
            vp_solve_part_drop(sol);
            return st;
        }
        /* the pad code's nearest skin in the window is the domain's when it lies within the reach */
        double d_mm;
        const int found = vp_pad_skin_distance(&w, sol->sigma_of_id, sol->el[e].position_mm, &d_mm);
        free(w.owner);
        vp_solve_part_drop(sol);
        if (whole || (found && d_mm <= reach)) return st;
        vp_error_clear();
        reach *= 4;
    }
}

/* Rank 0: the positions on the body mask, the domain's grid on the body's box and the pads. */
static vp_status place_root(vp_solution *sol, const vp_labels *v, const vp_solve_config *c, int use_geo)
{
    double t0 = vp_time_now(), c0 = vp_fd_cpu_now();
    vp_labels_scan scan;
    vp_status st = c->source->scan(c->source->ctx, &scan);
    if (st) return st;
    vp_log_debug("solve: streamed pass over the labels: %dx%dx%d cells, body %d..%d x %d..%d x %d..%d, %zu leaves, "
                 "%zu of %zu blocks on the body's surface (%.2f s, %.2f s CPU)",
                 scan.dims[0], scan.dims[1], scan.dims[2], scan.lo[0], scan.hi[0], scan.lo[1], scan.hi[1], scan.lo[2],
                 scan.hi[2], scan.n_leaves, scan.body.n_mixed,
                 (size_t)scan.body.bdims[0] * scan.body.bdims[1] * scan.body.bdims[2], vp_time_now() - t0,
                 vp_fd_cpu_now() - c0);
    /* the volume as the positions see it: its whole grid (v's origin is its cell 0's, v a box read
     * from cell 0), its landmarks, and the mask for its labels */
    vp_labels whole = *v;
    whole.grid.nx = scan.dims[0], whole.grid.ny = scan.dims[1], whole.grid.nz = scan.dims[2];
    whole.labels = whole.regions = NULL, whole.geometry = NULL;
    whole.body = &scan.body;
    int margin;
    if (!(st = vp_solve_positions(&whole, c, sol, &margin)) &&
        !(st = vp_domain_grid(&whole.grid, scan.lo, scan.hi, margin, &sol->dom)))
        st = vp_solve_part_open(sol, c, scan.dims, margin, use_geo, v->regions != NULL);
    vp_labels_scan_free(&scan);
    sol->times.t_domain = vp_time_now() - t0;
    sol->cpu.t_domain = vp_fd_cpu_now() - c0;
    vp_log_debug("solve: positions and domain %.2f s (%.2f s CPU)", sol->times.t_domain, sol->cpu.t_domain);
    const double t1 = vp_time_now(), c1 = vp_fd_cpu_now();
    for (int e = 0; e < c->n_el && !st; e++) {
        if (c->bc == VP_BC_VOLTAGE && c->el[e].pad.thickness_mm <= 0)
            vp_log_debug("electrode %s (%s): no pad: the fixed voltage acts on the skin", c->el[e].name, c->el[e].position);
        st = place_pad(sol, c, e);
    }
    sol->times.t_pads = vp_time_now() - t1;
    sol->cpu.t_pads = vp_fd_cpu_now() - c1;
    return st;
}

/* Every rank: the conducting cells of every plane of the domain along each axis over this
 * rank's slabs (k-ranges of the domain, read by box), summed over the ranks; then the conducting
 * box (the planes that hold one) and its planes. Collective. */
static vp_status count_planes(vp_solution *sol)
{
    const vp_grid *g = &sol->dom.grid;
    const int dims[3] = {g->nx, g->ny, g->nz}, nr = vp_petsc_size(), me = vp_petsc_rank();
    const size_t nt = (size_t)dims[0] + dims[1] + dims[2];
    double *cnt = calloc(nt, sizeof *cnt); /* planes along x, then y, then z */
    vp_status st = vp_petsc_agree(cnt ? VP_OK : vp_error_set(VP_ERR_MEM, "solve: out of memory for the planes"));
    if (st) {
        free(cnt);
        return st;
    }
    const int ns = nr > PLACE_SLABS ? nr : PLACE_SLABS;
    for (int s = me; s < ns && !st; s += nr) {
        const int k0 = (int)((long)dims[2] * s / ns), k1 = (int)((long)dims[2] * (s + 1) / ns);
        if (k1 <= k0) continue;
        const int lo[3] = {0, 0, k0}, n[3] = {dims[0], dims[1], k1 - k0};
        int plo[3];
        const vp_domain *b;
        const vp_geometry *geo;
        vp_solve_part_drop(sol);
        if ((st = vp_solve_part_box(sol, lo, n, &b, &geo, plo))) break;
        const vp_grid *bg = &b->grid;
        for (int k = k0; k < k1; k++)
            for (int j = 0; j < dims[1]; j++) {
                const uint16_t *row = b->labels + vp_grid_index(bg, -plo[0], j - plo[1], k - plo[2]);
                size_t m = 0;
                for (int i = 0; i < dims[0]; i++)
                    if (sol->sigma_of_id[row[i]] > 0) cnt[i]++, m++;
                cnt[dims[0] + j] += (double)m, cnt[dims[0] + dims[1] + k] += (double)m;
            }
    }
    vp_solve_part_drop(sol);
    if ((st = vp_petsc_agree(st))) {
        free(cnt);
        return st;
    }
    vp_petsc_sum(cnt, nt); /* counts below 2^53: exact in doubles */
    int lo[3], hi[3];
    size_t *planes[3] = {NULL, NULL, NULL};
    for (int a = 0, at = 0; a < 3; at += dims[a], a++) {
        lo[a] = dims[a], hi[a] = -1;
        for (int q = 0; q < dims[a]; q++)
            if (cnt[at + q] > 0) lo[a] = q < lo[a] ? q : lo[a], hi[a] = q;
        /* no conducting cell: lo = dims, hi = -1, as vp_solve_conducting_box gives it */
        planes[a] = malloc((size_t)(hi[a] >= lo[a] ? hi[a] - lo[a] + 2 : 1) * sizeof *planes[a]);
        for (int q = lo[a]; planes[a] && q <= hi[a]; q++) planes[a][q - lo[a]] = (size_t)cnt[at + q];
    }
    free(cnt);
    st = vp_petsc_agree(planes[0] && planes[1] && planes[2] ? VP_OK
                                                            : vp_error_set(VP_ERR_MEM, "solve: out of memory for the planes"));
    if (st) {
        for (int a = 0; a < 3; a++) free(planes[a]);
        return st;
    }
    vp_solve_part_set_conducting(sol, lo, hi, planes);
    return VP_OK;
}

vp_status vp_solve_part_place(vp_solution *sol, const vp_labels *v, const vp_solve_config *c)
{
    const int use_geo = sol->geo != NULL;
    sol->geo = NULL; /* every rank's faces take the geometry of the box it reads */
    vp_status st = vp_petsc_rank() == 0 ? place_root(sol, v, c, use_geo) : VP_OK;
    if ((st = vp_solve_part_share(sol, c, st))) return st;
    const double t0 = vp_time_now(), c0 = vp_fd_cpu_now();
    st = count_planes(sol);
    vp_log_debug("solve: the conducting planes from slabs of the domain %.2f s (%.2f s CPU)", vp_time_now() - t0,
                 vp_fd_cpu_now() - c0);
    if (!st) vp_solve_part_placed(sol);
    return st;
}
