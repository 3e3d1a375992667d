/* The placement's summaries of a .vdb label volume from one streamed pass (vp_labels_scan_vdb:
 * the body's box, the body's cells per plane, a coarse view of 4^3-cell blocks), timed; run.sh
 * measures its peak memory against a whole read of the same file (`voxphantom info FILE`).
 * Usage: bench_labels_scan FILE.vdb */
#include <stdio.h>

#include "vp_labels_scan.h"
#include "vp_log.h"

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: bench_labels_scan FILE.vdb\n");
        return 2;
    }
    const double t0 = vp_time_now();
    vp_labels_scan s;
    if (vp_labels_scan_vdb(argv[1], NULL, 4, &s)) {
        fprintf(stderr, "bench_labels_scan: %s\n", vp_error_message());
        return 1;
    }
    size_t body = 0;
    for (int p = 0; p < s.dims[2]; p++) body += s.planes[2][p];
    printf("%s: %dx%dx%d cells, %zu leaves, body %d..%d x %d..%d x %d..%d, %zu body cells, scanned in %.2f s\n", argv[1],
           s.dims[0], s.dims[1], s.dims[2], s.n_leaves, s.lo[0], s.hi[0], s.lo[1], s.hi[1], s.lo[2], s.hi[2], body,
           vp_time_now() - t0);
    vp_labels_scan_free(&s);
    return 0;
}
