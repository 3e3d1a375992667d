/* Benchmark of the procedural head phantom: generation time per resolution, .vdb write and read
 * time with a NIfTI (.nii.gz) write of the same volume as the peer, and the .vdb size against the
 * dense uint16 size. Usage: bench_phantom TMPDIR RES_MM... (0.5 mm is skipped when the machine's
 * memory is too small). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "vp_labels_io.h"
#include "vp_log.h"
#include "vp_phantom.h"

static double file_mb(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 ? (double)st.st_size / 1e6 : -1;
}

static double cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int bench_res(const char *dir, double res)
{
    char vdb[4096], nii[4096];
    snprintf(vdb, sizeof vdb, "%s/head_%g.vdb", dir, res);
    snprintf(nii, sizeof nii, "%s/head_%g.nii.gz", dir, res);
    vp_labels v, back;
    double t0 = vp_time_now(), c0 = cpu_s();
    if (vp_phantom_head(res, &v)) return fprintf(stderr, "bench_phantom: %s\n", vp_error_message()), 1;
    double t_gen = vp_time_now() - t0, c_gen = cpu_s() - c0;
    size_t n = vp_grid_count(&v.grid);
    t0 = vp_time_now();
    if (vp_labels_write(vdb, &v)) return fprintf(stderr, "bench_phantom: %s\n", vp_error_message()), 1;
    double t_wvdb = vp_time_now() - t0;
    t0 = vp_time_now();
    if (vp_labels_read(vdb, NULL, &back)) return fprintf(stderr, "bench_phantom: %s\n", vp_error_message()), 1;
    double t_rvdb = vp_time_now() - t0;
    int exact = vp_grid_equal(&back.grid, &v.grid, 1e-6) && memcmp(back.labels, v.labels, n * 2) == 0 &&
                back.regions && memcmp(back.regions, v.regions, n * 2) == 0;
    vp_labels_free(&back);
    t0 = vp_time_now();
    if (vp_labels_write(nii, &v)) return fprintf(stderr, "bench_phantom: %s\n", vp_error_message()), 1;
    double t_wnii = vp_time_now() - t0;
    double dense_mb = (double)n * 2 / 1e6, vdb_mb = file_mb(vdb), nii_mb = file_mb(nii);
    printf("head phantom %g mm: %d x %d x %d = %.1f M voxels\n", res, v.grid.nx, v.grid.ny, v.grid.nz, n / 1e6);
    printf("  generate        %8.2f s   (%.1f M voxels/s; cpu %.2f s over all threads)\n", t_gen, n / 1e6 / t_gen,
           c_gen);
    printf("  write .vdb      %8.2f s   (peer: write .nii.gz %.2f s, ratio %.2f)\n", t_wvdb, t_wnii, t_wvdb / t_wnii);
    printf("  read .vdb       %8.2f s   (round trip bit-exact: %s)\n", t_rvdb, exact ? "yes" : "NO");
    printf("  .vdb size       %8.1f MB = %.1f%% of dense uint16 labels (%.1f MB), %.1f%% of labels+regions; "
           ".nii.gz %.1f MB\n",
           vdb_mb, 100 * vdb_mb / dense_mb, dense_mb, 50 * vdb_mb / dense_mb, nii_mb);
    unlink(vdb);
    unlink(nii);
    vp_labels_free(&v);
    return exact ? 0 : 1;
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: bench_phantom TMPDIR RES_MM...\n");
        return 2;
    }
    double mem_gb = (double)sysconf(_SC_PHYS_PAGES) * (double)sysconf(_SC_PAGESIZE) / 1e9;
    double load[1] = {0};
    getloadavg(load, 1);
    printf("bench_phantom: %ld cores, load average %.1f (other work on the machine slows the wall times)\n",
           sysconf(_SC_NPROCESSORS_ONLN), load[0]);
    int rc = 0;
    for (int i = 2; i < argc; i++) {
        double res = atof(argv[i]);
        /* labels + regions + the read-back copy + OpenVDB trees: about 16 bytes a voxel at 1 mm's 56 M */
        double need_gb = 56e6 / (res * res * res) * 16 / 1e9;
        if (need_gb > 0.7 * mem_gb) {
            printf("head phantom %g mm: skipped, needs about %.1f GB of the machine's %.1f GB\n", res, need_gb, mem_gb);
            continue;
        }
        rc |= bench_res(argv[1], res);
    }
    return rc;
}
