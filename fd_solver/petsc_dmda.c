/* The PETSc backend's distributed operator (petsc_op.h): a DMDA over the box of conducting cells,
 * one sub-box per rank; each rank builds the native system of its sub-box only, with the caller's
 * builder (the native solver's assembly: conductivities, pads, harmonic or sub-voxel faces), adds
 * its own cells' boundary conditions with the caller's code, sets up the problem with the parts
 * reduced over the ranks (vp_fd_problem_setup_dist: components of the owned cells joined across
 * the sub-boxes' sides through the DMDA's halo) and fills its own rows from those face
 * conductances: diag = dg + sum g, -g per conducting neighbour and per edge link (petsc_links.c),
 * as vp_fd_stencil's rows of the native operator. Cells outside the solve (air, sinus, floating
 * parts, the DMDA's padding) are either not unknowns (-vp_air eliminate: each rank numbers its
 * cells in the solve, a halo exchange tells it its neighbours' numbers) or identity rows with
 * b = 0 (-vp_air identity: decoupled, they cost the Krylov method no iterations and keep the
 * grid structured for -pc_type mg, which needs them). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "petsc_op.h"
#include "vp_union_find.h"

/* Cells of the sub-box the face code reads beyond the faces asked for: the sub-voxel window
 * (VP_SV_MAXW cells around a face's two cells) and the face's far cell. */
#define SUBBOX_HALO (VP_SV_MAXW + 2)
/* The DMDA's size along an axis is padded with identity rows to 1 + a multiple of this, so that
 * DMDA coarsening (-pc_type mg) can halve it four times. */
#define DMDA_COARSEN 16

static PetscInt padded(PetscInt m)
{
    return 1 + (m - 1 + DMDA_COARSEN - 1) / DMDA_COARSEN * DMDA_COARSEN;
}

/* Face conductance (S) between grid cell p and its + neighbour along axis a, from the sub-box
 * system (box_lo: its first cell); 0 outside it. */
static double sub_face(const vp_fd_system *sub, const int box_lo[3], const int p[3], int a)
{
    if (!sub) return 0;
    size_t q = 0, stride = 1;
    for (int d = 0; d < 3; d++) {
        const int r = p[d] - box_lo[d];
        if (r < 0 || r >= sub->nfull[d]) return 0;
        q += stride * (size_t)r;
        stride *= (size_t)sub->nfull[d];
    }
    return vp_fd_system_face(sub, a, q);
}

/* Row of owned cell (i,j,k) (DMDA coordinates, storage index c in the whole system, in the
 * solve): the diagonal, then every conducting neighbour (DMDA coordinates nb, value -g).
 * Returns the entries. */
static int row_entries(const vp_petsc_op *op, const vp_fd_system *sub, const int box_lo[3], const float *dg,
                       const PetscInt ijk[3], size_t c, PetscInt nb[7][3], PetscScalar val[7])
{
    const int p[3] = {op->clo[0] + (int)ijk[0], op->clo[1] + (int)ijk[1], op->clo[2] + (int)ijk[2]};
    double diag = dg[c];
    int m = 1;
    for (int a = 0; a < 3; a++)
        for (int side = 0; side < 2; side++) { /* the - face is the + face of the - neighbour */
            int q[3] = {p[0], p[1], p[2]};
            PetscInt t[3] = {ijk[0], ijk[1], ijk[2]};
            t[a] += side ? 1 : -1;
            if (t[a] < 0 || t[a] >= op->M[a]) continue;
            if (!side) q[a]--;
            const double g = (float)sub_face(sub, box_lo, q, a);
            diag += g;
            if (g > 0) memcpy(nb[m], t, sizeof t), val[m++] = -g;
        }
    memcpy(nb[0], ijk, 3 * sizeof *ijk), val[0] = diag;
    return m;
}

/* The constant of every pure-current part on its cells, normalised: A's null space. */
static PetscErrorCode set_null_space(const vp_petsc_op *op)
{
    const vp_fd_problem *P = &op->P;
    Vec *v;
    PetscScalar **a;
    MatNullSpace ns;
    PetscCall(PetscMalloc2(P->n_neumann, &v, P->n_neumann, &a));
    for (int q = 0; q < P->n_neumann; q++) {
        PetscCall(vp_petsc_op_vec(op, &v[q]));
        PetscCall(VecSet(v[q], 0));
        PetscCall(VecGetArray(v[q], &a[q]));
    }
    for (size_t l = 0; l < op->nloc; l++) {
        const size_t c = op->sidx[l];
        if (op->row_of[l] >= 0 && c && P->part[c] >= 0) a[P->part[c]][op->row_of[l]] = 1.0 / sqrt(P->part_count[P->part[c]]);
    }
    for (int q = 0; q < P->n_neumann; q++) PetscCall(VecRestoreArray(v[q], &a[q]));
    PetscCall(MatNullSpaceCreate(PETSC_COMM_WORLD, PETSC_FALSE, P->n_neumann, v, &ns));
    PetscCall(MatSetNullSpace(op->A, ns));
    PetscCall(MatNullSpaceDestroy(&ns));
    for (int q = 0; q < P->n_neumann; q++) PetscCall(VecDestroy(&v[q]));
    PetscCall(PetscFree2(v, a));
    return 0;
}

