/* Huge-page advice for large blocks, and the program-wide malloc settings (vp_memory.h). */
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

#include <omp.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "vp_memory.h"

#define HUGE_PAGE ((uintptr_t)2 << 20)

static void *advise(void *p, size_t bytes)
{
#ifdef MADV_HUGEPAGE
    if (p && bytes >= 2 * HUGE_PAGE) {
        uintptr_t a = ((uintptr_t)p + HUGE_PAGE - 1) & ~(HUGE_PAGE - 1), b = ((uintptr_t)p + bytes) & ~(HUGE_PAGE - 1);
        if (b > a) madvise((void *)a, b - a, MADV_HUGEPAGE); /* advice only: failure is harmless */
    }
#endif
    return p;
}

void vp_advise_huge(void *p, size_t bytes) { (void)advise(p, bytes); }

void *vp_malloc_huge(size_t bytes) { return advise(malloc(bytes ? bytes : 1), bytes); }

/* From this size up a block is zeroed by the threads, each its share of whole huge pages. calloc
 * clears it in one thread wherever the heap's top was taken before and never touched (the .vdb
 * reader's huge-page advice leaves a gigabyte so, core/vp_memory.h), and that first touch is the
 * costly fault of a virtual machine: 0.65-1.1 GB/s on one thread, 1.9 GB/s on two (a fresh
 * mapping, memset). Zeroed on every thread, the 1 mm head's solve spends 0.1 s less on it. */
#define PAR_ZERO_MIN ((size_t)8 << 20)

void *vp_calloc_huge(size_t n, size_t size)
{
    if (n && size > SIZE_MAX / n) return NULL;
    const size_t bytes = n * size;
    if (bytes < PAR_ZERO_MIN || omp_in_parallel() || omp_get_max_threads() < 2)
        return advise(calloc(n ? n : 1, size ? size : 1), bytes);
    char *p = advise(malloc(bytes), bytes);
    if (!p) return NULL;
    const size_t npage = (bytes + HUGE_PAGE - 1) / HUGE_PAGE;
#pragma omp parallel for schedule(dynamic, 4)
    for (size_t q = 0; q < npage; q++) {
        const size_t lo = q * HUGE_PAGE, hi = lo + HUGE_PAGE < bytes ? lo + HUGE_PAGE : bytes;
        memset(p + lo, 0, hi - lo);
    }
    return p;
}

void vp_tune_allocator(void)
{
#ifdef __GLIBC__
    mallopt(M_MMAP_MAX, 0);
    mallopt(M_TRIM_THRESHOLD, INT_MAX);
    /* one arena for all threads: a block freed by a worker thread (a reader's tree, a pass's
     * slab) is otherwise reusable by that thread's arena only, and the next stage's arrays are
     * fresh pages (the 1 mm head's solve: 70-75 MB less peak memory, user CPU unchanged) */
    mallopt(M_ARENA_MAX, 1);
#endif
}

void vp_heap_advise_huge(size_t bytes)
{
    void *p = malloc(bytes);
    vp_advise_huge(p, bytes);
    free(p);
}

double vp_memory_status_mb(const char *key)
{
    FILE *f = fopen("/proc/self/status", "r");
    if (!f) return -1;
    char line[256];
    double mb = -1;
    while (fgets(line, sizeof line, f))
        if (!strncmp(line, key, strlen(key))) mb = strtol(line + strlen(key), NULL, 10) / 1024.0;
    fclose(f);
    return mb;
}
