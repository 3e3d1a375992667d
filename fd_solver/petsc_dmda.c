/* The PETSc backend's distributed operator (petsc_op.h): a DMDA over the box of conducting cells,
 * one sub-box per rank; each rank builds the native system of its sub-box with the caller's
 * builder (the native solver's assembly: conductivities, pads, harmonic or sub-voxel faces) and
 * fills its own rows from those face conductances: diag = dg + sum g, -g per conducting
 * neighbour, as vp_fd_stencil's rows of the native operator. Cells outside the solve (air,
 * sinus, floating parts, the DMDA's padding) are identity rows with b = 0: decoupled, they cost
 * the Krylov method nothing and keep the grid structured for -pc_type mg. */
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

/* Row of owned cell (i,j,k) (DMDA coordinates, storage index c in the whole system): with A NULL
 * only counts. Returns the entries set. */
static PetscErrorCode set_row(const vp_petsc_op *op, const vp_fd_system *sub, const int box_lo[3], const float *dg,
                              PetscInt i, PetscInt j, PetscInt k, size_t c, Mat A)
{
    MatStencil row = {.k = k, .j = j, .i = i, .c = 0}, col[7];
    PetscScalar val[7];
    if (!c || !(dg[c] >= 0)) { /* outside the solve */
        val[0] = 1.0;
        return MatSetValuesStencil(A, 1, &row, 1, &row, val, INSERT_VALUES);
    }
    const PetscInt ijk[3] = {i, j, k};
    const int p[3] = {op->clo[0] + (int)i, op->clo[1] + (int)j, op->clo[2] + (int)k};
    double diag = dg[c];
    int m = 1;
    for (int a = 0; a < 3; a++)
        for (int side = 0; side < 2; side++) { /* the - face is the + face of the - neighbour */
            int q[3] = {p[0], p[1], p[2]};
            PetscInt nb[3] = {ijk[0], ijk[1], ijk[2]};
            nb[a] += side ? 1 : -1;
            if (nb[a] < 0 || nb[a] >= op->M[a]) continue;
            if (!side) q[a]--;
            const double g = (float)sub_face(sub, box_lo, q, a);
            diag += g;
            if (g > 0) col[m] = (MatStencil){.k = nb[2], .j = nb[1], .i = nb[0], .c = 0}, val[m++] = -g;
        }
    col[0] = row, val[0] = diag;
    return MatSetValuesStencil(A, 1, &row, m, col, val, INSERT_VALUES);
}

/* The constant of every pure-current part on its cells, normalised: A's null space. */
static PetscErrorCode set_null_space(const vp_petsc_op *op, const vp_fd_problem *P)
{
    Vec *v;
    PetscScalar **a;
    MatNullSpace ns;
    PetscCall(PetscMalloc2(P->n_neumann, &v, P->n_neumann, &a));
    for (int q = 0; q < P->n_neumann; q++) {
        PetscCall(DMCreateGlobalVector(op->da, &v[q]));
        PetscCall(VecSet(v[q], 0));
        PetscCall(VecGetArray(v[q], &a[q]));
    }
    for (size_t l = 0; l < op->nloc; l++) {
        const size_t c = op->sidx[l];
        if (c && P->part[c] >= 0) a[P->part[c]][l] = 1.0 / sqrt(P->part_count[P->part[c]]);
    }
    for (int q = 0; q < P->n_neumann; q++) PetscCall(VecRestoreArray(v[q], &a[q]));
    PetscCall(MatNullSpaceCreate(PETSC_COMM_WORLD, PETSC_FALSE, P->n_neumann, v, &ns));
    PetscCall(MatSetNullSpace(op->A, ns));
    PetscCall(MatNullSpaceDestroy(&ns));
    for (int q = 0; q < P->n_neumann; q++) PetscCall(VecDestroy(&v[q]));
    PetscCall(PetscFree2(v, a));
    return 0;
}

