/* The metrics of a PETSc solve reduced over the ranks (vp_petsc_out.h): each rank runs the
 * native metric code (fd_solver/metrics.c, fields.c) on its own box of the domain grid
 * (vp_petsc_own_box: the DMDA's split, balanced by conducting cells), from the system and the
 * potential of that box and a halo (vp_solve_finish) and the labels of that box (with the labels
 * read by box no rank holds more of the domain, solve_part.h), and the
 * sums meet in MPI_Allreduce; the grey-matter |E| percentiles are order statistics found by an
 * exact distributed selection, a bisection on the values' bit patterns with one MPI_Allreduce of
 * counts per step, so no rank ever holds another's values. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include <petscsys.h>

#include "solve_part.h"
#include "vp_petsc.h"
#include "vp_petsc_out.h"

static void mpi_sum(void *ctx, double *x, size_t n)
{
    (void)ctx;
    (void)MPI_Allreduce(MPI_IN_PLACE, x, (int)n, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
}

static uint32_t bits_of(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

/* The k-th smallest (0-based) of the values of all ranks (x: this rank's n values, finite and
 * >= 0, reordered). For such floats the order of the bit patterns is the order of the values,
 * so bisecting the 31-bit range finds the k-th value exactly in at most 31 steps. The candidates
 * [a, b) of each rank are kept together by partitioning, so each step reads only the values
 * still inside the range. */
static float mpi_kth(void *ctx, float *x, size_t n, size_t k)
{
    (void)ctx;
    uint32_t L = 0, H = 0x7f800000u; /* the answer's bits lie in [L, H] */
    size_t a = 0, b = n;             /* this rank's values with bits in [L, H] */
    unsigned long long below = 0;    /* all ranks' values with bits < L */
    while (L < H) {
        const uint32_t M = L + (H - L) / 2;
        size_t m = a;
        for (size_t i = a; i < b; i++)
            if (bits_of(x[i]) <= M) {
                float t = x[i];
                x[i] = x[m], x[m++] = t;
            }
        unsigned long long cnt = m - a;
        (void)MPI_Allreduce(MPI_IN_PLACE, &cnt, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, PETSC_COMM_WORLD);
        if (below + cnt >= (unsigned long long)k + 1) H = M, b = m;
        else below += cnt, L = M + 1, a = m;
    }
    float f;
    memcpy(&f, &L, sizeof f);
    return f;
}

static const vp_metrics_reduce mpi_reduce = {mpi_sum, mpi_kth, NULL};

vp_status vp_petsc_power(vp_solution *sol)
{
    int lo[3], hi[3];
    vp_status st = vp_petsc_own_box(lo, hi);
    /* a rank whose box and halo hold no conducting cell has no system and no faces */
    if (!st && !sol->sys) memcpy(hi, lo, sizeof hi);
    if (!st) st = vp_solve_power_box(sol, lo, hi, &mpi_reduce);
    return vp_petsc_agree(st);
}

static void rows_fn(const void *ctx, int j, int k, int i0, int i1, float *J, float *E)
{
    const vp_field_rows *fr = ctx;
    if (fr) {
        vp_field_rows_get(fr, j, k, i0, i1, J, E);
        return;
    }
    for (size_t q = 0; q < 3 * (size_t)(i1 - i0); q++) J[q] = NAN, E[q] = NAN;
}

vp_status vp_petsc_metrics(vp_solution *sol, const vp_labels *v)
{
    vp_field_rows *fr = NULL;
    vp_status st = vp_petsc_agree(vp_field_rows_init(sol, &fr));
    if (st) return st;
    /* the rank's system and potential cover its box and a halo; the labels are the whole
     * domain's, or with the labels read by box the rank's box of it (solve_part.h), which holds
     * the same box */
    const vp_geometry *geo;
    vp_metrics_box b = {.fields = rows_fn, .fields_ctx = sol->sys ? fr : NULL};
    const vp_domain *d = vp_solve_domain_view(sol, &geo, b.alo);
    b.an[0] = d->grid.nx, b.an[1] = d->grid.ny, b.an[2] = d->grid.nz;
    b.labels = d->labels, b.regions = d->regions;
    st = vp_petsc_own_box(b.lo, b.hi);
    int owns = !st, held = d->labels != NULL;
    for (int a = 0; a < 3; a++) owns &= b.lo[a] < b.hi[a], held &= b.lo[a] >= b.alo[a] && b.hi[a] <= b.alo[a] + b.an[a];
    if (owns && !held) st = vp_error_set(VP_ERR_INTERNAL, "metrics: rank %d's labels do not hold its own box", vp_petsc_rank());
    if (!(st = vp_petsc_agree(st))) st = vp_solve_metrics_box(sol, v, &b, &mpi_reduce);
    st = vp_petsc_agree(st);
    vp_field_rows_free(fr);
    return st;
}

void vp_petsc_sum(double *x, size_t n)
{
    mpi_sum(NULL, x, n);
}

void vp_petsc_bcast_long(long *x)
{
    (void)MPI_Bcast(x, 1, MPI_LONG, 0, PETSC_COMM_WORLD);
}
