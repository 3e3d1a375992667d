/* Deterministic blocked sums (vp_blocksum.h). */
#include "vp_blocksum.h"

#include <stdlib.h>
#include <string.h>

/* at most this many blocks of one sum (its partials fit the stack), and this many for a vector
 * of sums (their partials on the heap: width doubles each); enough that a dynamic schedule
 * balances 2-16 threads */
enum { MAX_BLOCKS_ONE = 4096, MAX_BLOCKS_VEC = 64 };

int vp_blocksum(size_t n, size_t min_block, size_t width, int par, vp_block_fn fn, void *ctx, double *out)
{
    const size_t maxb = width == 1 ? MAX_BLOCKS_ONE : MAX_BLOCKS_VEC;
    size_t bs = (n + maxb - 1) / maxb;
    if (bs < min_block) bs = min_block;
    if (bs < 1) bs = 1;
    const size_t nb = (n + bs - 1) / bs;
    double one[MAX_BLOCKS_ONE], *part = one;
    if (width > 1 && !(part = calloc(nb ? nb * width : 1, sizeof *part))) return -1;
    if (width == 1) memset(one, 0, nb * sizeof *one);
#pragma omp parallel for schedule(dynamic, 1) if (par && nb > 1)
    for (size_t q = 0; q < nb; q++) fn(ctx, q * bs, q * bs + bs < n ? q * bs + bs : n, part + q * width);
    for (size_t w = 0; w < width; w++) out[w] = 0;
    for (size_t q = 0; q < nb; q++)
        for (size_t w = 0; w < width; w++) out[w] += part[q * width + w];
    if (part != one) free(part);
    return 0;
}
