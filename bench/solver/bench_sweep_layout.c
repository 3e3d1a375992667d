/* Red-black Gauss-Seidel sweeps in two storage layouts, on the same box and coefficients:
 *
 *   interleaved  each row's cells in x order, as the solver stores a level (vp_mg.h); a colour's
 *                loop runs over every second cell (stride 2), so each of its 13 streams is an
 *                interleaved load and its store a scattered one (the solver's row_update)
 *   blend        the same layout, every cell's update computed with unit-stride loads and the
 *                other colour's lanes storing back their old values (twice the arithmetic, no
 *                shuffles, full vector stores), in place or through a 64-cell buffer (no load
 *                right after an overlapping store); "stride 2, buffer": the stride-2 loop into a
 *                buffer, put back full width
 *   split        each row's cells of one colour, then the other's (i = 2t + parity): every
 *                stream of a colour's loop is unit stride (its x neighbours are the other
 *                colour's t - 1 + p and t + p, its y and z neighbours the other colour's t)
 *
 * All do the same arithmetic in single precision (the smoother's, vp_mg_seg_cell_f) with the
 * right-hand side in double, over an nx x ny x nz box of active cells (random face conductances,
 * a Dirichlet plane), two passes per sweep (one per colour), OpenMP over planes. It prints the
 * nanoseconds per cell and sweep of each and its speed against main's, and checks that all give
 * the same z (the split layout to 1e-6, the blends bit for bit).
 *
 *   bench_sweep_layout [nx ny nz] [sweeps]     (default 256 256 256, 10; nx even)
 *
 * It measures the idea that "Known gaps" in docs/solver.md names as the next step for the fine
 * level's bandwidth fraction, without the solver's segments, wavefront and fused transfers. */
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define KERNEL __attribute__((target_clones("avx2", "default")))
#else
#define KERNEL
#endif

typedef struct {
    int nx, ny, nz;
    size_t nrow, rowlen; /* rows ny * nz; stored length of a row (nx + 2 pads) */
    float *gx, *gy, *gz, *dg, *z;
    double *b;
} box;

static double now(void) { return omp_get_wtime(); }

/* a small deterministic generator (the same coefficients for both layouts) */
static uint32_t rnd(uint64_t *s)
{
    *s = *s * 6364136223846793005ull + 1442695040888963407ull;
    return (uint32_t)(*s >> 33);
}

/* Interleaved: cell (i,j,k) at row r = j + ny k, index r * rowlen + 1 + i; rows j = -1, ny and
 * planes k = -1, nz are absent (zero rows read through a pointer to zeros). */
static size_t at(const box *B, int i, int j, int k) { return ((size_t)j + (size_t)B->ny * k) * B->rowlen + 1 + (size_t)i; }

static int alloc_box(box *B, int nx, int ny, int nz)
{
    B->nx = nx, B->ny = ny, B->nz = nz;
    B->nrow = (size_t)ny * nz;
    B->rowlen = (size_t)nx + 2;
    const size_t n = B->nrow * B->rowlen;
    B->gx = calloc(n, sizeof(float)), B->gy = calloc(n, sizeof(float)), B->gz = calloc(n, sizeof(float));
    B->dg = calloc(n, sizeof(float)), B->z = calloc(n, sizeof(float)), B->b = calloc(n, sizeof(double));
    return B->gx && B->gy && B->gz && B->dg && B->z && B->b;
}

static void free_box(box *B) { free(B->gx), free(B->gy), free(B->gz), free(B->dg), free(B->z), free(B->b); }

/* The streams of row (j,k) of the interleaved layout, indexed by i; x and z are the same row
 * (read and written), apart because the solver reads x through its segments (vp_mg_seg) */
typedef struct {
    const float *gx, *gy, *gz, *dg, *gym, *gzm, *zym, *zyp, *zzm, *zzp, *x;
    const double *b;
    float *z;
} row_ptrs;

/* (not inlined: the kernels then cannot prove x == z, as the solver cannot for its q->x) */
__attribute__((noinline)) static row_ptrs interleaved_row(const box *B, const float *zeros, int j, int k)
{
    const size_t s = at(B, 0, j, k), ry = B->rowlen, rz = B->rowlen * B->ny;
    float *z = B->z + s;
    return (row_ptrs){.gx = B->gx + s, .gy = B->gy + s, .gz = B->gz + s, .dg = B->dg + s,
                      .gym = j > 0 ? B->gy + s - ry : zeros, .gzm = k > 0 ? B->gz + s - rz : zeros,
                      .zym = j > 0 ? z - ry : zeros, .zyp = j + 1 < B->ny ? z + ry : zeros,
                      .zzm = k > 0 ? z - rz : zeros, .zzp = k + 1 < B->nz ? z + rz : zeros, .x = z, .b = B->b + s,
                      .z = z};
}

