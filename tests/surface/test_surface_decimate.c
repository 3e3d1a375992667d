/* Decimation and smoothing of the 1 mm head phantom: the skull decimated to 3000 triangles still
 * passes the check, stays within 2 mm (Hausdorff) of the original and keeps q_min >= 0.2, with
 * and without HC smoothing first. HC smoothing of the white matter shrinks its volume by at most
 * 1% per 2 iterations, plain Laplacian by more. */
#include <math.h>

#include "vp_phantom.h"
#include "vp_surface.h"
#include "vp_test.h"

int main(void)
{
    vp_labels L;
    VP_CHECK_OK(vp_phantom_head(1.0, &L));
    vp_mesh skull, orig;
    VP_CHECK_OK(vp_surface_extract(L.labels, &L.grid, 4, &skull)); /* id 4 = skull (data/tissues_table51.tsv) */
    vp_mesh wm;
    VP_CHECK_OK(vp_surface_extract(L.labels, &L.grid, 11, &wm)); /* white matter: a solid, not a shell */
    vp_labels_free(&L);
    VP_CHECK(skull.nt > 3000);
    VP_CHECK_OK(vp_mesh_copy(&orig, &skull));

    vp_mesh hc, lap;
    VP_CHECK_OK(vp_mesh_copy(&hc, &wm));
    VP_CHECK_OK(vp_mesh_copy(&lap, &wm));
    double v0 = vp_mesh_volume(&wm);
    VP_CHECK_OK(vp_mesh_smooth(&hc, VP_SMOOTH_HC, 2, NAN, NAN));
    VP_CHECK_OK(vp_mesh_smooth(&lap, VP_SMOOTH_LAPLACE, 2, NAN, NAN));
    double vh = vp_mesh_volume(&hc), vl = vp_mesh_volume(&lap);
    fprintf(stderr, "volume %.0f mm^3: HC x2 %.0f (%.2f%%), Laplace x2 %.0f (%.2f%%)\n", v0, vh, 100 * (vh - v0) / v0, vl,
            100 * (vl - v0) / v0);
    VP_CHECK(fabs(vh - v0) <= 0.01 * v0);
    VP_CHECK(fabs(vl - v0) > fabs(vh - v0));
    vp_mesh_free(&lap), vp_mesh_free(&hc), vp_mesh_free(&wm);

    VP_CHECK_OK(vp_mesh_copy(&hc, &skull));
    VP_CHECK_OK(vp_mesh_smooth(&hc, VP_SMOOTH_HC, 2, NAN, NAN));
    vp_decimate_report dr;
    double hd;
    VP_CHECK_OK(vp_mesh_decimate(&skull, 3000, &dr)); /* raw */
    VP_CHECK_OK(vp_mesh_hausdorff(&skull, &orig, &hd));
    fprintf(stderr, "raw skull %d -> %d triangles, Hausdorff %.3f mm\n", dr.nt_before, dr.nt_after, hd);
    VP_CHECK(hd <= 2.0);
    vp_mesh_report r;
    VP_CHECK_OK(vp_mesh_check(&skull, &r));
    VP_CHECK(vp_mesh_report_defects(&r) == 0);
    VP_CHECK_OK(vp_mesh_decimate(&hc, 3000, &dr)); /* HC-smoothed */
    VP_CHECK(hc.nt <= 3000 + 2 && hc.nt >= 2900);
    VP_CHECK_OK(vp_mesh_check(&hc, &r));
    VP_CHECK(vp_mesh_report_defects(&r) == 0);
    VP_CHECK(dr.q_min_after >= 0.2 - 1e-9);
    VP_CHECK_OK(vp_mesh_hausdorff(&hc, &orig, &hd));
    fprintf(stderr, "HC skull -> %d triangles, q_min %.3f -> %.3f, Hausdorff %.3f mm\n", dr.nt_after, dr.q_min_before,
            dr.q_min_after, hd);
    VP_CHECK(hd <= 2.0);
    vp_mesh_free(&hc), vp_mesh_free(&orig), vp_mesh_free(&skull);
    VP_TEST_END();
}
