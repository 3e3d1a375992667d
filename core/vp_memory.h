/* Large arrays with transparent huge pages. On the virtual machines we run on, the first touch of
 * every 4 KiB page is a costly fault (measured 4-8 s per GB, against 1-3 s with 2 MiB pages), and
 * the solver and the surface chain touch gigabytes of fresh arrays. Where THP is in "madvise" mode
 * (the Debian default) a block of 4 MiB or more asks for huge pages with madvise(MADV_HUGEPAGE)
 * before it is touched. The blocks are ordinary malloc/calloc memory: free() them as usual. */
#ifndef VP_MEMORY_H
#define VP_MEMORY_H

#include "vp_api.h"

#include <stddef.h>

VP_API void *vp_malloc_huge(size_t bytes);
/* (a block of 8 MiB or more is zeroed on OpenMP's threads when called outside a parallel region:
 * call it from the main thread or an OpenMP thread, not from another pool's) */
VP_API void *vp_calloc_huge(size_t n, size_t size);
/* The same advice for a block allocated elsewhere, before it is first touched (p may be NULL). */
VP_API void vp_advise_huge(void *p, size_t bytes);

/* For programs, not libraries: process-wide malloc settings for a program whose stages allocate and
 * free arrays of hundreds of MB one after another (the surface chain's passes and slabs, the
 * solver's stages, the segmentation's frames). glibc maps each such block fresh and unmaps it on
 * free, and on a virtual machine every first touch of a page is a costly fault; with these settings
 * freed memory stays in the heap (no mmap for large blocks, no trimming, one arena for all threads)
 * and later stages reuse it, whichever thread freed it.
 * The process keeps its peak memory until it exits. The library never calls it: the command line
 * (cli/) and the benchmarks do, once, before the work. Does nothing outside glibc. */
VP_API void vp_tune_allocator(void);
/* After vp_tune_allocator: the next `bytes` of the heap with huge-page advice, for a stage that
 * fills it with many small blocks (a reader's tree nodes): a block that size is taken, advised and
 * freed, and stays the heap's free top, which the small blocks are then cut from. Untouched, it
 * costs no memory. Without the tuning (the block is then mapped on its own) it does nothing. */
VP_API void vp_heap_advise_huge(size_t bytes);
/* This process's memory from /proc/self/status (MB; -1 unknown): key "VmRSS:" resident now,
 * "VmHWM:" its peak so far. */
VP_API double vp_memory_status_mb(const char *key);

#endif
