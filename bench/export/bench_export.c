/* Benchmark of the FDTD exports: the head phantom built at 1 mm, resampled to 2 mm (majority
 * vote) and written in every export format at 900 MHz, seconds each, against the peer of writing
 * the same label volume as a plain uint16 raw file (the I/O floor) in the same run. */
#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>

#include "vp_export.h"
#include "vp_log.h"
#include "vp_phantom.h"
#include "vp_resample.h"

static long long file_size(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 ? (long long)st.st_size : -1;
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : ".";
    double res_src = argc > 2 ? atof(argv[2]) : 1.0, res = argc > 3 ? atof(argv[3]) : 2.0;
    vp_log_set_level(VP_LOG_WARN);
    vp_labels head, v;
    double t0 = vp_time_now();
    if (vp_phantom_head(res_src, &head)) goto fail;
    double t_gen = vp_time_now() - t0;
    t0 = vp_time_now();
    if (vp_labels_resample(&head, res, &v)) goto fail;
    double t_res = vp_time_now() - t0;
    printf("head phantom: %d x %d x %d at %g mm (%.2f s), resampled to %d x %d x %d at %g mm in %.2f s, %d tissues\n",
           head.grid.nx, head.grid.ny, head.grid.nz, res_src, t_gen, v.grid.nx, v.grid.ny, v.grid.nz, res, t_res,
           v.tissues.n);

    char path[4096];
    snprintf(path, sizeof path, "%s/peer_labels.raw", dir);
    t0 = vp_time_now();
    FILE *fp = fopen(path, "wb");
    size_t n = vp_grid_count(&v.grid);
    if (!fp || fwrite(v.labels, 2, n, fp) != n || fclose(fp)) {
        fprintf(stderr, "bench_export: cannot write %s\n", path);
        return 1;
    }
    double t_peer = vp_time_now() - t0;
    printf("%-16s %8s %10s %12s\n", "format", "seconds", "x_peer", "main_MB");
    printf("%-16s %8.3f %10s %12.2f\n", "peer_raw_uint16", t_peer, "1", file_size(path) / 1e6);

    static const struct {
        vp_export_format f;
        int boxes;
        const char *label, *ext;
    } runs[] = {{VP_EXPORT_OPENEMS, 0, "openems", ".h5"}, {VP_EXPORT_OPENEMS, 1, "openems_boxes", ".xml"},
                {VP_EXPORT_GPRMAX, 0, "gprmax", ".h5"},   {VP_EXPORT_MEEP, 0, "meep", ".h5"},
                {VP_EXPORT_VPOP, 0, "vpop", ".raw"},      {VP_EXPORT_NICT, 0, "nict", ".raw"},
                {VP_EXPORT_NIFTI, 0, "nifti", ".nii.gz"}, {VP_EXPORT_MHA, 0, "mha", ".mha"},
                {VP_EXPORT_VTI, 0, "vti", ".vti"}};
    for (size_t r = 0; r < sizeof runs / sizeof runs[0]; r++) {
        vp_export_options o = {.freq_hz = 900e6, .openems_boxes = runs[r].boxes};
        char out[4096], main_file[4096];
        snprintf(out, sizeof out, "%s/head_%s", dir, runs[r].label);
        snprintf(main_file, sizeof main_file, "%s%s", out, runs[r].ext);
        t0 = vp_time_now();
        if (vp_export_write(&v, runs[r].f, &o, out)) goto fail;
        double t = vp_time_now() - t0;
        printf("%-16s %8.3f %10.1f %12.2f\n", runs[r].label, t, t / (t_peer > 1e-6 ? t_peer : 1e-6),
               file_size(main_file) / 1e6);
    }
    vp_labels_free(&v);
    vp_labels_free(&head);
    return 0;
fail:
    fprintf(stderr, "bench_export: %s\n", vp_error_message());
    return 1;
}
