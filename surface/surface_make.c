/* The conditioning chain of the tissue surfaces, in the study's order (ch. 3) but on one shared
 * multi-material surface: label-level healing, extraction of every interface once, smoothing and
 * decimation of the shared mesh (so touching tissues keep identical faces and cannot cross), then
 * each selected tissue's closed surface and the final check whose report travels with it. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "vp_log.h"
#include "vp_memory.h"
#include "vp_surface.h"

/* the decimation error bound of the chain, in voxels (vp_decimate_opts.max_error_mm) */
#define SURFACE_MAX_ERROR_VOXELS 0.25
/* the nearest a node fitted onto the level sets comes to either end of its edge, as a fraction of
 * the edge: nearer, the triangles around it become slivers (q_min 0.015 on the 2 mm sphere at 0.1,
 * 0.102 here; docs/surface.md) and a one-voxel shell's two sides come closer together */
#define SURFACE_FIT_TMIN 0.25

vp_surface_opts vp_surface_defaults(void)
{
    vp_surface_opts o = {0, VP_SMOOTH_HC, 0, 0, 1, NULL};
    return o;
}

/* Keeps the faces with a selected tissue on at least one side (sel: 65536 flags). */
static void keep_selected(vp_mmesh *mm, const uint8_t *sel)
{
    int32_t w = 0;
    for (int32_t f = 0; f < mm->m.nt; f++) {
        if (!sel[mm->side[2 * (size_t)f]] && !sel[mm->side[2 * (size_t)f + 1]]) continue;
        memmove(mm->m.t + 3 * (size_t)w, mm->m.t + 3 * (size_t)f, sizeof(int32_t) * 3);
        mm->side[2 * (size_t)w] = mm->side[2 * (size_t)f], mm->side[2 * (size_t)w + 1] = mm->side[2 * (size_t)f + 1];
        w++;
    }
    mm->m.nt = w;
}

/* Faces and worst quality per tissue (on either side). */
static void per_tissue(const vp_mmesh *mm, int32_t *nt, double *qmin)
{
    for (int32_t f = 0; f < mm->m.nt; f++) {
        const int32_t *t = mm->m.t + 3 * (size_t)f;
        double q = vp_tri_quality(mm->m.P + 3 * (size_t)t[0], mm->m.P + 3 * (size_t)t[1], mm->m.P + 3 * (size_t)t[2]);
        for (int k = 0; k < 2; k++) {
            uint16_t id = mm->side[2 * (size_t)f + k];
            nt[id]++;
            if (q < qmin[id]) qmin[id] = q;
        }
    }
}

