/* The metrics of a PETSc solve reduced over the ranks (vp_petsc_out.h): each rank runs the
 * native metric code (fd_solver/metrics.c, fields.c) on its own box of the domain grid and the
 * sums meet in MPI_Allreduce; the grey-matter |E| percentiles are order statistics found by an
 * exact distributed selection, a bisection on the values' bit patterns with one MPI_Allreduce of
 * counts per step, so no rank ever holds another's values. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include <petscsys.h>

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

void vp_petsc_rank_box(const int n[3], int lo[3], int hi[3])
{
    int size = 1, rank = 0, p[3] = {0, 0, 0};
    MPI_Comm_size(PETSC_COMM_WORLD, &size);
    MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
    MPI_Dims_create(size, 3, p);
    /* MPI_Dims_create puts the most ranks on the first axis: give them to the longest one */
    int ax[3] = {0, 1, 2};
    for (int i = 0; i < 3; i++)
        for (int j = i + 1; j < 3; j++)
            if (n[ax[j]] > n[ax[i]]) {
                int t = ax[i];
                ax[i] = ax[j], ax[j] = t;
            }
    int q[3];
    for (int i = 0; i < 3; i++) q[ax[i]] = p[i];
    const int c[3] = {rank % q[0], rank / q[0] % q[1], rank / (q[0] * q[1])};
    for (int a = 0; a < 3; a++) {
        lo[a] = (int)((long long)n[a] * c[a] / q[a]);
        hi[a] = (int)((long long)n[a] * (c[a] + 1) / q[a]);
    }
}

static void domain_box(const vp_solution *sol, int lo[3], int hi[3])
{
    const vp_grid *g = &sol->dom.grid;
    const int n[3] = {g->nx, g->ny, g->nz};
    vp_petsc_rank_box(n, lo, hi);
}

vp_status vp_petsc_power(vp_solution *sol)
{
    int lo[3], hi[3];
    domain_box(sol, lo, hi);
    return vp_petsc_agree(vp_solve_power_box(sol, lo, hi, &mpi_reduce));
}

static void rows_fn(const void *ctx, int j, int k, int i0, int i1, float *J, float *E)
{
    vp_field_rows_get(ctx, j, k, i0, i1, J, E);
}

vp_status vp_petsc_metrics(vp_solution *sol, const vp_labels *v)
{
    const vp_grid *g = &sol->dom.grid;
    vp_field_rows *fr = NULL;
    vp_status st = vp_petsc_agree(vp_field_rows_init(sol, &fr));
    if (st) return st;
    /* today every rank holds the whole arrays: its box's views of them (vp_metrics_box.h) */
    vp_metrics_box b = {.alo = {0, 0, 0}, .an = {g->nx, g->ny, g->nz}, .labels = sol->dom.labels,
                        .regions = sol->dom.regions, .fields = rows_fn, .fields_ctx = fr};
    domain_box(sol, b.lo, b.hi);
    st = vp_petsc_agree(vp_solve_metrics_box(sol, v, &b, &mpi_reduce));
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