/* the update of cell t of row P (the smoother's arithmetic, vp_mg_seg_cell_f, in its order) */
static inline float cell_update(const row_ptrs *P, long t)
{
    const float d = P->dg[t] + P->gx[t - 1] + P->gx[t] + P->gym[t] + P->gy[t] + P->gzm[t] + P->gz[t];
    const float o = P->gx[t - 1] * P->x[t - 1] + P->gx[t] * P->x[t + 1] + P->gym[t] * P->zym[t] +
                    P->gy[t] * P->zyp[t] + P->gzm[t] * P->zzm[t] + P->gz[t] * P->zzp[t];
    return ((float)P->b[t] + o) / d;
}

/* keep ? old : v as a bit select: a conditional expression becomes a branch (the division sunk
 * into it) or a masked store, and gcc vectorises neither */
typedef union {
    float f;
    uint32_t u;
} fbits;
static inline float pick(uint32_t keep, float old, float v)
{
    const fbits o = {old}, n = {v}, r = {.u = (o.u & keep) | (n.u & ~keep)};
    return r.f;
}

/* One colour of the interleaved layout on row (j,k): stride-2 loop as in main's mg_smooth.c */
KERNEL static void row_interleaved(const box *B, const float *zeros, int j, int k, int colour)
{
    const row_ptrs P = interleaved_row(B, zeros, j, k);
    const long first = (j + k + colour) & 1, m = B->nx;
#pragma omp simd
    for (long t = first; t < m; t += 2) P.z[t] = cell_update(&P, t);
}

/* The same, full width: every cell's update computed (unit-stride loads), the other colour's
 * lanes storing back their old value (a blend, full vector stores). In place this is exact: a
 * colour cell's x neighbours are the other colour, which the loop leaves as they were. */
KERNEL static void row_blend(const box *B, const float *zeros, int j, int k, int colour)
{
    const row_ptrs P = interleaved_row(B, zeros, j, k);
    const int first = (j + k + colour) & 1, m = B->nx;
#pragma omp simd
    for (int t = 0; t < m; t++) P.z[t] = pick(-(uint32_t)((t ^ first) & 1), P.x[t], cell_update(&P, t));
}

/* The same through a local buffer of BLEND_BUF cells: the updates of a block first, then the
 * blend into z, so that no load of z[t - 1] follows right after the store of z[t - 8 .. t - 1]
 * (a store-to-load forwarding stall) except once per block. */
#define BLEND_BUF 64
KERNEL static void row_blend_buf(const box *B, const float *zeros, int j, int k, int colour)
{
    const row_ptrs P = interleaved_row(B, zeros, j, k);
    float v[BLEND_BUF];
    const int first = (j + k + colour) & 1, m = B->nx;
    for (int t0 = 0; t0 < m; t0 += BLEND_BUF) {
        const int n = m - t0 < BLEND_BUF ? m - t0 : BLEND_BUF;
#pragma omp simd
        for (int t = 0; t < n; t++) v[t] = cell_update(&P, t0 + t);
#pragma omp simd
        for (int t = 0; t < n; t++) P.z[t0 + t] = pick(-(uint32_t)(((t0 + t) ^ first) & 1), P.x[t0 + t], v[t]);
    }
}

/* The stride-2 loop of main with its stores into a local buffer (unit stride), then put back
 * full width: colour cell t's update is v[t / 2] whichever parity the colour starts at. */
KERNEL static void row_stride_buf(const box *B, const float *zeros, int j, int k, int colour)
{
    const row_ptrs P = interleaved_row(B, zeros, j, k);
    float v[BLEND_BUF / 2];
    const int first = (j + k + colour) & 1, m = B->nx;
    for (int t0 = 0; t0 < m; t0 += BLEND_BUF) {
        const int n = m - t0 < BLEND_BUF ? m - t0 : BLEND_BUF;
#pragma omp simd
        for (int u = 0; u < (n - first + 1) / 2; u++) v[u] = cell_update(&P, t0 + first + 2 * u);
#pragma omp simd
        for (int t = 0; t < n; t++) P.z[t0 + t] = pick(-(uint32_t)(((t0 + t) ^ first) & 1), P.x[t0 + t], v[t >> 1]);
    }
}

/* The split layout: per row, colour c's cells t = 0 .. h - 1 (i = 2t + p_c, p_c its parity in
 * the row) in array c at row r * hl + 1 + t (hl = h + 2 pads). */
