/* Red-black Gauss-Seidel sweeps in two storage layouts, on the same box and coefficients:
 *
 *   interleaved  each row's cells in x order, as the solver stores a level (vp_mg.h); a colour's
 *                loop runs over every second cell (stride 2), so each of its 13 streams is an
 *                interleaved load and its store a scattered one (the solver's row_update)
 *   split        each row's cells of one colour, then the other's (i = 2t + parity): every
 *                stream of a colour's loop is unit stride (its x neighbours are the other
 *                colour's t - 1 + p and t + p, its y and z neighbours the other colour's t)
 *
 * Both do the same arithmetic in single precision (the smoother's, vp_mg_seg_cell_f) with the
 * right-hand side in double, over an nx x ny x nz box of active cells (random face conductances,
 * a Dirichlet plane), two passes per sweep (one per colour), OpenMP over planes. It prints the
 * nanoseconds per cell and sweep of each, the split layout's speed-up, and checks that both
 * give the same z (the layout changes where values live, not what is computed).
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

/* One colour of the interleaved layout on row (j,k): stride-2 loop as in mg_smooth.c */
KERNEL static void row_interleaved(const box *B, const float *zeros, int j, int k, int colour)
{
    const size_t s = at(B, 0, j, k);
    const float *gx = B->gx + s, *gy = B->gy + s, *gz = B->gz + s, *dg = B->dg + s;
    const float *gym = j > 0 ? B->gy + s - B->rowlen : zeros, *gzm = k > 0 ? B->gz + s - B->rowlen * B->ny : zeros;
    float *z = B->z + s;
    const float *zym = j > 0 ? z - B->rowlen : zeros, *zyp = j + 1 < B->ny ? z + B->rowlen : zeros;
    const float *zzm = k > 0 ? z - B->rowlen * B->ny : zeros, *zzp = k + 1 < B->nz ? z + B->rowlen * B->ny : zeros;
    const double *b = B->b + s;
    const long first = (j + k + colour) & 1, m = B->nx;
#pragma omp simd
    for (long t = first; t < m; t += 2) {
        const float d = dg[t] + gx[t - 1] + gx[t] + gym[t] + gy[t] + gzm[t] + gz[t];
        const float o = gx[t - 1] * z[t - 1] + gx[t] * z[t + 1] + gym[t] * zym[t] + gy[t] * zyp[t] + gzm[t] * zzm[t] +
                        gz[t] * zzp[t];
        z[t] = ((float)b[t] + o) / d;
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
    const double ncell = (double)nx * ny * nz;
    double best_i = INFINITY, best_s = INFINITY;
    /* alternate the layouts, sweep by sweep, and keep each one's best: a shared machine */
    for (int it = 0; it < sweeps; it++) {
        double t0 = now();
        for (int c = 0; c < 2; c++) {
#pragma omp parallel for schedule(dynamic, 1)
            for (int k = 0; k < nz; k++)
                for (int j = 0; j < ny; j++) row_interleaved(&B, zeros, j, k, c);
        }
        double t1 = now();
        for (int c = 0; c < 2; c++) {
#pragma omp parallel for schedule(dynamic, 1)
            for (int k = 0; k < nz; k++)
                for (int j = 0; j < ny; j++) row_split(&S, zeros, j, k, c);
        }
        double t2 = now();
        if (t1 - t0 < best_i) best_i = t1 - t0;
        if (t2 - t1 < best_s) best_s = t2 - t1;
    }
    /* the same sweeps from the same start: the same z */
    double maxdiff = 0, maxz = 0;
    for (int k = 0; k < nz; k++)
        for (int j = 0; j < ny; j++)
            for (int i = 0; i < nx; i++) {
                const int c = (i + j + k) & 1, t = (i - parity(c, j, k)) / 2;
                const float a = B.z[at(&B, i, j, k)], s = S.z[c][((size_t)j + (size_t)ny * k) * S.hl + 1 + (size_t)t];
                if (fabs(a - s) > maxdiff) maxdiff = fabs(a - s);
                if (fabs(a) > maxz) maxz = fabs(a);
            }
    printf("box %d x %d x %d (%.1f M cells), %d threads, best of %d sweeps (two passes each, one per colour)\n", nx,
           ny, nz, ncell / 1e6, omp_get_max_threads(), sweeps);
    printf("interleaved (the solver's): %.3f ns per cell and sweep (%.1f ms per sweep)\n", 1e9 * best_i / ncell,
           1e3 * best_i);
    printf("split colours:              %.3f ns per cell and sweep (%.1f ms per sweep)\n", 1e9 * best_s / ncell,
           1e3 * best_s);
    printf("split / interleaved time:   %.3f (speed-up %.2fx)\n", best_s / best_i, best_i / best_s);
    printf("max |z_interleaved - z_split| = %.3g (max |z| %.3g)\n", maxdiff, maxz);
    const int same = maxdiff <= 1e-6 * (maxz > 0 ? maxz : 1);
    if (!same) fprintf(stderr, "bench_sweep_layout: the layouts' sweeps differ\n");
    free(zeros);
    free_box(&B);
    free_split(&S);
    return same ? 0 : 1;
}
