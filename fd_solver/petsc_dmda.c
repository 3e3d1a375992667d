/* The PETSc backend's distributed operator (petsc_op.h): a DMDA over the box of conducting cells,
 * one sub-box per rank; each rank builds the native system of its sub-box with the caller's
 * builder (the native solver's assembly: conductivities, pads, harmonic or sub-voxel faces) and
 * fills its own rows from those face conductances: diag = dg + sum g, -g per conducting
 * neighbour, as vp_fd_stencil's rows of the native operator. Cells outside the solve (air,
 * sinus, floating parts, the DMDA's padding) are either not unknowns (-vp_air eliminate: each
 * rank numbers its cells in the solve, the halo exchange of the DMDA tells it its neighbours'
 * numbers) or identity rows with b = 0 (-vp_air identity: decoupled, they cost the Krylov
 * method no iterations and keep the grid structured for -pc_type mg, which needs them). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "petsc_op.h"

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

static int owned(const vp_petsc_op *op, const PetscInt t[3])
{
    for (int a = 0; a < 3; a++)
        if (t[a] < op->xs[a] || t[a] >= op->xs[a] + op->xm[a]) return 0;
    return 1;
}

/* The constant of every pure-current part on its cells, normalised: A's null space. */
static PetscErrorCode set_null_space(const vp_petsc_op *op, const vp_fd_problem *P)
{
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

/* The rows of this rank's unknowns: row_of, and with -vp_air eliminate the global number of
 * every owned and halo cell (num, over the DMDA's ghosted box gxs .. gxs + gxm - 1; -1 when
 * not an unknown), from the halo exchange of the owners' numbers. */
static PetscErrorCode number_rows(vp_petsc_op *op, const float *dg, PetscInt **num, PetscInt gxs[3], PetscInt gxm[3])
{
    const MPI_Comm comm = PETSC_COMM_WORLD;
    PetscInt nmine = 0, first = 0;
    PetscCall(PetscMalloc1(op->nloc + 1, &op->row_of));
    for (size_t l = 0; l < op->nloc; l++) {
        const int in = op->sidx[l] && dg[op->sidx[l]] >= 0;
        op->row_of[l] = op->eliminate ? (in ? nmine : -1) : (PetscInt)l;
        nmine += in;
    }
    op->n_solve = nmine;
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &op->n_solve, 1, MPIU_INT, MPI_SUM, comm));
    *num = NULL;
    if (!op->eliminate) return 0;
    PetscCallMPI(MPI_Scan(&nmine, &first, 1, MPIU_INT, MPI_SUM, comm));
    first -= nmine;
    Vec g, loc;
    PetscScalar *ga;
    const PetscScalar *la;
    PetscCall(DMCreateGlobalVector(op->da, &g));
    PetscCall(VecGetArray(g, &ga));
    for (size_t l = 0; l < op->nloc; l++) ga[l] = op->row_of[l] >= 0 ? (PetscScalar)(first + op->row_of[l]) : -1.0;
    PetscCall(VecRestoreArray(g, &ga));
    PetscCall(DMCreateLocalVector(op->da, &loc));
    PetscCall(DMGlobalToLocalBegin(op->da, g, INSERT_VALUES, loc));
    PetscCall(DMGlobalToLocalEnd(op->da, g, INSERT_VALUES, loc));
    PetscCall(DMDAGetGhostCorners(op->da, &gxs[0], &gxs[1], &gxs[2], &gxm[0], &gxm[1], &gxm[2]));
    const size_t ng = (size_t)gxm[0] * (size_t)gxm[1] * (size_t)gxm[2];
    PetscCall(PetscMalloc1(ng, num));
    PetscCall(VecGetArrayRead(loc, &la));
    for (size_t q = 0; q < ng; q++) (*num)[q] = (PetscInt)la[q];
    PetscCall(VecRestoreArrayRead(loc, &la));
    PetscCall(VecDestroy(&loc));
    PetscCall(VecDestroy(&g));
    return 0;
}

