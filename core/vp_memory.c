/* Huge-page advice for large blocks, and the program-wide malloc settings (vp_memory.h). */
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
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

void *vp_calloc_huge(size_t n, size_t size)
{
    /* calloc leaves fresh pages of the main heap untouched (they are zero), so the advice still
     * comes first there. In a thread's arena it clears them first: zeroing after the advice
     * instead gave 97 k page faults for the 1 mm surface bench against 122 k, but it adds a pass
     * over every large fresh array of the solver, which calloc skips. */
    return n && size > SIZE_MAX / n ? NULL : advise(calloc(n ? n : 1, size ? size : 1), n * size);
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
