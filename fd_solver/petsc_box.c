/* The PETSc backend's output side on the operator's DMDA (petsc_op.h): the ranks' own boxes of the
 * grid, a rank's box of a solution received by a VecScatter of its cells only, the connected
 * components of the distributed problem at a few cells, and the DMDA's global numbering these
 * need. */
#include <math.h>
#include <stdlib.h>

#include "petsc_op.h"

PetscErrorCode vp_petsc_op_axis(const vp_petsc_op *op, int a, int *np, int **start, int *me)
{
    PetscInt p[3];
    const PetscInt *l[3];
    PetscCall(DMDAGetInfo(op->da, NULL, NULL, NULL, NULL, &p[0], &p[1], &p[2], NULL, NULL, NULL, NULL, NULL, NULL));
    PetscCall(DMDAGetOwnershipRanges(op->da, &l[0], &l[1], &l[2]));
    *np = (int)p[a];
    if (!(*start = malloc(((size_t)p[a] + 1) * sizeof **start))) SETERRQ(PETSC_COMM_SELF, PETSC_ERR_MEM, "out of memory");
    PetscInt at = 0;
    *me = 0;
    for (PetscInt q = 0; q < p[a]; q++) {
        if (at == op->xs[a]) *me = (int)q;
        const int s = op->clo[a] + (int)at;
        (*start)[q] = q == 0 ? 0 : s < op->dims[a] ? s : op->dims[a];
        at += l[a][q];
    }
    (*start)[p[a]] = op->dims[a];
    return 0;
}

PetscErrorCode vp_petsc_numbering_init(DM da, vp_petsc_numbering *N)
{
    const PetscInt *l[3];
    PetscCall(DMDAGetInfo(da, NULL, NULL, NULL, NULL, &N->np[0], &N->np[1], &N->np[2], NULL, NULL, NULL, NULL, NULL, NULL));
    PetscCall(DMDAGetOwnershipRanges(da, &l[0], &l[1], &l[2]));
    const PetscInt nr = N->np[0] * N->np[1] * N->np[2];
    PetscCall(PetscMalloc4(N->np[0] + 1, &N->s[0], N->np[1] + 1, &N->s[1], N->np[2] + 1, &N->s[2], nr + 1, &N->first));
    for (int a = 0; a < 3; a++) {
        N->s[a][0] = 0;
        for (PetscInt q = 0; q < N->np[a]; q++) N->s[a][q + 1] = N->s[a][q] + l[a][q];
    }
    N->first[0] = 0;
    for (PetscInt r = 0; r < nr; r++) {
        const PetscInt c[3] = {r % N->np[0], r / N->np[0] % N->np[1], r / (N->np[0] * N->np[1])};
        N->first[r + 1] = N->first[r] + l[0][c[0]] * l[1][c[1]] * l[2][c[2]];
    }
    return 0;
}

void vp_petsc_numbering_free(vp_petsc_numbering *N)
{
    PetscFree4(N->s[0], N->s[1], N->s[2], N->first);
}

PetscInt vp_petsc_numbering_at(const vp_petsc_numbering *N, const PetscInt t[3])
{
    PetscInt c[3];
    for (int a = 0; a < 3; a++) {
        PetscInt lo = 0, hi = N->np[a] - 1; /* the process whose range holds t[a] */
        while (lo < hi) {
            const PetscInt m = (lo + hi + 1) / 2;
            if (N->s[a][m] <= t[a]) lo = m;
            else hi = m - 1;
        }
        c[a] = lo;
    }
    const PetscInt w[3] = {N->s[0][c[0] + 1] - N->s[0][c[0]], N->s[1][c[1] + 1] - N->s[1][c[1]], 0};
    return N->first[c[0] + N->np[0] * (c[1] + N->np[1] * c[2])] + (t[0] - N->s[0][c[0]]) +
           w[0] * ((t[1] - N->s[1][c[1]]) + w[1] * (t[2] - N->s[2][c[2]]));
}