static PetscInt num_at(const PetscInt *num, const PetscInt gxs[3], const PetscInt gxm[3], const PetscInt t[3])
{
    return num[(t[0] - gxs[0]) + gxm[0] * ((t[1] - gxs[1]) + gxm[1] * (t[2] - gxs[2]))];
}

/* This rank's rows of A from its sub-box system: with A NULL, counts each row's entries in the
 * diagonal and off-diagonal blocks (-vp_air eliminate's preallocation). */
static PetscErrorCode fill_rows(const vp_petsc_op *op, const vp_fd_system *sub, const int box_lo[3], const float *dg,
                                const PetscInt *num, const PetscInt gxs[3], const PetscInt gxm[3], Mat A,
                                PetscInt *d_nnz, PetscInt *o_nnz)
{
    PetscInt nb[7][3], ijk[3], cols[7];
    PetscScalar val[7];
    size_t l = 0;
    for (ijk[2] = op->xs[2]; ijk[2] < op->xs[2] + op->xm[2]; ijk[2]++)
        for (ijk[1] = op->xs[1]; ijk[1] < op->xs[1] + op->xm[1]; ijk[1]++)
            for (ijk[0] = op->xs[0]; ijk[0] < op->xs[0] + op->xm[0]; ijk[0]++, l++) {
                const size_t c = op->sidx[l];
                const int in = c && dg[c] >= 0;
                if (!in && op->eliminate) continue;
                int m = 1;
                if (in) m = row_entries(op, sub, box_lo, dg, ijk, c, nb, val);
                else memcpy(nb[0], ijk, sizeof ijk), val[0] = 1.0; /* outside the solve */
                if (!op->eliminate) {
                    MatStencil row = {.k = ijk[2], .j = ijk[1], .i = ijk[0]}, col[7];
                    for (int q = 0; q < m; q++) col[q] = (MatStencil){.k = nb[q][2], .j = nb[q][1], .i = nb[q][0]};
                    PetscCall(MatSetValuesStencil(A, 1, &row, m, col, val, INSERT_VALUES));
                    continue;
                }
                for (int q = 0; q < m; q++) {
                    cols[q] = num_at(num, gxs, gxm, nb[q]);
                    /* a conducting neighbour is in the cell's own part: in the solve as well */
                    if (cols[q] < 0) SETERRQ(PETSC_COMM_SELF, PETSC_ERR_PLIB, "a neighbour of a cell in the solve is not");
                    if (!A) (owned(op, nb[q]) ? d_nnz : o_nnz)[op->row_of[l]]++;
                }
                if (A) PetscCall(MatSetValues(A, 1, cols, m, cols, val, INSERT_VALUES));
            }
    return 0;
}

