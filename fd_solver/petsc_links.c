/* The edge links (fd_solver/face_links.h) in the PETSc backend's operator (petsc_op.h). Each
 * rank's sub-box system holds the links of the whole grid's system that have a cell among the
 * rank's own (the caller's vp_petsc_box.links: the same conductances to the bit as the native
 * system's); a link's other cell is an edge neighbour, in the sub-box's halo where it lies across
 * a side of the rank's box. The links' rule (vp_fd_problem_setup_dist: on between two cells of the
 * solve without a Dirichlet term) reads both cells' diagonal, the halo cell's from its owner
 * (vp_petsc_links_halo); the rows take the links' -g with the other cell's global number, both
 * exchanged over a second DMDA of the same cells and split with a box stencil: a star DMDA's
 * halo exchange leaves the edge ghosts unfilled. The diagonal holds the links' part (dg). */
#include <stdlib.h>
#include <string.h>

#include "petsc_op.h"

PetscErrorCode vp_petsc_links_dmda(vp_petsc_op *op)
{
    PetscInt np[3];
    const PetscInt *l[3];
    PetscCall(DMDestroy(&op->dab));
    PetscCall(DMDAGetInfo(op->da, NULL, NULL, NULL, NULL, &np[0], &np[1], &np[2], NULL, NULL, NULL, NULL, NULL, NULL));
    PetscCall(DMDAGetOwnershipRanges(op->da, &l[0], &l[1], &l[2]));
    PetscCall(DMDACreate3d(PETSC_COMM_WORLD, DM_BOUNDARY_NONE, DM_BOUNDARY_NONE, DM_BOUNDARY_NONE, DMDA_STENCIL_BOX, op->M[0],
                           op->M[1], op->M[2], np[0], np[1], np[2], 1, 1, l[0], l[1], l[2], &op->dab));
    PetscCall(DMSetUp(op->dab));
    return 0;
}

PetscErrorCode vp_petsc_links_exchange(const vp_petsc_op *op, const PetscScalar *own, PetscScalar **ghost, PetscInt gxs[3],
                                       PetscInt gxm[3])
{
    Vec g, loc;
    PetscScalar *ga;
    const PetscScalar *la;
    PetscCall(DMCreateGlobalVector(op->dab, &g));
    PetscCall(VecGetArray(g, &ga));
    memcpy(ga, own, op->nloc * sizeof *ga);
    PetscCall(VecRestoreArray(g, &ga));
    PetscCall(DMCreateLocalVector(op->dab, &loc));
    PetscCall(DMGlobalToLocalBegin(op->dab, g, INSERT_VALUES, loc));
    PetscCall(DMGlobalToLocalEnd(op->dab, g, INSERT_VALUES, loc));
    PetscCall(DMDAGetGhostCorners(op->dab, &gxs[0], &gxs[1], &gxs[2], &gxm[0], &gxm[1], &gxm[2]));
    const size_t ng = (size_t)gxm[0] * (size_t)gxm[1] * (size_t)gxm[2];
    PetscCall(PetscMalloc1(ng, ghost));
    PetscCall(VecGetArrayRead(loc, &la));
    memcpy(*ghost, la, ng * sizeof *la);
    PetscCall(VecRestoreArrayRead(loc, &la));
    PetscCall(VecDestroy(&loc));
    PetscCall(VecDestroy(&g));
    return 0;
}

/* The storage index in sub of DMDA cell t (0: not stored). */
static size_t sub_index(const vp_petsc_op *op, const PetscInt t[3])
{
    const vp_fd_system *sub = op->sub;
    size_t x = 0, stride = 1;
    for (int a = 0; a < 3; a++) {
        const int r = op->clo[a] + (int)t[a] - op->box_lo[a];
        if (r < 0 || r >= sub->nfull[a]) return 0;
        x += stride * (size_t)r;
        stride *= (size_t)sub->nfull[a];
    }
    return vp_fd_system_index(sub, x);
}

static PetscErrorCode halo_dg(const vp_petsc_op *op, const float *dg, float *out)
{
    PetscScalar *own, *ghost;
    PetscInt gxs[3], gxm[3], t[3];
    PetscCall(PetscMalloc1(op->nloc + 1, &own));
    for (size_t l = 0; l < op->nloc; l++) own[l] = dg && op->sidx[l] ? dg[op->sidx[l]] : -1.0;
    PetscCall(vp_petsc_links_exchange(op, own, &ghost, gxs, gxm));
    PetscCall(PetscFree(own));
    size_t q = 0;
    for (t[2] = gxs[2]; t[2] < gxs[2] + gxm[2]; t[2]++)
        for (t[1] = gxs[1]; t[1] < gxs[1] + gxm[1]; t[1]++)
            for (t[0] = gxs[0]; t[0] < gxs[0] + gxm[0]; t[0]++, q++) {
                if (!out || vp_petsc_op_owns(op, t)) continue;
                const size_t x = sub_index(op, t);
                if (x) out[x] = (float)ghost[q]; /* (a float sent as a double: exact) */
            }
    PetscCall(PetscFree(ghost));
    return 0;
}

vp_status vp_petsc_links_halo(void *ctx, const float *dg, float *out)
{
    return halo_dg(ctx, dg, out) ? vp_error_set(VP_ERR_INTERNAL, "PETSc: the halo exchange of the edge links failed") : VP_OK;
}

/* DMDA cell of storage index x of the sub-box system. */
static void cell_of(const vp_petsc_op *op, size_t x, PetscInt t[3])
{
    int p[3];
    vp_mg_level_ijk(&op->sub->fine, x, p);
    for (int a = 0; a < 3; a++) t[a] = p[a] + op->sub->lo[a] + op->box_lo[a] - op->clo[a];
}

static int entry_cmp(const void *x, const void *y)
{
    const vp_petsc_link_entry *a = x, *b = y;
    return a->l < b->l ? -1 : a->l > b->l;
}

PetscErrorCode vp_petsc_links_entries(const vp_petsc_op *op, vp_petsc_link_entry **out, size_t *n)
{
    const vp_mg_level *L = op->sub ? &op->sub->fine : NULL;
    *out = NULL, *n = 0;
    if (!L || !L->nlink) return 0;
    PetscCall(PetscMalloc1(2 * L->nlink, out));
    for (size_t q = 0; q < L->nlink; q++) {
        if (!(L->link_g[q] > 0)) continue; /* off in this solve */
        for (int e = 0; e < 2; e++) {
            const size_t x = e ? L->link_c[q] : L->link_a[q], y = e ? L->link_a[q] : L->link_c[q];
            if (!op->own[x]) continue;
            vp_petsc_link_entry *r = &(*out)[(*n)++];
            PetscInt t[3];
            cell_of(op, x, t);
            r->l = (size_t)(t[0] - op->xs[0]) +
                   (size_t)op->xm[0] * ((size_t)(t[1] - op->xs[1]) + (size_t)op->xm[1] * (size_t)(t[2] - op->xs[2]));
            cell_of(op, y, r->t);
            r->v = -(double)L->link_g[q];
        }
    }
    qsort(*out, *n, sizeof **out, entry_cmp);
    return 0;
}
