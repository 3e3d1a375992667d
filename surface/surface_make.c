/* The conditioning chain of one tissue surface, in the study's order (ch. 3): extraction,
 * healing, smoothing (HC), decimation, and the final check whose report travels with it. */
#include <math.h>

#include "vp_log.h"
#include "vp_surface.h"

vp_surface_opts vp_surface_defaults(void)
{
    vp_surface_opts o = {0, VP_SMOOTH_HC, 0, 0, 1};
    return o;
}

static double min_q(const vp_mesh *m)
{
    double q = 1;
    for (int32_t f = 0; f < m->nt; f++) {
        const int32_t *t = m->t + 3 * (size_t)f;
        double x = vp_tri_quality(m->P + 3 * (size_t)t[0], m->P + 3 * (size_t)t[1], m->P + 3 * (size_t)t[2]);
        q = x < q ? x : q;
    }
    return q;
}

vp_status vp_surface_make(const uint16_t *ids, const vp_grid *g, uint16_t id, const vp_surface_opts *opts, vp_mesh *out,
                          vp_surface_info *info)
{
    vp_surface_opts o = opts ? *opts : vp_surface_defaults();
    vp_surface_info I = {0};
    size_t nvox = 0, n = vp_grid_count(g);
    for (size_t i = 0; i < n; i++) nvox += ids[i] == id;
    I.volume_voxels_mm3 = (double)nvox * vp_grid_voxel_mm3(g);
    double t0 = vp_time_now();
    vp_status s = vp_surface_extract(ids, g, id, out);
    double t1 = vp_time_now();
    I.seconds_extract = t1 - t0;
    if (s || out->nt == 0) {
        if (info) *info = I;
        return s;
    }
    I.nt_extracted = out->nt;
    I.q_min_extracted = min_q(out);
    if (o.heal) s = vp_mesh_heal(out, NULL, NULL);
    double t2 = vp_time_now();
    I.seconds_heal = t2 - t1;
    if (!s && o.smooth_iters > 0) s = vp_mesh_smooth(out, o.smooth, o.smooth_iters, NAN, NAN);
    double t3 = vp_time_now();
    I.seconds_smooth = t3 - t2;
    int32_t target = o.target_triangles > 0 ? o.target_triangles
                     : o.reduction > 0 && o.reduction < 1 ? (int32_t)(o.reduction * out->nt)
                                                           : 0;
    if (!s && target > 0) s = vp_mesh_decimate(out, target, NULL);
    double t4 = vp_time_now();
    I.seconds_decimate = t4 - t3;
    if (!s) s = vp_mesh_check(out, &I.report);
    I.q_min_final = I.report.q_min;
    if (s) vp_mesh_free(out);
    if (info) *info = I;
    return s;
}