typedef struct {
    int nx, ny, nz, h;
    size_t hl;
    float *gx[2], *gy[2], *gz[2], *dg[2], *z[2];
    double *b[2];
} split;

static int alloc_split(split *S, const box *B)
{
    S->nx = B->nx, S->ny = B->ny, S->nz = B->nz, S->h = B->nx / 2;
    S->hl = (size_t)S->h + 2;
    const size_t n = B->nrow * S->hl;
    int ok = 1;
    for (int c = 0; c < 2; c++) {
        S->gx[c] = calloc(n, sizeof(float)), S->gy[c] = calloc(n, sizeof(float)), S->gz[c] = calloc(n, sizeof(float));
        S->dg[c] = calloc(n, sizeof(float)), S->z[c] = calloc(n, sizeof(float)), S->b[c] = calloc(n, sizeof(double));
        ok &= S->gx[c] && S->gy[c] && S->gz[c] && S->dg[c] && S->z[c] && S->b[c];
    }
    return ok;
}

static void free_split(split *S)
{
    for (int c = 0; c < 2; c++)
        free(S->gx[c]), free(S->gy[c]), free(S->gz[c]), free(S->dg[c]), free(S->z[c]), free(S->b[c]);
}

/* parity of colour c's first cell in row (j,k): colour c holds the cells with (i + j + k) % 2 == c */
static inline int parity(int c, int j, int k) { return (c + j + k) & 1; }

static void to_split(const box *B, split *S)
{
#pragma omp parallel for schedule(static)
    for (int k = 0; k < B->nz; k++)
        for (int j = 0; j < B->ny; j++)
            for (int i = 0; i < B->nx; i++) {
                const int c = (i + j + k) & 1, t = (i - parity(c, j, k)) / 2;
                const size_t q = ((size_t)j + (size_t)B->ny * k) * S->hl + 1 + (size_t)t, s = at(B, i, j, k);
                S->gx[c][q] = B->gx[s], S->gy[c][q] = B->gy[s], S->gz[c][q] = B->gz[s];
                S->dg[c][q] = B->dg[s], S->z[c][q] = B->z[s], S->b[c][q] = B->b[s];
            }
}

/* Colour c on row (j,k) of the split layout: every stream unit stride. With p its parity, the x
 * neighbours of t are the other colour's t - 1 + p (i - 1) and t + p (i + 1); its - x face is that
 * cell's gx. The y and z neighbours (other colour, parity 1 - p there) are the other colour's t. */
KERNEL static void row_split(const split *S, const float *zeros, int j, int k, int c)
{
    const int o = 1 - c, p = parity(c, j, k);
    const size_t r = (size_t)j + (size_t)S->ny * k, q = r * S->hl + 1, ry = S->hl, rz = S->hl * S->ny;
    const float *gx = S->gx[c] + q, *gy = S->gy[c] + q, *gz = S->gz[c] + q, *dg = S->dg[c] + q;
    const float *gxo = S->gx[o] + q + p - 1, *zxm = S->z[o] + q + p - 1, *zxp = S->z[o] + q + p;
    const float *gym = j > 0 ? S->gy[o] + q - ry : zeros, *gzm = k > 0 ? S->gz[o] + q - rz : zeros;
    const float *zym = j > 0 ? S->z[o] + q - ry : zeros, *zyp = j + 1 < S->ny ? S->z[o] + q + ry : zeros;
    const float *zzm = k > 0 ? S->z[o] + q - rz : zeros, *zzp = k + 1 < S->nz ? S->z[o] + q + rz : zeros;
    const double *b = S->b[c] + q;
    float *z = S->z[c] + q;
    const long h = S->h;
#pragma omp simd
    for (long t = 0; t < h; t++) {
        const float d = dg[t] + gxo[t] + gx[t] + gym[t] + gy[t] + gzm[t] + gz[t];
        const float v = gxo[t] * zxm[t] + gx[t] * zxp[t] + gym[t] * zym[t] + gy[t] * zyp[t] + gzm[t] * zzm[t] +
                        gz[t] * zzp[t];
        z[t] = ((float)b[t] + v) / d;
    }
}