/* The global rows around this rank's cells and the edge links' entries of its rows (fill_rows). */
typedef struct {
    PetscInt *num;
    PetscInt gxs[3], gxm[3];
    vp_petsc_link_entry *link;
    size_t nlink;
} rows_ctx;
/* a row's entries: the diagonal, 6 faces, 12 edge links */
#define ROW_MAX 19

/* The rows of this rank's unknowns, row_of (*nrows of them), and the global row of every owned and
 * halo cell, edge and corner neighbours included (R->num, over the ghosted box R->gxs .. R->gxs +
 * R->gxm - 1; -1 when not an unknown), from the box DMDA's halo exchange of the owners' numbers:
 * the DMDA's numbering for -vp_air identity, the cells in the solve for -vp_air eliminate. */
static PetscErrorCode number_rows(vp_petsc_op *op, const float *dg, rows_ctx *R, PetscInt *nrows)
{
    const MPI_Comm comm = PETSC_COMM_WORLD;
    PetscInt nmine = 0, first = 0;
    PetscCall(PetscMalloc1(op->nloc + 1, &op->row_of));
    for (size_t l = 0; l < op->nloc; l++) {
        const int in = op->sidx[l] && dg[op->sidx[l]] >= 0;
        op->row_of[l] = op->eliminate ? (in ? nmine : -1) : (PetscInt)l;
        nmine += in;
    }
    op->n_solve = op->n_mine = nmine;
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &op->n_solve, 1, MPIU_INT, MPI_SUM, comm));
    *nrows = op->eliminate ? nmine : (PetscInt)op->nloc;
    PetscCallMPI(MPI_Scan(nrows, &first, 1, MPIU_INT, MPI_SUM, comm));
    first -= *nrows;
    PetscScalar *own, *ghost;
    PetscCall(PetscMalloc1(op->nloc + 1, &own));
    for (size_t l = 0; l < op->nloc; l++) own[l] = op->row_of[l] >= 0 ? (PetscScalar)(first + op->row_of[l]) : -1.0;
    PetscCall(vp_petsc_links_exchange(op, own, &ghost, R->gxs, R->gxm));
    PetscCall(PetscFree(own));
    const size_t ng = (size_t)R->gxm[0] * (size_t)R->gxm[1] * (size_t)R->gxm[2];
    PetscCall(PetscMalloc1(ng, &R->num));
    for (size_t q = 0; q < ng; q++) R->num[q] = (PetscInt)ghost[q];
    PetscCall(PetscFree(ghost));
    return 0;
}

static PetscInt num_at(const rows_ctx *R, const PetscInt t[3])
{
    return R->num[(t[0] - R->gxs[0]) + R->gxm[0] * ((t[1] - R->gxs[1]) + R->gxm[1] * (t[2] - R->gxs[2]))];
}

/* This rank's rows of A from its sub-box system: the faces' entries and the edge links' (R->link,
 * by owned cell); with A NULL, counts each row's entries in the diagonal and off-diagonal blocks
 * (the preallocation). */
static PetscErrorCode fill_rows(const vp_petsc_op *op, const vp_fd_system *sub, const int box_lo[3], const float *dg,
                                const rows_ctx *R, Mat A, PetscInt *d_nnz, PetscInt *o_nnz)
{
    PetscInt nb[ROW_MAX][3], ijk[3], cols[ROW_MAX];
    PetscScalar val[ROW_MAX];
    size_t l = 0, e = 0;
    for (ijk[2] = op->xs[2]; ijk[2] < op->xs[2] + op->xm[2]; ijk[2]++)
        for (ijk[1] = op->xs[1]; ijk[1] < op->xs[1] + op->xm[1]; ijk[1]++)
            for (ijk[0] = op->xs[0]; ijk[0] < op->xs[0] + op->xm[0]; ijk[0]++, l++) {
                const size_t c = op->sidx[l];
                const int in = c && dg[c] >= 0;
                if (!in && op->eliminate) continue;
                int m = 1;
                if (in) m = row_entries(op, sub, box_lo, dg, ijk, c, nb, val);
                else memcpy(nb[0], ijk, sizeof ijk), val[0] = 1.0; /* outside the solve */
                /* (a link's cells are both in the solve; dg holds (1 + VP_MG_LINK_DAMP) g of it, the
                 * native smoother's diagonal: the operator's row has g, fd_solve.c) */
                for (; e < R->nlink && R->link[e].l <= l; e++)
                    if (R->link[e].l == l && in && m < ROW_MAX) {
                        memcpy(nb[m], R->link[e].t, sizeof ijk), val[m++] = R->link[e].v;
                        val[0] += VP_MG_LINK_DAMP * R->link[e].v;
                    }
                for (int q = 0; q < m; q++) {
                    cols[q] = num_at(R, nb[q]);
                    /* a conducting neighbour is in the cell's own part: in the solve as well */
                    if (cols[q] < 0) SETERRQ(PETSC_COMM_SELF, PETSC_ERR_PLIB, "a neighbour of a cell in the solve is not");
                    if (!A) (vp_petsc_op_owns(op, nb[q]) ? d_nnz : o_nnz)[op->row_of[l]]++;
                }
                if (A) PetscCall(MatSetValues(A, 1, cols, m, cols, val, INSERT_VALUES));
            }
    return 0;
}