vp_status vp_surfaces_make(const uint16_t *ids, const vp_grid *g, const uint16_t *sel, int n, const vp_surface_opts *opts,
                           vp_mesh *out, vp_surface_info *info)
{
    vp_surface_opts o = opts ? *opts : vp_surface_defaults();
    for (int i = 0; i < n; i++) vp_mesh_init(&out[i]);
    size_t nv = vp_grid_count(g);
    uint8_t *want = calloc(65536, 1);
    int64_t *nvox = calloc(65536, sizeof(int64_t));
    int32_t *nt = calloc(65536, sizeof(int32_t)), *target = calloc(65536, sizeof(int32_t));
    double *qmin = malloc(sizeof(double) * 65536);
    uint16_t *lab = vp_malloc_huge(sizeof(uint16_t) * nv);
    vp_mmesh mm;
    vp_mmesh_init(&mm);
    vp_status s = want && nvox && nt && target && qmin && lab ? VP_OK : vp_error_set(VP_ERR_MEM, "surface: out of memory");
    if (s) goto done;
    for (int i = 0; i < n; i++) want[sel[i]] = 1;
    for (size_t i = 0; i < nv; i++) nvox[ids[i]]++;
    for (int i = 0; i < 65536; i++) qmin[i] = 1;
    double t0 = vp_time_now();
    memcpy(lab, ids, sizeof(uint16_t) * nv);
    /* sealing first: a diagonal it breaks can leave a corner-attached piece of a tissue on its own,
     * which the pruning then gives to its neighbour */
    int64_t moved = 0, sealed = 0;
    if (o.heal && (s = vp_surface_seal_labels(lab, g, &sealed))) goto done;
    if (sealed) vp_log_info("surface: %lld voxels reassigned to seal edge- and corner-only contacts", (long long)sealed);
    if (o.heal && (s = vp_surface_prune_labels(lab, g, 0.01, &moved))) goto done;
    if (moved) vp_log_info("surface: %lld voxels of components under 1%% of their tissue's largest reassigned", (long long)moved);
    double t1 = vp_time_now();
    vp_log_debug("surface: label healing %.1f s", t1 - t0);
    if ((s = vp_mmesh_extract(lab, g, &mm))) goto done;
    int64_t fitted = 0;
    if (o.geometry && (s = vp_mmesh_fit_geometry(&mm, lab, g, o.geometry, SURFACE_FIT_TMIN, &fitted))) goto done;
    if (o.geometry) vp_log_info("surface: %lld nodes moved onto the level sets", (long long)fitted);
    free(lab), lab = NULL;
    keep_selected(&mm, want);
    per_tissue(&mm, nt, qmin);
    double t2 = vp_time_now();
    vp_log_debug("surface: extraction %.1f s, %d faces", t2 - t1, mm.m.nt);
    int any = 0;
    for (int i = 0; i < n; i++) {
        int32_t x = o.target_triangles > 0                       ? o.target_triangles
                    : o.reduction > 0 && o.reduction < 1 ? (int32_t)(o.reduction * nt[sel[i]])
                                                                  : 0;
        if (x > 0 && x < nt[sel[i]]) target[sel[i]] = x, any = 1;
    }
    /* a selected tissue already at or under the target keeps all its faces: untargeted, its faces
     * would go with every collapse a bulkier neighbour asks for (the 2 mm tongue, 17,288 faces under a
     * 20,000 target, fell to 66 faces and lost 77 % of its volume to the muscle's decimation) */
    for (int i = 0; i < n && any; i++)
        if (!target[sel[i]] && nt[sel[i]] > 0) target[sel[i]] = nt[sel[i]];
    /* Before smoothing, which destroys flatness: the exact flat stage then removes most of the
     * nodes marching tetrahedra put in grid-plane interfaces (76 % of a skull's faces, 12 % after
     * HC), so smoothing and the quadric collapse run on a fraction of the faces. */
    int64_t flat_removed = 0;
    /* Not on nodes fitted onto level sets: few of their faces are coplanar, and the large faces the
     * stage leaves beside the small ones gave HC slivers (the 2 mm head's fat and muscle at
     * hc:2 + 3000: q 0.003 with it, 0.200 and 0.086 without) */
    if (any && !o.geometry && (s = vp_mmesh_flatten(&mm, NULL, &flat_removed))) goto done;
    double t_flat = vp_time_now(); /* the flat stage's end: the bench's "flat stage + HC smooth" is t3 - t2 */
    if (any)
        vp_log_debug("surface: the flat stage removed %lld nodes, %d faces left (%.1f s)", (long long)flat_removed, mm.m.nt,
                     t_flat - t2);
    if (o.smooth_iters > 0 && (s = vp_mmesh_smooth(&mm, o.smooth, o.smooth_iters, NAN, NAN))) goto done;
    double t3 = vp_time_now();
    vp_log_debug("surface: smoothing %.1f s", t3 - t_flat);
    /* each collapse keeps its point within a quarter voxel (rms) of the planes it merges: without a
     * bound a tissue that cannot reach its target goes on giving up faces wherever collapses are
     * still allowed, and at 2 mm the neck's fat-muscle interface became a square prism (fat +34 %,
     * muscle -10 % at 3000 triangles) */
    vp_decimate_opts dopt = vp_decimate_defaults();
    dopt.max_error_mm = SURFACE_MAX_ERROR_VOXELS * fmin(g->spacing_mm[0], fmin(g->spacing_mm[1], g->spacing_mm[2]));
    if (any && (s = vp_mmesh_decimate(&mm, target, 65535, &dopt, NULL))) goto done;
    double t4 = vp_time_now();
    /* the checks below must see what STL files keep (float32): a pair of faces that only touch in
     * double precision can cross after rounding */
    for (size_t i = 0; i < 3 * (size_t)mm.m.np; i++) mm.m.P[i] = (double)(float)mm.m.P[i];
    vp_status *st = calloc((size_t)n, sizeof(vp_status));
    char(*err)[512] = calloc((size_t)n, sizeof *err);
    if (!st || !err) {
        free(st), free(err);
        s = vp_error_set(VP_ERR_MEM, "surface: out of memory");
        goto done;
    }
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < n; i++) {
        vp_surface_info I = {0};
        I.nt_extracted = nt[sel[i]], I.q_min_extracted = qmin[sel[i]];
        I.volume_voxels_mm3 = (double)nvox[sel[i]] * vp_grid_voxel_mm3(g);
        I.seconds_heal = t1 - t0, I.seconds_extract = t2 - t1, I.seconds_smooth = t3 - t2, I.seconds_decimate = t4 - t3;
        st[i] = vp_mmesh_tissue(&mm, sel[i], &out[i]);
        if (!st[i] && out[i].nt) st[i] = vp_mesh_check(&out[i], &I.report);
        I.q_min_final = I.report.q_min;
        if (st[i]) snprintf(err[i], sizeof err[i], "%s", vp_error_message());
        if (info) info[i] = I;
    }
    for (int i = 0; i < n && !s; i++)
        if (st[i]) s = vp_error_set(st[i], "%s", err[i]);
    free(st), free(err);
done:
    vp_mmesh_free(&mm);
    if (s)
        for (int i = 0; i < n; i++) vp_mesh_free(&out[i]);
    free(want), free(nvox), free(nt), free(target), free(qmin), free(lab);
    return s;
}

vp_status vp_surface_make(const uint16_t *ids, const vp_grid *g, uint16_t id, const vp_surface_opts *o, vp_mesh *out,
                          vp_surface_info *info)
{
    return vp_surfaces_make(ids, g, &id, 1, o, out, info);
}
