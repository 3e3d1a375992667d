/* Large arrays with transparent huge pages. On the virtual machines we run on, the first touch of
 * every 4 KiB page is a costly fault (measured 4-8 s per GB, against 1-3 s with 2 MiB pages), and
 * the solver and the surface chain touch gigabytes of fresh arrays. Where THP is in "madvise" mode
 * (the Debian default) a block of 4 MiB or more asks for huge pages with madvise(MADV_HUGEPAGE)
 * before it is touched. The blocks are ordinary malloc/calloc memory: free() them as usual. */
#ifndef VP_MEMORY_H
#define VP_MEMORY_H

#include <stddef.h>

void *vp_malloc_huge(size_t bytes);
void *vp_calloc_huge(size_t n, size_t size);

#endif