/* The stored cells of s inside the DMDA's box of conducting cells, in storage order: their
 * count; with idx, the m-th one's global number into idx[m]; with val, xs[its storage index] =
 * val[m]. */
static PetscInt box_cells(const vp_petsc_op *op, const vp_fd_system *s, const vp_petsc_numbering *N, PetscInt *idx,
                          const PetscScalar *val, double *xs)
{
    int lo[3], hi[3];
    PetscInt m = 0;
    vp_fd_system_box(s, lo, hi);
    for (int k = lo[2] > op->clo[2] ? lo[2] : op->clo[2]; k <= hi[2] && k <= op->chi[2]; k++)
        for (int j = lo[1] > op->clo[1] ? lo[1] : op->clo[1]; j <= hi[1] && j <= op->chi[1]; j++) {
            int i0;
            size_t first;
            const int len = vp_fd_system_row_span(s, j, k, &i0, &first);
            for (int t = 0; t < len; t++) {
                const int i = i0 + t;
                if (i < op->clo[0] || i > op->chi[0]) continue;
                if (idx) {
                    const PetscInt d[3] = {i - op->clo[0], j - op->clo[1], k - op->clo[2]};
                    idx[m] = vp_petsc_numbering_at(N, d);
                }
                if (val) xs[first + (size_t)t] = val[m];
                m++;
            }
        }
    return m;
}

PetscErrorCode vp_petsc_op_box_values(const vp_petsc_op *op, Vec g, const vp_fd_system *s, double *xs)
{
    vp_petsc_numbering N;
    PetscCall(vp_petsc_numbering_init(op->da, &N));
    PetscInt *idx, n = s ? box_cells(op, s, &N, NULL, NULL, NULL) : 0;
    PetscCall(PetscMalloc1(n + 1, &idx));
    if (s) box_cells(op, s, &N, idx, NULL, NULL);
    IS is;
    Vec loc;
    VecScatter sc;
    PetscCall(ISCreateGeneral(PETSC_COMM_SELF, n, idx, PETSC_OWN_POINTER, &is));
    PetscCall(VecCreateSeq(PETSC_COMM_SELF, n, &loc));
    PetscCall(VecScatterCreate(g, is, loc, NULL, &sc));
    PetscCall(VecScatterBegin(sc, g, loc, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecScatterEnd(sc, g, loc, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecScatterDestroy(&sc));
    PetscCall(ISDestroy(&is));
    if (s) {
        const PetscScalar *la;
        const size_t ns = vp_fd_system_size(s);
        for (size_t c = 0; c < ns; c++) xs[c] = NAN;
        PetscCall(VecGetArrayRead(loc, &la));
        box_cells(op, s, &N, NULL, la, xs);
        PetscCall(VecRestoreArrayRead(loc, &la));
    }
    PetscCall(VecDestroy(&loc));
    vp_petsc_numbering_free(&N);
    return 0;
}

PetscErrorCode vp_petsc_op_components(const vp_petsc_op *op, const size_t *cell, size_t n, int64_t *comp)
{
    const size_t d0 = (size_t)op->dims[0], d1 = (size_t)op->dims[1];
    for (size_t q = 0; q < n; q++) {
        const PetscInt t[3] = {(PetscInt)(cell[q] % d0) - op->clo[0], (PetscInt)(cell[q] / d0 % d1) - op->clo[1],
                               (PetscInt)(cell[q] / (d0 * d1)) - op->clo[2]};
        comp[q] = -1;
        if (op->gcomp && vp_petsc_op_owns(op, t))
            comp[q] = op->gcomp[(t[0] - op->xs[0]) + op->xm[0] * ((t[1] - op->xs[1]) + op->xm[1] * (t[2] - op->xs[2]))];
    }
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, comp, (int)n, MPI_INT64_T, MPI_MAX, PETSC_COMM_WORLD));
    return 0;
}
