/* Benchmark of the surface chain: every tissue of the head phantom (1 mm by default) through the
 * multi-material chain (label-level healing, extraction of every interface once, HC smoothing x2,
 * decimation to 5000 triangles per tissue, per-tissue surfaces and checks), then the crossings
 * between all surfaces; then the self-intersection check of a sphere surface of about 1 M
 * triangles. Prints stage wall times, the total against the 30 s target and the check against 5 s. */
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>

#include "vp_log.h"
#include "vp_openmp.h"
#include "vp_memory.h"
#include "vp_phantom.h"
#include "vp_surface.h"

/* core/vp_openmp.h: idle OpenMP threads sleep on a shared machine, unless the user says otherwise */
VP_OPENMP_PASSIVE_DEFAULT

int main(int argc, char **argv)
{
    double res = argc > 1 ? atof(argv[1]) : 1.0;
    vp_labels L;
    double t0 = vp_time_now();
    if (vp_phantom_head(res, &L)) {
        fprintf(stderr, "bench_surface: %s\n", vp_error_message());
        return 1;
    }
    printf("head phantom %d x %d x %d at %g mm built in %.1f s; %d threads\n", L.grid.nx, L.grid.ny, L.grid.nz, res,
           vp_time_now() - t0, omp_get_max_threads());
    int n = L.tissues.n;
    vp_surface_info *info = calloc((size_t)n, sizeof *info);
    vp_mesh *ms = calloc((size_t)n, sizeof *ms);
    uint16_t *sel = calloc((size_t)n, sizeof *sel);
    for (int i = 0; i < n; i++) sel[i] = L.tissues.rows[i].id;
    vp_surface_opts o = vp_surface_defaults();
    o.smooth_iters = 2, o.target_triangles = 5000;
    vp_tune_allocator(); /* as the command does before the chain (cli/cmd_surface.c) */
    double t1 = vp_time_now();
    int failed = vp_surfaces_make(L.labels, &L.grid, sel, n, &o, ms, info) != VP_OK;
    double t_all = vp_time_now() - t1;
    if (failed) fprintf(stderr, "bench_surface: %s\n", vp_error_message());
    long defects = 0, extracted = 0, final = 0;
    printf("%-14s %10s %9s %7s %7s %8s\n", "tissue", "extracted", "final", "q_min0", "q_min", "defects");
    for (int i = 0; !failed && i < n; i++) {
        if (!ms[i].nt) continue;
        defects += (long)vp_mesh_report_defects(&info[i].report);
        extracted += info[i].nt_extracted, final += ms[i].nt;
        printf("%-14s %10d %9d %7.3f %7.3f %8lld\n", L.tissues.rows[i].name, info[i].nt_extracted, ms[i].nt,
               info[i].q_min_extracted, info[i].q_min_final, (long long)vp_mesh_report_defects(&info[i].report));
    }
    const vp_surface_info *I = &info[0];
    double t_check = t_all - I->seconds_heal - I->seconds_extract - I->seconds_smooth - I->seconds_decimate;
    printf("stages (wall): label healing %.1f s, extraction %.1f s, flat stage + HC smooth %.1f s, decimation %.1f s, "
           "surfaces + checks %.1f s\n",
           I->seconds_heal, I->seconds_extract, I->seconds_smooth, I->seconds_decimate, t_check);
    printf("all tissues: %ld -> %ld triangles (per-tissue sums), %ld defects, wall %.1f s (target 30 s: ratio %.2f)%s\n",
           extracted, final, defects, t_all, t_all / 30.0, failed ? " (failed)" : "");
    const vp_mesh **mp = calloc((size_t)n, sizeof *mp);
    int64_t *cross = calloc((size_t)n * (size_t)n, sizeof *cross), crossings = 0;
    double t5 = vp_time_now();
    for (int i = 0; i < n; i++) mp[i] = &ms[i];
    if (!failed && vp_mesh_crossings(mp, n, cross)) failed = 1;
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++) crossings += cross[i * n + j];
    printf("crossings between the %d tissue surfaces: %lld face pairs (%.1f s)\n", n, (long long)crossings,
           vp_time_now() - t5);
    free(mp), free(cross), free(sel);
    for (int i = 0; i < n; i++) vp_mesh_free(&ms[i]);
    free(ms), free(info);
    vp_labels_free(&L);

    /* about 1 M triangles: sphere of radius 94 mm at 1 mm */
    double radius = 94, sigma = 1;
    vp_labels S;
    if (vp_phantom_sphere(&radius, &sigma, NULL, 1, 1.0, &S)) return 1;
    vp_mesh sm;
    if (vp_surface_extract(S.labels, &S.grid, 1, &sm)) return 1;
    vp_labels_free(&S);
    int64_t pairs = -1;
    double t2 = vp_time_now();
    vp_mesh_self_intersections(&sm, &pairs);
    double t_x = vp_time_now() - t2;
    printf("self-intersection check: %d triangles, %lld crossing pairs, %.2f s (target 5 s: ratio %.2f)\n", sm.nt,
           (long long)pairs, t_x, t_x / 5.0);
    vp_mesh_free(&sm);
    return failed || defects || crossings ? 1 : 0;
}