/* The sub-box system of this rank's rows and their - neighbours, and A from it. */
static PetscErrorCode assemble(const vp_fd_system *s, const vp_petsc_box *box, vp_petsc_op *op)
{
    const MPI_Comm comm = PETSC_COMM_WORLD;
    const float *dg = s->fine.dg;
    int lo[3], hi[3], box_lo[3] = {0, 0, 0};
    for (int a = 0; a < 3; a++)
        lo[a] = op->clo[a] + (int)op->xs[a] - 1 - SUBBOX_HALO, hi[a] = op->clo[a] + (int)(op->xs[a] + op->xm[a]) + SUBBOX_HALO;
    vp_fd_system *sub = NULL;
    const vp_status st = box->build(box->ctx, lo, hi, &sub, box_lo);
    int bad = st != VP_OK, any = bad;
    PetscCallMPI(MPI_Allreduce(&bad, &any, 1, MPI_INT, MPI_MAX, comm));
    if (any) {
        vp_fd_system_free(sub);
        SETERRQ(comm, PETSC_ERR_LIB, "the sub-box system of a rank: %s", bad ? vp_error_message() : "another rank failed");
    }
    PetscInt *num, gxs[3], gxm[3];
    PetscErrorCode ierr = number_rows(op, dg, &num, gxs, gxm);
    if (!ierr && op->eliminate) {
        PetscInt nmine = 0, *d_nnz = NULL, *o_nnz = NULL;
        for (size_t l = 0; l < op->nloc; l++) nmine += op->row_of[l] >= 0;
        ierr = PetscCalloc2(nmine + 1, &d_nnz, nmine + 1, &o_nnz);
        if (!ierr) ierr = fill_rows(op, sub, box_lo, dg, num, gxs, gxm, NULL, d_nnz, o_nnz);
        if (!ierr) ierr = MatCreateAIJ(comm, nmine, nmine, op->n_solve, op->n_solve, 0, d_nnz, 0, o_nnz, &op->A);
        PetscFree2(d_nnz, o_nnz);
    } else if (!ierr) {
        /* the 7-point pattern preallocated, not filled: identity rows keep only their diagonal */
        ierr = DMSetMatrixPreallocateOnly(op->da, PETSC_TRUE);
        if (!ierr) ierr = DMCreateMatrix(op->da, &op->A);
    }
    if (!ierr) ierr = MatSetOption(op->A, MAT_SYMMETRIC, PETSC_TRUE);
    for (int a = 0; a < 3; a++) op->sub_cells[a] = sub ? sub->nfull[a] : 0;
    if (!ierr) ierr = fill_rows(op, sub, box_lo, dg, num, gxs, gxm, op->A, NULL, NULL);
    vp_fd_system_free(sub);
    PetscCall(PetscFree(num));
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

PetscErrorCode vp_petsc_op_build(const vp_fd_system *s, const vp_petsc_box *box, const vp_fd_problem *P,
                                 const vp_fd_solve_opts *o, vp_petsc_op *op)
{
    const MPI_Comm comm = PETSC_COMM_WORLD;
    int lo[3], hi[3];
    vp_fd_system_box(s, lo, hi);
    for (int a = 0; a < 3; a++) op->clo[a] = lo[a], op->M[a] = padded(hi[a] - lo[a] + 1);
    PetscCall(DMDACreate3d(comm, DM_BOUNDARY_NONE, DM_BOUNDARY_NONE, DM_BOUNDARY_NONE, DMDA_STENCIL_STAR, op->M[0],
                           op->M[1], op->M[2], PETSC_DECIDE, PETSC_DECIDE, PETSC_DECIDE, 1, 1, NULL, NULL, NULL, &op->da));
    PetscCall(DMSetOptionsPrefix(op->da, "vp_"));
    PetscCall(DMSetFromOptions(op->da));
    PetscCall(DMSetUp(op->da));
    PetscCall(DMDAGetCorners(op->da, &op->xs[0], &op->xs[1], &op->xs[2], &op->xm[0], &op->xm[1], &op->xm[2]));
    op->nloc = (size_t)op->xm[0] * (size_t)op->xm[1] * (size_t)op->xm[2];
    /* the storage index of every owned cell in the whole system (its diagonal, b and x) */
    PetscCall(PetscMalloc1(op->nloc + 1, &op->sidx));
    const size_t n0 = (size_t)s->nfull[0], n1 = (size_t)s->nfull[1];
    size_t l = 0;
    for (PetscInt k = op->xs[2]; k < op->xs[2] + op->xm[2]; k++)
        for (PetscInt j = op->xs[1]; j < op->xs[1] + op->xm[1]; j++)
            for (PetscInt i = op->xs[0]; i < op->xs[0] + op->xm[0]; i++, l++) {
                const size_t gi = (size_t)(lo[0] + i), gj = (size_t)(lo[1] + j), gk = (size_t)(lo[2] + k);
                op->sidx[l] = gi < n0 && gj < n1 && (int)gk < s->nfull[2] ? vp_fd_system_index(s, gi + n0 * (gj + n1 * gk)) : 0;
            }
    PetscCall(air_layout(op));
    PetscCall(assemble(s, box, op));
    if (P->n_neumann) PetscCall(set_null_space(op, P));
    /* the solver: CG + GAMG unless PETSc's options say otherwise; the native stopping test. The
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
    PetscCall(PCSetType(pc, PCGAMG));
    PetscCall(KSPSetNormType(op->ksp, KSP_NORM_UNPRECONDITIONED));
    PetscCall(KSPSetTolerances(op->ksp, o->tol > 0 ? o->tol : 1e-8, PETSC_DEFAULT, PETSC_DEFAULT,
                               o->max_iter > 0 ? o->max_iter : 200));
    PetscCall(KSPSetFromOptions(op->ksp));
    PetscCall(KSPSetUp(op->ksp));
    op->valid = 1;
    return 0;
}

void vp_petsc_op_free(vp_petsc_op *op)
{
    /* also what a failed vp_petsc_op_build left: PETSc's destructors take NULL */
    KSPDestroy(&op->ksp);
    MatDestroy(&op->A);
    DMDestroy(&op->da);
    PetscFree(op->sidx);
    PetscFree(op->row_of);
    memset(op, 0, sizeof *op);
}

PetscErrorCode vp_petsc_op_vec(const vp_petsc_op *op, Vec *v)
{
    if (op->eliminate) return MatCreateVecs(op->A, v, NULL);
    return DMCreateGlobalVector(op->da, v);
}

PetscErrorCode vp_petsc_op_rhs(const vp_petsc_op *op, const vp_fd_problem *P, const double *x0, Vec b, Vec x)
{
    PetscScalar *ba, *xa;
    PetscCall(VecGetArray(b, &ba));
    PetscCall(VecGetArray(x, &xa));
    for (size_t l = 0; l < op->nloc; l++) {
        const size_t c = op->sidx[l];
        const PetscInt r = op->row_of[l];
        if (r < 0) continue;
        /* b is 0 outside the solve, x0 NAN there */
        ba[r] = c ? P->b[c] : 0;
        xa[r] = c && x0 && isfinite(x0[c]) ? x0[c] : 0;
    }
    PetscCall(VecRestoreArray(b, &ba));
    PetscCall(VecRestoreArray(x, &xa));
    return 0;
}

PetscErrorCode vp_petsc_op_gather(const vp_petsc_op *op, const vp_fd_system *s, Vec x, double *xs)
{
    Vec nat, all, g = x;
    VecScatter sc;
    const PetscScalar *xa;
    if (op->eliminate) { /* the unknowns onto the DMDA's cells */
        PetscScalar *ga;
        PetscCall(DMCreateGlobalVector(op->da, &g));
        PetscCall(VecGetArray(g, &ga));
        PetscCall(VecGetArrayRead(x, &xa));
        for (size_t l = 0; l < op->nloc; l++) ga[l] = op->row_of[l] >= 0 ? xa[op->row_of[l]] : 0;
        PetscCall(VecRestoreArrayRead(x, &xa));
        PetscCall(VecRestoreArray(g, &ga));
    }
    PetscCall(DMDACreateNaturalVector(op->da, &nat));
    PetscCall(DMDAGlobalToNaturalBegin(op->da, g, INSERT_VALUES, nat));
    PetscCall(DMDAGlobalToNaturalEnd(op->da, g, INSERT_VALUES, nat));
    if (g != x) PetscCall(VecDestroy(&g));
    PetscCall(VecScatterCreateToAll(nat, &sc, &all));
    PetscCall(VecScatterBegin(sc, nat, all, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecScatterEnd(sc, nat, all, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecGetArrayRead(all, &xa));
    const size_t M0 = (size_t)op->M[0], M1 = (size_t)op->M[1];
    memset(xs, 0, vp_fd_system_size(s) * sizeof *xs);
    for (PetscInt k = 0; k < op->M[2]; k++)
        for (PetscInt j = 0; j < op->M[1]; j++) {
            int i0;
            size_t first;
            const int len = vp_fd_system_row_span(s, op->clo[1] + (int)j, op->clo[2] + (int)k, &i0, &first);
            const size_t base = (size_t)(i0 - op->clo[0]) + M0 * ((size_t)j + M1 * (size_t)k);
            for (int t = 0; t < len; t++) xs[first + (size_t)t] = xa[base + (size_t)t];
        }
    PetscCall(VecRestoreArrayRead(all, &xa));
    PetscCall(VecScatterDestroy(&sc));
    PetscCall(VecDestroy(&all));
    PetscCall(VecDestroy(&nat));
    return 0;
}
