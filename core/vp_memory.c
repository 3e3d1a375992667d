/* Huge-page advice for large blocks (vp_memory.h). */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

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

void *vp_malloc_huge(size_t bytes) { return advise(malloc(bytes ? bytes : 1), bytes); }

void *vp_calloc_huge(size_t n, size_t size)
{
    if (n && size > SIZE_MAX / n) return NULL;
    size_t bytes = n * size;
    if (bytes < 2 * HUGE_PAGE) return calloc(n ? n : 1, size ? size : 1);
    /* zeroed after the advice: calloc clears memory it reuses, and in a thread's arena also fresh
     * memory, so its pages would be touched before the advice */
    void *p = advise(malloc(bytes), bytes);
    return p ? memset(p, 0, bytes) : NULL;
}
