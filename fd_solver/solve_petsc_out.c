/* The output side of a PETSc solve in the solution (fd_solver/solve_run.c calls it after the
 * solves; vp_petsc_out.h, solve_box.h): the native connectivity check on the components joined
 * over the ranks, each rank's system and potential of its own box and a halo (with the labels
 * read by box, from its own box of the domain, which it keeps for the field and metric code), and
 * rank 0's whole view for the files it writes from whole fields. See docs/solver.md, "PETSc backend". */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "face_links.h"
#include "solve_box.h"
#include "solve_part.h"
#include "vp_log.h"
#include "vp_mg.h" /* VP_SV_MAXW */
#include "vp_petsc.h"
#include "vp_petsc_out.h"

/* The native connectivity check (check_connectivity) with the components of the last PETSc
 * solve's problem, joined over the ranks: every electrode face on the part of the first one's. */
vp_status vp_solve_petsc_connectivity(const vp_solution *sol)
{
    size_t n = 0;
    for (int e = 0; e < sol->n_el; e++) n += sol->el[e].pad.n_outer;
    size_t *cell = malloc((n ? n : 1) * sizeof *cell);
    int64_t *comp = malloc((n ? n : 1) * sizeof *comp);
    vp_status st = cell && comp ? VP_OK : vp_error_set(VP_ERR_MEM, "solve: out of memory for the connectivity check");
    for (int e = 0, q = 0; e < sol->n_el && !st; e++)
        for (size_t i = 0; i < sol->el[e].pad.n_outer; i++) cell[q++] = sol->el[e].pad.outer[i].cell;
    if ((st = vp_petsc_agree(st)) || (st = vp_petsc_components(cell, n, comp))) goto done;
    for (int e = 0, q = 0; e < sol->n_el && !st; e++)
        for (size_t i = 0; i < sol->el[e].pad.n_outer && !st; i++, q++)
            if (comp[q] != comp[0])
                st = vp_error_set(VP_ERR_ARG, "electrodes %s and %s are not connected by conducting tissue", sol->el[0].spec.name,
                                  e == 0 ? "itself" : sol->el[e].spec.name);
done:
    free(cell), free(comp);
    return st;
}

/* Cells around a rank's own box that its output system holds: the one-cell stencil of the fields
 * and the power pass, and the sub-voxel window that makes the faces there the whole grid's
 * (the sub-box systems of the solve are widened as far, petsc_dmda.c). */
#define OUTPUT_HALO (VP_SV_MAXW + 3)

vp_status vp_solve_output_box(const vp_solution *sol, int lo[3], int hi[3], int wlo[3], int wn[3], int *empty)
{
    const vp_grid *g = &sol->dom.grid;
    const int dims[3] = {g->nx, g->ny, g->nz};
    vp_status st = vp_petsc_own_box(lo, hi);
    *empty = 0;
    for (int a = 0; a < 3 && !st; a++) {
        const int whi = hi[a] + OUTPUT_HALO < dims[a] ? hi[a] + OUTPUT_HALO : dims[a];
        wlo[a] = lo[a] - OUTPUT_HALO > 0 ? lo[a] - OUTPUT_HALO : 0, wn[a] = whi - wlo[a];
        *empty |= hi[a] <= lo[a];
    }
    return st;
}

/* The links of the output system sol->sys of the box lo .. lo + n - 1 (all of them: the power
 * pass counts a link on the rank that owns its first cell) into sol->sys and, in grid indices,
 * sol->links, after a build that gave st (collective: a rank without a system takes part). */
static vp_status box_links(vp_solution *sol, vp_status st, const int lo[3], const int n[3], vp_face_links *l)
{
    if (sol->links) vp_face_links_free(sol->links), free(sol->links), sol->links = NULL;
    const int hi[3] = {lo[0] + n[0], lo[1] + n[1], lo[2] + n[2]};
    const vp_status sl = vp_solve_set_box_links(sol, sol->sigma_of_id, st ? NULL : sol->sys, l, lo, n, lo, hi, &sol->links);
    return st ? st : sl;
}

/* This rank's system of its own box (vp_petsc_own_box) and the halo, in grid coordinates (NULL
 * when none of those cells conducts), and its potential from the kept slot: the input of the
 * field and metric code. With one rank the box is the grid and the system the native one. */