/* A from this rank's sub-box system, preallocated row by row: in the DMDA's layout (-vp_air
 * identity: -pc_type mg's coarsening is the DMDA's) or of the cells in the solve only. */
static PetscErrorCode assemble(vp_petsc_op *op)
{
    const MPI_Comm comm = PETSC_COMM_WORLD;
    const vp_fd_system *sub = op->sub;
    const int *box_lo = op->box_lo;
    const float *dg = sub ? sub->fine.dg : NULL;
    rows_ctx R = {NULL, {0, 0, 0}, {0, 0, 0}, NULL, 0};
    PetscInt nrows = 0, *d_nnz = NULL, *o_nnz = NULL;
    PetscErrorCode ierr = number_rows(op, dg, &R, &nrows);
    const PetscInt N = op->eliminate ? op->n_solve : op->M[0] * op->M[1] * op->M[2];
    if (!ierr) ierr = vp_petsc_links_entries(op, &R.link, &R.nlink);
    if (!ierr) ierr = PetscCalloc2(nrows + 1, &d_nnz, nrows + 1, &o_nnz);
    if (!ierr) ierr = fill_rows(op, sub, box_lo, dg, &R, NULL, d_nnz, o_nnz);
    if (!ierr) ierr = MatCreateAIJ(comm, nrows, nrows, N, N, 0, d_nnz, 0, o_nnz, &op->A);
    PetscFree2(d_nnz, o_nnz);
    if (!ierr) ierr = MatSetOption(op->A, MAT_SYMMETRIC, PETSC_TRUE);
    for (int a = 0; a < 3; a++) op->sub_cells[a] = sub ? sub->nfull[a] : 0;
    if (!ierr) ierr = fill_rows(op, sub, box_lo, dg, &R, op->A, NULL, NULL);
    PetscCall(PetscFree(R.num));
    PetscCall(PetscFree(R.link));
    PetscCall(ierr);
    PetscCall(MatAssemblyBegin(op->A, MAT_FINAL_ASSEMBLY));
    PetscCall(MatAssemblyEnd(op->A, MAT_FINAL_ASSEMBLY));
    return 0;
}

/* -vp_air eliminate|identity; without it, identity for -pc_type mg (its coarsening is the
 * DMDA's) and eliminate otherwise (docs/solver.md: the measurement) */
static PetscErrorCode air_layout(vp_petsc_op *op)
{
    const char *names[] = {"identity", "eliminate", "VpAir", "", NULL};
    char pc[64] = "";
    PetscCall(PetscOptionsGetString(NULL, NULL, "-pc_type", pc, sizeof pc, NULL));
    PetscInt which = strcmp(pc, PCMG) == 0 ? 0 : 1;
    PetscCall(PetscOptionsGetEList(NULL, NULL, "-vp_air", names, 2, &which, NULL));
    op->eliminate = which == 1;
    return 0;
}

/* vp_fd_problem_dist's merge: the components of this rank's cells (comp, by storage index of
 * sub) numbered globally (rank offsets), joined to the neighbours' across every face with g > 0
 * between an owned cell and a halo cell (both sides' sub-box systems hold that face, equal to the
 * whole grid's), then one union-find over all ranks' components, on every rank. */