/* The sub-box system of this rank's rows and their - neighbours, and the rows of A from it. */
static PetscErrorCode assemble(const vp_fd_system *s, const vp_petsc_box *box, vp_petsc_op *op)
{
    const MPI_Comm comm = PETSC_COMM_WORLD;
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
    for (int a = 0; a < 3; a++) op->sub_cells[a] = sub ? sub->nfull[a] : 0;
    const float *dg = s->fine.dg;
    PetscInt nsolve = 0;
    size_t l = 0;
    for (PetscInt k = op->xs[2]; k < op->xs[2] + op->xm[2]; k++)
        for (PetscInt j = op->xs[1]; j < op->xs[1] + op->xm[1]; j++)
            for (PetscInt i = op->xs[0]; i < op->xs[0] + op->xm[0]; i++, l++) {
                const size_t c = op->sidx[l];
                nsolve += c && dg[c] >= 0;
                PetscErrorCode ierr = set_row(op, sub, box_lo, dg, i, j, k, c, op->A);
                if (ierr) vp_fd_system_free(sub);
                PetscCall(ierr);
            }
    vp_fd_system_free(sub);
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &nsolve, 1, MPIU_INT, MPI_SUM, comm));
    op->n_solve = nsolve;
    PetscCall(MatAssemblyBegin(op->A, MAT_FINAL_ASSEMBLY));
    PetscCall(MatAssemblyEnd(op->A, MAT_FINAL_ASSEMBLY));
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
    /* the 7-point pattern preallocated, not filled: identity rows keep only their diagonal */
    PetscCall(DMSetMatrixPreallocateOnly(op->da, PETSC_TRUE));
    PetscCall(DMCreateMatrix(op->da, &op->A));
    PetscCall(MatSetOption(op->A, MAT_SYMMETRIC, PETSC_TRUE));
    PetscCall(assemble(s, box, op));
    if (P->n_neumann) PetscCall(set_null_space(op, P));
    /* the solver: CG + GAMG unless PETSc's options say otherwise; the native stopping test. The
     * DM gives -pc_type mg its coarsening (with -pc_mg_galerkin: Galerkin coarse operators) */
    PC pc;
    PetscCall(KSPCreate(comm, &op->ksp));
    PetscCall(KSPSetDM(op->ksp, op->da));
    PetscCall(KSPSetDMActive(op->ksp, PETSC_FALSE));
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
    if (!op->valid) return;
    KSPDestroy(&op->ksp);
    MatDestroy(&op->A);
    DMDestroy(&op->da);
    PetscFree(op->sidx);
    memset(op, 0, sizeof *op);
}

PetscErrorCode vp_petsc_op_rhs(const vp_petsc_op *op, const vp_fd_problem *P, const double *x0, Vec b, Vec x)
{
    PetscScalar *ba, *xa;
    PetscCall(VecGetArray(b, &ba));
    PetscCall(VecGetArray(x, &xa));
    for (size_t l = 0; l < op->nloc; l++) {
        const size_t c = op->sidx[l];
        /* b is 0 outside the solve, x0 NAN there */
        ba[l] = c ? P->b[c] : 0;
        xa[l] = c && x0 && isfinite(x0[c]) ? x0[c] : 0;
    }
    PetscCall(VecRestoreArray(b, &ba));
    PetscCall(VecRestoreArray(x, &xa));
    return 0;
}

PetscErrorCode vp_petsc_op_gather(const vp_petsc_op *op, const vp_fd_system *s, Vec x, double *xs)
{
    Vec nat, all;
    VecScatter sc;
    const PetscScalar *xa;
    PetscCall(DMDACreateNaturalVector(op->da, &nat));
    PetscCall(DMDAGlobalToNaturalBegin(op->da, x, INSERT_VALUES, nat));
    PetscCall(DMDAGlobalToNaturalEnd(op->da, x, INSERT_VALUES, nat));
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