vp_status vp_solve_petsc_box_output(vp_solution *sol)
{
    const vp_grid *g = &sol->dom.grid;
    const int dims[3] = {g->nx, g->ny, g->nz};
    int lo[3], hi[3], wlo[3], wn[3], empty;
    vp_status st = vp_solve_output_box(sol, lo, hi, wlo, wn, &empty);
    /* the labels read by box: the solves' reads logged, then the box of this system kept for
     * the field and metric code (no rank builds the whole domain) */
    if (sol->part) vp_solve_part_log_reads(sol);
    vp_face_links links;
    memset(&links, 0, sizeof links);
    /* (the keys of the faces round the links: the power pass composes the faces' split again) */
    free(sol->link_faces), sol->link_faces = NULL, sol->n_link_faces = 0;
    if (!st && !empty)
        st = vp_solve_system_box(sol, sol->sigma_of_id, sol->faces, wlo, wn, &sol->sys, &links, &sol->link_faces,
                                 &sol->n_link_faces);
    /* its edge links, for the power pass (each counted on the rank that owns its first cell) and
     * the fields: every rank takes part, the conductances' unit is the whole grid's */
    st = box_links(sol, st, wlo, wn, &links);
    if (sol->part) vp_solve_part_keep(sol);
    if (!st && sol->sys) vp_solve_box_regrid(sol->sys, wlo, dims);
    const size_t n = sol->sys ? vp_fd_system_size(sol->sys) : 2;
    if (!st) st = vp_solve_index_electrodes(sol);
    if (!st && !(sol->phi = vp_malloc_huge(n * sizeof(double))))
        st = vp_error_set(VP_ERR_MEM, "solve: cannot allocate the potential (%zu cells)", n);
    if ((st = vp_petsc_agree(st))) return st;
    vp_log_debug("solve: output system of rank %d's box %d..%d x %d..%d x %d..%d and a halo of %d cells: %zu cells stored",
                 vp_petsc_rank(), lo[0], hi[0] - 1, lo[1], hi[1] - 1, lo[2], hi[2] - 1, OUTPUT_HALO, n - 2);
    if (!sol->sys) sol->phi[0] = sol->phi[1] = NAN; /* what the electrode faces read (index 0) */
    st = vp_petsc_agree(vp_petsc_box_potential(VP_PETSC_KEPT, sol->sys, sol->phi));
    return st ? st : vp_petsc_agree(vp_solve_links_solved(sol));
}

vp_status vp_solve_whole_view(const vp_solution *sol, vp_solution *view)
{
    memset(view, 0, sizeof *view);
    if (vp_petsc_size() == 1) return VP_OK;
    vp_status st = VP_OK;
    vp_face_links links;
    memset(&links, 0, sizeof links);
    int lo[3] = {0, 0, 0}, n[3] = {0, 0, 0};
    if (vp_petsc_rank() == 0) {
        /* a shallow copy with its own system, potential, links and electrode indices */
        *view = *sol;
        view->sys = NULL, view->phi = NULL, view->kept = NULL, view->links = NULL, view->link_faces = NULL;
        view->el = malloc((size_t)sol->n_el * sizeof *view->el);
        if (!view->el) st = vp_error_set(VP_ERR_MEM, "solve: out of memory");
        for (int e = 0; e < sol->n_el && !st; e++) view->el[e] = sol->el[e], view->el[e].outer_x = NULL;
        /* the labels read by box: the whole domain from the whole file read again, for the view only */
        const vp_domain *wd;
        const vp_geometry *wg;
        if (!st && !sol->dom.labels && !(st = vp_solve_part_whole_domain(sol, &wd, &wg))) view->dom = *wd, view->geo = wg;
        n[0] = view->dom.grid.nx, n[1] = view->dom.grid.ny, n[2] = view->dom.grid.nz;
        if (!st)
            st = vp_solve_system_box(view, view->sigma_of_id, view->faces, lo, n, &view->sys, &links, &view->link_faces,
                                     &view->n_link_faces);
        if (!st) st = vp_solve_index_electrodes(view);
        if (!st && !(view->phi = vp_malloc_huge(vp_fd_system_size(view->sys) * sizeof(double))))
            st = vp_error_set(VP_ERR_MEM, "solve: cannot allocate the potential (%zu cells)", vp_fd_system_size(view->sys));
    }
    /* the whole grid's links on rank 0 (the other ranks in the reduction of their unit) */
    st = vp_petsc_agree(box_links(view, st, lo, n, &links));
    if (!st) st = vp_petsc_agree(vp_petsc_gather(VP_PETSC_KEPT, view->sys, 0, view->phi));
    return st ? st : vp_petsc_agree(vp_solve_links_solved(view));
}

void vp_solve_whole_view_free(vp_solution *view)
{
    if (view->part && view->dom.labels) vp_solve_part_whole_free(view->part); /* the whole domain built for it */
    if (view->el)
        for (int e = 0; e < view->n_el; e++) free(view->el[e].outer_x);
    free(view->el);
    vp_fd_system_free(view->sys);
    free(view->phi);
    if (view->links) vp_face_links_free(view->links), free(view->links);
    free(view->link_faces);
    memset(view, 0, sizeof *view);
}