static vp_status merge_parts(void *ctx, const int32_t *comp, size_t ncomp, const vp_fd_comp *ci, size_t *nglob,
                             vp_fd_comp **gci, int32_t *map)
{
    vp_petsc_op *op = ctx;
    const MPI_Comm comm = PETSC_COMM_WORLD;
    int size;
    MPI_Comm_size(comm, &size);
    int64_t mine = (int64_t)ncomp, first = 0, total = 0;
    MPI_Scan(&mine, &first, 1, MPI_INT64_T, MPI_SUM, comm);
    first -= mine;
    MPI_Allreduce(&mine, &total, 1, MPI_INT64_T, MPI_SUM, comm);
    /* every owned cell's global component (-1: none), and the halo's from the neighbours */
    Vec g, loc;
    PetscScalar *ga;
    const PetscScalar *la;
    PetscInt gxs[3], gxm[3];
    int64_t *edge = NULL, *all_edge = NULL, *p = NULL;
    double *pack = NULL, *all_pack = NULL;
    int *cnt = NULL, *disp = NULL;
    size_t ne = 0, cap = 0;
    vp_status rc = VP_OK;
    if (DMCreateGlobalVector(op->da, &g) || DMCreateLocalVector(op->da, &loc))
        return vp_error_set(VP_ERR_MEM, "PETSc: out of memory for the parts' halo");
    VecGetArray(g, &ga);
    for (size_t l = 0; l < op->nloc; l++) {
        const size_t c = op->sidx[l];
        ga[l] = c && comp[c] >= 0 ? (PetscScalar)(first + comp[c]) : -1.0;
    }
    VecRestoreArray(g, &ga);
    DMGlobalToLocalBegin(op->da, g, INSERT_VALUES, loc);
    DMGlobalToLocalEnd(op->da, g, INSERT_VALUES, loc);
    DMDAGetGhostCorners(op->da, &gxs[0], &gxs[1], &gxs[2], &gxm[0], &gxm[1], &gxm[2]);
    VecGetArrayRead(loc, &la);
    PetscInt ijk[3];
    for (ijk[2] = op->xs[2]; ijk[2] < op->xs[2] + op->xm[2]; ijk[2]++)
        for (ijk[1] = op->xs[1]; ijk[1] < op->xs[1] + op->xm[1]; ijk[1]++)
            for (ijk[0] = op->xs[0]; ijk[0] < op->xs[0] + op->xm[0]; ijk[0]++) {
                const PetscInt lq = (ijk[0] - gxs[0]) + gxm[0] * ((ijk[1] - gxs[1]) + gxm[1] * (ijk[2] - gxs[2]));
                const int64_t me = (int64_t)la[lq];
                if (me < 0) continue;
                for (int a = 0; a < 3; a++)
                    for (int side = 0; side < 2; side++) {
                        PetscInt t[3] = {ijk[0], ijk[1], ijk[2]};
                        t[a] += side ? 1 : -1;
                        if (t[a] < 0 || t[a] >= op->M[a] || vp_petsc_op_owns(op, t)) continue;
                        const int64_t other =
                            (int64_t)la[(t[0] - gxs[0]) + gxm[0] * ((t[1] - gxs[1]) + gxm[1] * (t[2] - gxs[2]))];
                        int q[3] = {op->clo[0] + (int)ijk[0], op->clo[1] + (int)ijk[1], op->clo[2] + (int)ijk[2]};
                        if (!side) q[a]--;
                        if (other < 0 || !((float)sub_face(op->sub, op->box_lo, q, a) > 0)) continue;
                        if (ne + 2 > cap) {
                            cap = cap ? 2 * cap : 1024;
                            int64_t *e2 = realloc(edge, cap * sizeof *edge);
                            if (!e2) {
                                rc = vp_error_set(VP_ERR_MEM, "PETSc: out of memory for the parts' halo");
                                goto scan_done;
                            }
                            edge = e2;
                        }
                        edge[ne++] = me, edge[ne++] = other;
                    }
            }
scan_done:
    VecRestoreArrayRead(loc, &la);
    VecDestroy(&loc);
    VecDestroy(&g);
    rc = vp_petsc_agree(rc);
    if (rc) goto done;
    /* every rank's components (5 numbers each) and edges, on every rank */
    cnt = malloc(2 * (size_t)size * sizeof *cnt), disp = cnt ? cnt + size : NULL;
    pack = malloc((5 * ncomp + 1) * sizeof *pack);
    all_pack = malloc((5 * (size_t)total + 1) * sizeof *all_pack);
    p = malloc(((size_t)total + 1) * sizeof *p);
    rc = vp_petsc_agree(cnt && pack && all_pack && p ? VP_OK : vp_error_set(VP_ERR_MEM, "PETSc: out of memory for the parts"));
    if (rc) goto done;
    for (size_t q = 0; q < ncomp; q++) {
        double *r = pack + 5 * q;
        r[0] = ci[q].has_dir, r[1] = ci[q].has_cur, r[2] = ci[q].amps, r[3] = ci[q].abs_amps, r[4] = (double)ci[q].count;
    }
    int n5 = (int)(5 * ncomp), ne_i = (int)ne;
    (void)MPI_Allgather(&n5, 1, MPI_INT, cnt, 1, MPI_INT, comm);
    for (int r = 0, o = 0; r < size; r++) disp[r] = o, o += cnt[r];
    (void)MPI_Allgatherv(pack, n5, MPI_DOUBLE, all_pack, cnt, disp, MPI_DOUBLE, comm);
    (void)MPI_Allgather(&ne_i, 1, MPI_INT, cnt, 1, MPI_INT, comm);
    int ne_all = 0;
    for (int r = 0; r < size; r++) disp[r] = ne_all, ne_all += cnt[r];
    all_edge = malloc(((size_t)ne_all + 1) * sizeof *all_edge);
    rc = vp_petsc_agree(all_edge ? VP_OK : vp_error_set(VP_ERR_MEM, "PETSc: out of memory for the parts"));
    if (rc) goto done;
    (void)MPI_Allgatherv(edge, ne_i, MPI_INT64_T, all_edge, cnt, disp, MPI_INT64_T, comm);
    for (int64_t q = 0; q < total; q++) p[q] = q;
    for (int q = 0; q + 1 < ne_all; q += 2) vp_uf_union(p, all_edge[q], all_edge[q + 1]);
    /* global components in the order of their smallest member (a root is its component's
     * smallest member: it comes first); a root's p becomes -1 - its number */
    for (int64_t q = 0; q < total; q++) p[q] = vp_uf_find(p, q);
    *gci = calloc((size_t)total + 1, sizeof **gci);
    rc = vp_petsc_agree(*gci ? VP_OK : vp_error_set(VP_ERR_MEM, "PETSc: out of memory for the parts"));
    if (rc) goto done;
    size_t m = 0;
    for (int64_t q = 0; q < total; q++) {
        size_t k;
        if (p[q] == q) k = m++, p[q] = -1 - (int64_t)k;
        else k = (size_t)(-1 - p[p[q]]);
        const double *u = all_pack + 5 * q;
        vp_fd_comp *c = &(*gci)[k];
        c->has_dir |= u[0] != 0, c->has_cur |= u[1] != 0;
        c->amps += u[2], c->abs_amps += u[3], c->count += (size_t)u[4];
        if (q >= first && q < first + mine) map[q - first] = (int32_t)k;
    }
    *nglob = m;
    /* every owned cell's global component: the connectivity check after the solves */
    free(op->gcomp);
    if (!(op->gcomp = malloc((op->nloc + 1) * sizeof *op->gcomp)))
        rc = vp_error_set(VP_ERR_MEM, "PETSc: out of memory for the parts");
    for (size_t l = 0; op->gcomp && l < op->nloc; l++) {
        const size_t c = op->sidx[l];
        op->gcomp[l] = c && comp[c] >= 0 ? map[comp[c]] : -1;
    }
done:
    free(edge), free(all_edge), free(p), free(pack), free(all_pack), free(cnt);
    return rc;
}

