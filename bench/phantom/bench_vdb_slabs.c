/* Reads a label .vdb slab by slab (vp_vdb_read_labels_box, the read each PETSc rank makes of its
 * box), never whole: per slab of z slices the labels and level sets of that box only. Prints the
 * voxels of every tissue summed over the slabs (to compare with the writer's summary), the time
 * and the peak resident memory against the dense volume.
 * Usage: bench_vdb_slabs FILE.vdb NX NY NZ [SLICES_PER_SLAB (multiple of 8, default 64)] */
#include <stdio.h>
#include <stdlib.h>
#include <sys/resource.h>

#include "vp_log.h"
#include "vp_vdb.h"

int main(int argc, char **argv)
{
    if (argc < 5) {
        fprintf(stderr, "usage: bench_vdb_slabs FILE.vdb NX NY NZ [SLICES_PER_SLAB]\n");
        return 2;
    }
    const int nx = atoi(argv[2]), ny = atoi(argv[3]), nz = atoi(argv[4]);
    const int S = argc > 5 ? atoi(argv[5]) : 64;
    if (nx <= 0 || ny <= 0 || nz <= 0 || S <= 0 || S % 8) {
        fprintf(stderr, "bench_vdb_slabs: dimensions must be positive, slices a multiple of 8\n");
        return 2;
    }
    uint64_t *count = calloc(65536, sizeof *count);
    if (!count) return 1;
    double t0 = vp_time_now();
    vp_labels meta;
    vp_labels_init(&meta);
    for (int k0 = 0; k0 < nz; k0 += S) {
        const int lo[3] = {0, 0, k0}, hi[3] = {nx - 1, ny - 1, k0 + S - 1 < nz ? k0 + S - 1 : nz - 1};
        vp_labels v;
        int has_table = 0;
        if (vp_vdb_read_labels_box(argv[1], lo, hi, &v, &has_table)) {
            fprintf(stderr, "bench_vdb_slabs: %s\n", vp_error_message());
            return 1;
        }
        const size_t n = vp_grid_count(&v.grid);
        for (size_t c = 0; c < n; c++) count[v.labels[c]]++;
        if (k0 == 0) vp_tissue_table_copy(&meta.tissues, &v.tissues);
        vp_labels_free(&v);
    }
    const double t = vp_time_now() - t0;
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    const double dense_mb = (double)nx * ny * nz * 2 / 1e6;
    printf("read %s in slabs of %d slices: %.1f s, peak %.0f MB (dense labels %.0f MB)\n", argv[1], S, t,
           ru.ru_maxrss / 1e3, dense_mb);
    printf("%-14s %14s\n", "tissue", "voxels");
    for (int i = 0; i < meta.tissues.n; i++)
        if (count[meta.tissues.rows[i].id])
            printf("%-14s %14llu\n", meta.tissues.rows[i].name, (unsigned long long)count[meta.tissues.rows[i].id]);
    vp_labels_free(&meta);
    free(count);
    return 0;
}
