/* Large solver arrays with transparent huge pages: on the virtual machines we run on, the first
 * touch of every 4 KiB page is a costly fault (measured 4-8 s per GB, against 1-3 s with 2 MiB
 * pages), and the solve touches gigabytes of fresh arrays. Where THP is in "madvise" mode (the
 * Debian default) a block asks for huge pages with madvise(MADV_HUGEPAGE) before it is touched.
 * The blocks are ordinary malloc/calloc memory: free() them as usual. */
#include <stdint.h>
#include <stdlib.h>
#include <sys/mman.h>

#include "vp_fd_system.h"

#define HUGE_PAGE ((uintptr_t)2 << 20)

static void *advise(void *p, size_t bytes)
{
#ifdef MADV_HUGEPAGE
    if (p && bytes >= 4 * HUGE_PAGE) {
        uintptr_t a = ((uintptr_t)p + HUGE_PAGE - 1) & ~(HUGE_PAGE - 1), b = ((uintptr_t)p + bytes) & ~(HUGE_PAGE - 1);
        if (b > a) madvise((void *)a, b - a, MADV_HUGEPAGE); /* advice only: failure is harmless */
    }
#endif
    return p;
}

void *vp_fd_malloc(size_t bytes) { return advise(malloc(bytes), bytes); }

void *vp_fd_calloc(size_t n, size_t size)
{
    /* calloc leaves fresh pages untouched (they are zero), so the advice still comes first */
    return n && size > SIZE_MAX / n ? NULL : advise(calloc(n, size), n * size);
}
