/* Benchmark: synthetic 2048 x 1216 VHP-like frames (native planar .raw) segmented by the colour
 * classifier + clean-up with VHP background removal and streamed to .vdb, for two stack lengths:
 * frames per second and peak RSS (getrusage of the child), whose ratio shows that memory does
 * not grow with the number of frames. Usage: bench_segment VOXPHANTOM WORKDIR N1 N2 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "vp_cryosim.h"
#include "vp_image_io.h"
#include "vp_labels_io.h"
#include "vp_log.h"

#define W 2048
#define H 1216
#define DISTINCT 10 /* distinct frames rendered; the stack repeats them through links */

/* A torso-like section: body ellipse with skin, fat, muscle, two lungs and a spine, varying with z. */
static void section(int k, uint16_t *lab)
{
    double s = 1 + 0.05 * sin(k * 0.7);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            double u = (x - W / 2.0) / (700 * s), v = (y - H / 2.0) / (420 * s), r = sqrt(u * u + v * v);
            uint16_t id = 0;
            if (r < 1) id = 1;                      /* skin */
            if (r < 0.97) id = 2;                   /* fat */
            if (r < 0.80) id = 3;                   /* muscle */
            double lx = (fabs(u) - 0.35) / 0.25, ly = v / 0.55;
            if (lx * lx + ly * ly < 1) id = 17;     /* lungs */
            double sx = u / 0.08, sy = (v - 0.55) / 0.12;
            if (sx * sx + sy * sy < 1) id = 6;      /* spine */
            lab[(size_t)y * W + x] = id;
        }
}

static int write_raw(const char *path, const uint8_t *rgb)
{
    FILE *fp = fopen(path, "wb");
    if (!fp) return -1;
    size_t n = (size_t)W * H;
    uint8_t *plane = malloc(n);
    for (int c = 0; c < 3; c++) {
        for (size_t i = 0; i < n; i++) plane[i] = rgb[3 * i + c];
        fwrite(plane, 1, n, fp);
    }
    free(plane);
    return fclose(fp);
}

static int run_child(char *const argv[], double *secs, double *cpu, long *maxrss_kb)
{
    double t0 = vp_time_now();
    pid_t p = fork();
    if (p == 0) {
        execv(argv[0], argv);
        _exit(127);
    }
    int st;
    struct rusage ru;
    if (wait4(p, &st, 0, &ru) < 0) return -1;
    *secs = vp_time_now() - t0;
    *cpu = ru.ru_utime.tv_sec + ru.ru_utime.tv_usec * 1e-6 + ru.ru_stime.tv_sec + ru.ru_stime.tv_usec * 1e-6;
    *maxrss_kb = ru.ru_maxrss;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

int main(int argc, char **argv)
{
    if (argc < 5) {
        fprintf(stderr, "usage: bench_segment VOXPHANTOM WORKDIR N1 N2\n");
        return 2;
    }
    const char *bin = argv[1], *dir = argv[2];
    vp_labels v;
    vp_labels_init(&v);
    vp_grid g = {W, H, 1, {0.33, 0.33, 0.33}, {0, 0, 0}};
    if (vp_labels_alloc(&v, &g, 0) || vp_tissue_table_read_shipped("tissues_table51.tsv", &v.tissues)) {
        fprintf(stderr, "bench_segment: %s\n", vp_error_message());
        return 1;
    }
    char path[8400], tsv[4096];
    snprintf(tsv, sizeof tsv, "%s/tissues.tsv", dir);
    vp_tissue_table_write_tsv(tsv, &v.tissues);
    vp_cryosim_opts o;
    vp_cryosim_defaults(&o);
    uint8_t *rgb = malloc((size_t)W * H * 3);
    uint16_t *truth = malloc((size_t)W * H * 2);
    for (int f = 0; f < DISTINCT; f++) {
        section(f, v.labels);
        o.seed = (uint64_t)f + 1;
        vp_cryosim_slice(&v, 0, &o, rgb, truth);
        snprintf(path, sizeof path, "%s/frame%02d.raw", dir, f);
        if (write_raw(path, rgb)) return 1;
        if (f == 0) {
            snprintf(path, sizeof path, "%s/train.png", dir);
            vp_image_write_rgb8(path, W, H, rgb);
            snprintf(path, sizeof path, "%s/train_labels.png", dir);
            vp_image_write_grey16(path, W, H, truth);
        }
    }
    printf("bench segment: %d x %d frames, classifier (7 features, 6 tissues) + clean-up + VHP background, "
           "streamed to .vdb, %d thread(s)\n", W, H, (int)sysconf(_SC_NPROCESSORS_ONLN));
    double fps[2];
    long rss[2];
    for (int r = 0; r < 2; r++) {
        int n = atoi(argv[3 + r]);
        char sdir[4096];
        snprintf(sdir, sizeof sdir, "%s/stack%d", dir, n);
        mkdir(sdir, 0777);
        for (int i = 0; i < n; i++) {
            char target[4096];
            snprintf(target, sizeof target, "%s/frame%02d.raw", dir, i % DISTINCT);
            snprintf(path, sizeof path, "%s/avf%04da.raw", sdir, 1001 + i);
            if (symlink(target, path) != 0) return 1;
        }
        char train[8300], out[4200], sp[64];
        snprintf(train, sizeof train, "%s/train.png=%s/train_labels.png", dir, dir);
        snprintf(out, sizeof out, "%s/seg%d.vdb", dir, n);
        snprintf(sp, sizeof sp, "0.33,0.33,1.0");
        char *args[] = {(char *)bin, "segment", "--images", sdir, "--train", train, "--tissues", tsv, "--spacing", sp,
                        "--vhp-background", "--min-area", "50", "-o", out, "-q", NULL};
        double secs, cpu;
        if (run_child(args, &secs, &cpu, &rss[r]) != 0) {
            fprintf(stderr, "bench_segment: segment failed\n");
            return 1;
        }
        fps[r] = n / secs;
        /* CPU seconds per frame do not depend on what else the machine runs; 2 cores / that is the
         * rate two dedicated cores reach when the slices scale across them. */
        printf("  %4d frames: %6.2f s  %6.2f frames/s  CPU %5.3f s/frame (%5.2f frames/s on 2 free cores)  peak RSS %7.1f MB\n",
               n, secs, fps[r], cpu / n, 2 * n / cpu, rss[r] / 1024.0);
    }
    printf("  peak RSS ratio %s/%s frames: %.3f (1 = independent of the stack length); targets: >= 4 frames/s, < 1536 MB\n",
           argv[4], argv[3], (double)rss[1] / rss[0]);
    free(rgb), free(truth);
    vp_labels_free(&v);
    return 0;
}
