/* Sums over an index range that come out the same bit for bit on any number of threads and
 * under any schedule. An OpenMP reduction() adds each thread's partial sum, and with dynamic
 * scheduling (which the solver uses so that a thread starved of its core takes fewer chunks)
 * which chunks make up a thread's partial changes from run to run: two identical two-thread
 * solves gave V0 apart by 1e-12 relative, and a one-thread run differed from both. Here the range
 * is cut into blocks whose size depends on its length alone, one thread sums a block in index
 * order, and the blocks' sums are added in block order. */
#ifndef VP_BLOCKSUM_H
#define VP_BLOCKSUM_H

#include <stddef.h>

/* acc[0 .. width) += the sums over the indices lo .. hi - 1 (acc is zeroed by the caller) */
typedef void (*vp_block_fn)(void *ctx, size_t lo, size_t hi, double *acc);

/* out[0 .. width) = the sums of fn over [0, n), in blocks of at least min_block indices, on the
 * threads of a parallel region when par; returns 0, or -1 (out untouched) when out of memory
 * (width > 1 only: one sum needs no allocation) */
int vp_blocksum(size_t n, size_t min_block, size_t width, int par, vp_block_fn fn, void *ctx, double *out);

#endif