static vp_status sum_ranks(void *ctx, double *v, size_t n)
{
    (void)ctx;
    MPI_Allreduce(MPI_IN_PLACE, v, (int)n, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
    return VP_OK;
}

/* l[0..parts-1]: M cells split into parts of about equal weight w (w[i] for i < len, 0 beyond),
 * each at least one cell. */
static void balanced_split(const size_t *w, int len, PetscInt M, PetscInt parts, PetscInt *l)
{
    double tot = 0;
    for (int i = 0; i < len; i++) tot += (double)w[i];
    PetscInt b = 0, i = 0;
    double acc = 0; /* the weight of cells 0 .. i - 1 */
    for (PetscInt q = 0; q < parts; q++) {
        PetscInt e = M;
        if (q + 1 < parts) {
            const double target = tot * (double)(q + 1) / (double)parts;
            while (i < M && acc < target) acc += i < len ? (double)w[i] : 0, i++;
            e = i;
            if (e < b + 1) e = b + 1;
            if (e > M - (parts - 1 - q)) e = M - (parts - 1 - q);
            for (; i < e; i++) acc += i < len ? (double)w[i] : 0; /* acc: the weight of cells 0 .. i - 1 */
            for (; i > e; i--) acc -= i - 1 < len ? (double)w[i - 1] : 0;
        }
        l[q] = e - b, b = e;
    }
}

/* The DMDA over box's cells (padded), once per box; with -vp_air eliminate each axis is split
 * so that the ranks get about as many conducting cells (PETSc's own split is even in cells: the
 * middle of a head holds most of them), with identity rows (-pc_type mg's coarsening) evenly. */
static PetscErrorCode make_dmda(const vp_petsc_box *box, vp_petsc_op *op)
{
    if (op->da && !memcmp(op->clo, box->lo, sizeof op->clo) && !memcmp(op->chi, box->hi, sizeof op->chi)) return 0;
    vp_petsc_op_free(op, 0);
    for (int a = 0; a < 3; a++)
        op->dims[a] = box->dims[a], op->clo[a] = box->lo[a], op->chi[a] = box->hi[a],
        op->M[a] = padded(box->hi[a] - box->lo[a] + 1);
    PetscCall(DMDACreate3d(PETSC_COMM_WORLD, DM_BOUNDARY_NONE, DM_BOUNDARY_NONE, DM_BOUNDARY_NONE, DMDA_STENCIL_STAR,
                           op->M[0], op->M[1], op->M[2], PETSC_DECIDE, PETSC_DECIDE, PETSC_DECIDE, 1, 1, NULL, NULL, NULL,
                           &op->da));
    PetscCall(DMSetOptionsPrefix(op->da, "vp_"));
    PetscCall(DMSetFromOptions(op->da));
    PetscCall(DMSetUp(op->da));
    PetscCall(air_layout(op));
    if (op->eliminate && box->planes[0] && box->planes[1] && box->planes[2]) {
        /* PETSc's process grid, each axis split by the conducting cells of its planes */
        PetscInt np[3], *l[3];
        PetscCall(DMDAGetInfo(op->da, NULL, NULL, NULL, NULL, &np[0], &np[1], &np[2], NULL, NULL, NULL, NULL, NULL, NULL));
        PetscCall(PetscMalloc3(np[0], &l[0], np[1], &l[1], np[2], &l[2]));
        for (int a = 0; a < 3; a++) balanced_split(box->planes[a], box->hi[a] - box->lo[a] + 1, op->M[a], np[a], l[a]);
        PetscCall(DMDestroy(&op->da));
        PetscCall(DMDACreate3d(PETSC_COMM_WORLD, DM_BOUNDARY_NONE, DM_BOUNDARY_NONE, DM_BOUNDARY_NONE, DMDA_STENCIL_STAR,
                               op->M[0], op->M[1], op->M[2], np[0], np[1], np[2], 1, 1, l[0], l[1], l[2], &op->da));
        PetscCall(PetscFree3(l[0], l[1], l[2]));
        PetscCall(DMSetOptionsPrefix(op->da, "vp_"));
        PetscCall(DMSetUp(op->da));
    }
    PetscCall(DMDAGetCorners(op->da, &op->xs[0], &op->xs[1], &op->xs[2], &op->xm[0], &op->xm[1], &op->xm[2]));
    op->nloc = (size_t)op->xm[0] * (size_t)op->xm[1] * (size_t)op->xm[2];
    PetscCall(vp_petsc_links_dmda(op));
    return 0;
}

/* This rank's sub-box system (its cells, the - neighbours and the sub-voxel window), the storage
 * index of every owned cell in it and the owned mask. */
static vp_status make_sub(const vp_petsc_box *box, vp_petsc_op *op)
{
    int lo[3], hi[3];
    for (int a = 0; a < 3; a++)
        lo[a] = op->clo[a] + (int)op->xs[a] - 1 - SUBBOX_HALO, hi[a] = op->clo[a] + (int)(op->xs[a] + op->xm[a]) + SUBBOX_HALO;
    vp_status st = box->build(box->ctx, lo, hi, &op->sub, op->box_lo);
    if (st) return st;
    op->has_sub = 1, op->key = box->key;
    free(op->sidx), free(op->own), free(op->gcomp);
    op->gcomp = NULL;
    op->sidx = calloc(op->nloc + 1, sizeof *op->sidx);
    op->own = op->sub ? calloc(vp_fd_system_size(op->sub), 1) : NULL;
    if (!op->sidx || (op->sub && !op->own)) return vp_error_set(VP_ERR_MEM, "PETSc: out of memory for the sub-box");
    if (!op->sub) return VP_OK;
    const vp_fd_system *sub = op->sub;
    const size_t n0 = (size_t)sub->nfull[0], n1 = (size_t)sub->nfull[1];
    size_t l = 0;
    for (PetscInt k = op->xs[2]; k < op->xs[2] + op->xm[2]; k++)
        for (PetscInt j = op->xs[1]; j < op->xs[1] + op->xm[1]; j++)
            for (PetscInt i = op->xs[0]; i < op->xs[0] + op->xm[0]; i++, l++) {
                const int q[3] = {op->clo[0] + (int)i - op->box_lo[0], op->clo[1] + (int)j - op->box_lo[1],
                                  op->clo[2] + (int)k - op->box_lo[2]};
                if (q[0] < 0 || q[1] < 0 || q[2] < 0 || q[0] >= sub->nfull[0] || q[1] >= sub->nfull[1] || q[2] >= sub->nfull[2])
                    continue;
                op->sidx[l] = vp_fd_system_index(sub, (size_t)q[0] + n0 * ((size_t)q[1] + n1 * (size_t)q[2]));
                op->own[op->sidx[l]] = op->sidx[l] != 0;
            }
    op->own[0] = 0;
    return VP_OK;
}

/* This rank's cells in grid cells: own_lo .. own_hi - 1. */
static void own_box(const vp_petsc_op *op, int own_lo[3], int own_hi[3])
{
    for (int a = 0; a < 3; a++)
        own_lo[a] = op->clo[a] + (int)op->xs[a], own_hi[a] = op->clo[a] + (int)(op->xs[a] + op->xm[a]);
}

PetscErrorCode vp_petsc_op_problem(const vp_petsc_box *box, vp_petsc_op *op, vp_status *st)
{
    int own_lo[3], own_hi[3];
    PetscCall(make_dmda(box, op));
    *st = VP_OK;
    if (!op->has_sub || op->key != box->key) {
        if (op->has_P) vp_fd_problem_free(&op->P), op->has_P = 0;
        vp_petsc_op_free(op, 1);
        vp_fd_system_free(op->sub), op->sub = NULL, op->has_sub = 0;
        *st = vp_petsc_agree(make_sub(box, op));
        if (*st) return 0;
        /* its edge links (collective: their conductances' unit is the whole grid's) */
        own_box(op, own_lo, own_hi);
        const int *n = op->sub ? op->sub->nfull : own_lo; /* (not read without a system) */
        if (box->links) *st = vp_petsc_agree(box->links(box->ctx, op->sub, op->box_lo, n, own_lo, own_hi));
        if (*st) return 0;
    }
    if (op->has_P) vp_fd_problem_free(&op->P), op->has_P = 0;
    if (op->sub) {
        vp_fd_system *sub = op->sub;
        vp_fd_system_clear_bc(sub);
        own_box(op, own_lo, own_hi);
        *st = box->bcs(box->ctx, sub, op->box_lo, sub->nfull, own_lo, own_hi);
    }
    if ((*st = vp_petsc_agree(*st))) return 0;
    static vp_fd_problem_dist dist;
    dist = (vp_fd_problem_dist){op->own, merge_parts, sum_ranks, op, vp_petsc_links_halo};
    *st = vp_petsc_agree(vp_fd_problem_setup_dist(op->sub, &dist, &op->P));
    op->has_P = *st == VP_OK;
    return 0;
}

static uint64_t hash_words(uint64_t h, const void *p, size_t bytes)
{
    const unsigned char *b = p;
    for (size_t i = 0; i + 4 <= bytes; i += 4) {
        uint32_t u;
        memcpy(&u, b + i, 4);
        h = (h ^ u) * 1099511628211ull;
    }
    return h ^ bytes;
}

#if defined(PETSC_HAVE_HYPRE)
/* BoomerAMG's settings for 3-D problems (hypre's own are for 2-D: Falgout coarsening at strength
 * 0.25 and classical interpolation grow the coarse operators' stencils level by level): HMIS
 * coarsening, extended+i interpolation of at most 4 entries per row, strength 0.5, one level of
 * aggressive coarsening. On the 2 mm head they take 8.9 s of set-up CPU and 1.33 GB against
 * hypre's defaults' 15.2 s and 2.15 GB and GAMG's 15.1 s and 1.41 GB, for 12 iterations of CG
 * (docs/solver.md, "PETSc backend"). Into the options database unless the user set them, so
 * that PETSc's options still choose. */
static PetscErrorCode boomeramg_defaults(void)
{
    static const char *const opt[][2] = {{"-pc_hypre_boomeramg_coarsen_type", "HMIS"},
                                         {"-pc_hypre_boomeramg_interp_type", "ext+i"},
                                         {"-pc_hypre_boomeramg_P_max", "4"},
                                         {"-pc_hypre_boomeramg_strong_threshold", "0.5"},
                                         {"-pc_hypre_boomeramg_agg_nl", "1"}};
    for (size_t q = 0; q < sizeof opt / sizeof opt[0]; q++) {
        PetscBool set;
        PetscCall(PetscOptionsHasName(NULL, NULL, opt[q][0], &set));
        if (!set) PetscCall(PetscOptionsSetValue(NULL, opt[q][0], opt[q][1]));
    }
    return 0;
}
#endif

PetscErrorCode vp_petsc_op_matrix(vp_petsc_op *op, const vp_fd_solve_opts *o, int *reused)
{
    const MPI_Comm comm = PETSC_COMM_WORLD;
    /* the matrix depends on the sub-box system (its key) and the Dirichlet part of its diagonal */
    uint64_t h = hash_words(1469598103934665603ull, &op->key, sizeof op->key);
    if (op->sub) h = hash_words(h, op->sub->fine.dg, (op->sub->fine.ncell + 2) * sizeof(float));
    const double tol = o->tol;
    const int it = o->max_iter;
    h = hash_words(hash_words(h, &tol, sizeof tol), &it, sizeof it);
    int same = op->valid && op->sig == h, all = same;
    PetscCallMPI(MPI_Allreduce(&same, &all, 1, MPI_INT, MPI_MIN, comm));
    *reused = all;
    if (all) return 0;
    vp_petsc_op_free(op, 1);
    op->sig = h;
    PetscCall(assemble(op));
    if (op->P.n_neumann) PetscCall(set_null_space(op));
    /* the solver: CG + BoomerAMG (GAMG without hypre) unless PETSc's options say otherwise; the
     * native stopping test. The
     * DM gives -pc_type mg its coarsening (with -pc_mg_galerkin: Galerkin coarse operators) */
    PC pc;
    PetscCall(KSPCreate(comm, &op->ksp));
    if (!op->eliminate) {
        PetscCall(KSPSetDM(op->ksp, op->da));
        PetscCall(KSPSetDMActive(op->ksp, PETSC_FALSE));
    }
    PetscCall(KSPSetOperators(op->ksp, op->A, op->A));
    PetscCall(KSPSetType(op->ksp, KSPCG));
    PetscCall(KSPGetPC(op->ksp, &pc));
#if defined(PETSC_HAVE_HYPRE)
    PetscCall(PCSetType(pc, PCHYPRE));
    PetscCall(PCHYPRESetType(pc, "boomeramg"));
    PetscCall(boomeramg_defaults());
#else
    PetscCall(PCSetType(pc, PCGAMG));
#endif
    PetscCall(KSPSetNormType(op->ksp, KSP_NORM_UNPRECONDITIONED));
    PetscCall(KSPSetTolerances(op->ksp, o->tol > 0 ? o->tol : 1e-8, PETSC_DEFAULT, PETSC_DEFAULT,
                               o->max_iter > 0 ? o->max_iter : 200));
    PetscCall(KSPSetFromOptions(op->ksp));
    PetscCall(KSPSetUp(op->ksp));
    op->valid = 1;
    return 0;
}

void vp_petsc_op_free(vp_petsc_op *op, int matrix_only)
{
    /* also what a failed build left: PETSc's destructors take NULL */
    KSPDestroy(&op->ksp);
    MatDestroy(&op->A);
    PetscFree(op->row_of);
    op->valid = 0;
    if (matrix_only) return;
    if (op->has_P) vp_fd_problem_free(&op->P);
    vp_fd_system_free(op->sub);
    free(op->sidx), free(op->own), free(op->gcomp);
    DMDestroy(&op->da);
    DMDestroy(&op->dab);
    memset(op, 0, sizeof *op);
}

PetscErrorCode vp_petsc_op_vec(const vp_petsc_op *op, Vec *v)
{
    if (op->eliminate) return MatCreateVecs(op->A, v, NULL);
    return DMCreateGlobalVector(op->da, v);
}

PetscErrorCode vp_petsc_op_rhs(const vp_petsc_op *op, Vec b)
{
    PetscScalar *ba;
    PetscCall(VecGetArray(b, &ba));
    for (size_t l = 0; l < op->nloc; l++) {
        const size_t c = op->sidx[l];
        const PetscInt r = op->row_of[l];
        if (r >= 0) ba[r] = c ? op->P.b[c] : 0; /* b is 0 outside the solve */
    }
    PetscCall(VecRestoreArray(b, &ba));
    return 0;
}

PetscErrorCode vp_petsc_op_output(const vp_petsc_op *op, Vec x, Vec *g)
{
    const size_t n = op->sub ? vp_fd_system_size(op->sub) : 0;
    double *xs = n ? vp_calloc_huge(n, sizeof *xs) : NULL;
    int bad = n && !xs, any = bad;
    PetscCallMPI(MPI_Allreduce(&bad, &any, 1, MPI_INT, MPI_MAX, PETSC_COMM_WORLD));
    if (any) {
        free(xs);
        SETERRQ(PETSC_COMM_WORLD, PETSC_ERR_MEM, "out of memory for the potential of a sub-box");
    }
    const PetscScalar *xa;
    PetscScalar *ga;
    PetscCall(VecGetArrayRead(x, &xa));
    for (size_t l = 0; l < op->nloc; l++)
        if (op->sidx[l] && op->row_of[l] >= 0) xs[op->sidx[l]] = xa[op->row_of[l]];
    PetscCall(VecRestoreArrayRead(x, &xa));
    vp_fd_problem_output(op->sub, &op->P, xs, xs); /* collective: the parts' means */
    PetscCall(DMCreateGlobalVector(op->da, g));
    PetscCall(VecGetArray(*g, &ga));
    for (size_t l = 0; l < op->nloc; l++) ga[l] = op->sidx[l] ? xs[op->sidx[l]] : NAN;
    PetscCall(VecRestoreArray(*g, &ga));
    free(xs);
    return 0;
}

PetscErrorCode vp_petsc_op_gather(const vp_petsc_op *op, Vec g, const vp_fd_system *s, int all, double *xs)
{
    Vec nat, whole;
    VecScatter sc;
    const PetscScalar *xa;
    int rank;
    PetscCallMPI(MPI_Comm_rank(PETSC_COMM_WORLD, &rank));
    PetscCall(DMDACreateNaturalVector(op->da, &nat));
    PetscCall(DMDAGlobalToNaturalBegin(op->da, g, INSERT_VALUES, nat));
    PetscCall(DMDAGlobalToNaturalEnd(op->da, g, INSERT_VALUES, nat));
    if (all) PetscCall(VecScatterCreateToAll(nat, &sc, &whole));
    else PetscCall(VecScatterCreateToZero(nat, &sc, &whole));
    PetscCall(VecScatterBegin(sc, nat, whole, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecScatterEnd(sc, nat, whole, INSERT_VALUES, SCATTER_FORWARD));
    if (all || rank == 0) {
        PetscCall(VecGetArrayRead(whole, &xa));
        const size_t M0 = (size_t)op->M[0], M1 = (size_t)op->M[1], n = vp_fd_system_size(s);
        for (size_t c = 0; c < n; c++) xs[c] = NAN;
        for (PetscInt k = 0; k < op->M[2]; k++)
            for (PetscInt j = 0; j < op->M[1]; j++) {
                int i0;
                size_t first;
                if (op->clo[1] + j > op->chi[1] || op->clo[2] + k > op->chi[2]) continue;
                const int len = vp_fd_system_row_span(s, op->clo[1] + (int)j, op->clo[2] + (int)k, &i0, &first);
                const size_t base = (size_t)(i0 - op->clo[0]) + M0 * ((size_t)j + M1 * (size_t)k);
                for (int t = 0; t < len; t++) xs[first + (size_t)t] = xa[base + (size_t)t];
            }
        PetscCall(VecRestoreArrayRead(whole, &xa));
    }
    PetscCall(VecScatterDestroy(&sc));
    PetscCall(VecDestroy(&whole));
    PetscCall(VecDestroy(&nat));
    return 0;
}

PetscErrorCode vp_petsc_op_values(const vp_petsc_op *op, Vec g, const size_t *cell, size_t n, double *v)
{
    double *val, *found;
    const PetscScalar *ga;
    PetscCall(PetscCalloc1(2 * n + 1, &val));
    found = val + n;
    PetscCall(VecGetArrayRead(g, &ga));
    const size_t d0 = (size_t)op->dims[0], d1 = (size_t)op->dims[1];
    for (size_t q = 0; q < n; q++) {
        const PetscInt t[3] = {(PetscInt)(cell[q] % d0) - op->clo[0], (PetscInt)(cell[q] / d0 % d1) - op->clo[1],
                               (PetscInt)(cell[q] / (d0 * d1)) - op->clo[2]};
        if (!vp_petsc_op_owns(op, t)) continue;
        val[q] = ga[(t[0] - op->xs[0]) + op->xm[0] * ((t[1] - op->xs[1]) + op->xm[1] * (t[2] - op->xs[2]))];
        found[q] = 1;
    }
    PetscCall(VecRestoreArrayRead(g, &ga));
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, val, (int)(2 * n), MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD));
    for (size_t q = 0; q < n; q++) v[q] = found[q] > 0 ? val[q] : NAN;
    PetscCall(PetscFree(val));
    return 0;
}