int main(int argc, char **argv)
{
    int nx = 256, ny = 256, nz = 256, sweeps = 10;
    if (argc >= 4) nx = atoi(argv[1]), ny = atoi(argv[2]), nz = atoi(argv[3]);
    if (argc >= 5) sweeps = atoi(argv[4]);
    if (nx < 4 || nx % 2 || ny < 2 || nz < 2 || sweeps < 1) {
        fprintf(stderr, "usage: bench_sweep_layout [nx ny nz] [sweeps]   (nx even, >= 4)\n");
        return 2;
    }
    box B;
    split S;
    if (!alloc_box(&B, nx, ny, nz) || !alloc_split(&S, &B)) {
        fprintf(stderr, "bench_sweep_layout: out of memory for %d x %d x %d cells\n", nx, ny, nz);
        return 1;
    }
    uint64_t seed = 12345;
    for (int k = 0; k < nz; k++)
        for (int j = 0; j < ny; j++)
            for (int i = 0; i < nx; i++) {
                const size_t s = at(&B, i, j, k);
                /* faces to the box's outside carry nothing; a Dirichlet plane at k = 0 */
                B.gx[s] = i + 1 < nx ? 0.1f + (float)(rnd(&seed) % 1000) / 1000.0f : 0;
                B.gy[s] = j + 1 < ny ? 0.1f + (float)(rnd(&seed) % 1000) / 1000.0f : 0;
                B.gz[s] = k + 1 < nz ? 0.1f + (float)(rnd(&seed) % 1000) / 1000.0f : 0;
                B.dg[s] = k == 0 ? 1.0f : 0.0f;
                B.b[s] = (double)(rnd(&seed) % 1000) / 1000.0 - 0.5;
            }
    to_split(&B, &S);
    float *zeros = calloc(B.rowlen + S.hl, sizeof *zeros);
    if (!zeros) return 1;
    /* the blend variants sweep the same box with a z of their own */
    enum { NV = 5, NI = NV - 1 };
    static const char *name[NV] = {"interleaved (main's)", "interleaved, blend", "interleaved, blend buffer",
                                   "stride 2, buffer", "split colours"};
    static void (*const kern[NI])(const box *, const float *, int, int, int) = {row_interleaved, row_blend,
                                                                                  row_blend_buf, row_stride_buf};
    box V[NI] = {B, B, B, B};
    const size_t nstore = B.nrow * B.rowlen;
    for (int v = 1; v < NI; v++)
        if (!(V[v].z = calloc(nstore, sizeof(float)))) return 1;
    const double ncell = (double)nx * ny * nz;
    double best[NV];
    for (int v = 0; v < NV; v++) best[v] = INFINITY;
    /* alternate the variants, sweep by sweep, and keep each one's best: a shared machine */
    for (int it = 0; it < sweeps; it++)
        for (int v = 0; v < NV; v++) {
            const double t0 = now();
            for (int c = 0; c < 2; c++) {
#pragma omp parallel for schedule(dynamic, 1)
                for (int k = 0; k < nz; k++)
                    for (int j = 0; j < ny; j++) {
                        if (v < NI) kern[v](&V[v], zeros, j, k, c);
                        else row_split(&S, zeros, j, k, c);
                    }
            }
            const double dt = now() - t0;
            if (dt < best[v]) best[v] = dt;
        }
    /* the same sweeps from the same start: the same z, bit for bit */
    double maxdiff = 0, maxz = 0;
    size_t nblend = 0;
    for (int k = 0; k < nz; k++)
        for (int j = 0; j < ny; j++)
            for (int i = 0; i < nx; i++) {
                const int c = (i + j + k) & 1, t = (i - parity(c, j, k)) / 2;
                const size_t q = at(&B, i, j, k);
                const float a = B.z[q], s = S.z[c][((size_t)j + (size_t)ny * k) * S.hl + 1 + (size_t)t];
                if (fabs(a - s) > maxdiff) maxdiff = fabs(a - s);
                if (fabs(a) > maxz) maxz = fabs(a);
                for (int v = 1; v < NI; v++) nblend += memcmp(&a, &V[v].z[q], sizeof a) != 0;
            }
    printf("box %d x %d x %d (%.1f M cells), %d threads, best of %d sweeps (two passes each, one per colour)\n", nx,
           ny, nz, ncell / 1e6, omp_get_max_threads(), sweeps);
    for (int v = 0; v < NV; v++)
        printf("%-26s %.3f ns per cell and sweep (%.1f ms per sweep, %.2fx main's speed)\n", name[v],
               1e9 * best[v] / ncell, 1e3 * best[v], best[0] / best[v]);
    printf("max |z_interleaved - z_split| = %.3g (max |z| %.3g); cells where a blend differs: %zu\n", maxdiff, maxz,
           nblend);
    const int same = maxdiff <= 1e-6 * (maxz > 0 ? maxz : 1) && nblend == 0;
    if (!same) fprintf(stderr, "bench_sweep_layout: the variants' sweeps differ\n");
    for (int v = 1; v < NI; v++) free(V[v].z);
    free(zeros);
    free_box(&B);
    free_split(&S);
    return same ? 0 : 1;
}
