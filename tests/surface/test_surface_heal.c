/* vp_mesh_heal: a clean sphere surface damaged with holes, flipped faces, duplicated nodes (a
 * triangle soup), a non-manifold fin and a duplicate face comes back passing the check, with
 * the enclosed volume nearly unchanged. */
#include <stdlib.h>
#include <string.h>

#include "vp_phantom.h"
#include "vp_surface.h"
#include "vp_test.h"

static int64_t defects(const vp_mesh *m, vp_mesh_report *r)
{
    VP_CHECK_OK(vp_mesh_check(m, r));
    return vp_mesh_report_defects(r);
}

int main(void)
{
    double radii[2] = {30, 36}, sigma[2] = {0.3, 0.4};
    vp_labels L;
    VP_CHECK_OK(vp_phantom_sphere(radii, sigma, NULL, 2, 2.0, &L));
    vp_mesh clean;
    VP_CHECK_OK(vp_surface_extract(L.labels, &L.grid, 2, &clean)); /* a shell: two nested components */
    vp_mesh_report r;
    VP_CHECK(defects(&clean, &r) == 0);
    double vol0 = vp_mesh_volume(&clean);

    /* damage: soup (every face its own three nodes), flip every 7th face, delete faces 100..102
     * and 5000 (holes), add a fin on the edge of face 200 and a duplicate of face 300 */
    vp_mesh d;
    int32_t nt = clean.nt;
    VP_CHECK_OK(vp_mesh_alloc(&d, 3 * nt + 1, nt + 2, 0));
    int32_t w = 0;
    for (int32_t f = 0; f < nt; f++) {
        if ((f >= 100 && f <= 102) || f == 5000) continue;
        for (int k = 0; k < 3; k++) {
            memcpy(d.P + 3 * (size_t)(3 * w + k), clean.P + 3 * (size_t)clean.t[3 * f + k], sizeof(double) * 3);
            d.t[3 * w + k] = 3 * w + k;
        }
        if (f % 7 == 0) {
            int32_t x = d.t[3 * w + 1];
            d.t[3 * w + 1] = d.t[3 * w + 2], d.t[3 * w + 2] = x;
        }
        w++;
    }
    int32_t np = 3 * w;
    /* fin: the edge (a, b) of face 200 plus a new node off the surface */
    const int32_t *t200 = clean.t + 600;
    memcpy(d.P + 3 * (size_t)np, clean.P + 3 * (size_t)t200[0], sizeof(double) * 3);
    d.P[3 * (size_t)np + 0] += 3.0, d.P[3 * (size_t)np + 2] += 2.0;
    int32_t a = -1, b = -1;
    for (int32_t v = 0; v < np; v++) {
        if (!memcmp(d.P + 3 * (size_t)v, clean.P + 3 * (size_t)t200[0], 24)) a = v;
        if (!memcmp(d.P + 3 * (size_t)v, clean.P + 3 * (size_t)t200[1], 24)) b = v;
    }
    d.t[3 * w] = a, d.t[3 * w + 1] = b, d.t[3 * w + 2] = np;
    w++;
    memcpy(d.t + 3 * (size_t)w, d.t + 3 * 290, sizeof(int32_t) * 3); /* duplicate face */
    w++;
    d.np = np + 1, d.nt = w;
    VP_CHECK(defects(&d, &r) > 0);
    VP_CHECK(r.boundary_edges > 0 && r.duplicate_faces == 1);

    vp_heal_report hr;
    VP_CHECK_OK(vp_mesh_heal(&d, NULL, &hr));
    int64_t n = defects(&d, &r);
    if (n)
        fprintf(stderr, "after heal: boundary %lld nme %lld nmv %lld dup %lld deg %lld inc %lld self %lld inward %d\n",
                (long long)r.boundary_edges, (long long)r.nonmanifold_edges, (long long)r.nonmanifold_vertices,
                (long long)r.duplicate_faces, (long long)r.degenerate_faces, (long long)r.inconsistent_edges,
                (long long)r.self_intersections, r.inward_components);
    VP_CHECK(n == 0);
    VP_CHECK(hr.merged_nodes > 0 && hr.holes_filled >= 2 && hr.flipped_faces > 0 && hr.dropped_duplicate >= 1 &&
             hr.dropped_components_faces >= 1);
    VP_CHECK(r.components == 2);
    VP_CHECK_REL(vp_mesh_volume(&d), vol0, 0.01);
    /* everything inverted: heal turns it outward again */
    for (int32_t f = 0; f < d.nt; f++) {
        int32_t x = d.t[3 * f + 1];
        d.t[3 * f + 1] = d.t[3 * f + 2], d.t[3 * f + 2] = x;
    }
    VP_CHECK(vp_mesh_volume(&d) < 0);
    VP_CHECK_OK(vp_mesh_heal(&d, NULL, NULL));
    VP_CHECK(defects(&d, &r) == 0);
    /* an open sheet of two triangles: healing drops it whole (a piece under 4 triangles), an error
     * that says so rather than an empty mesh */
    d.nt = 2, d.np = 4;
    const double sheet[12] = {0, 0, 0, 10, 0, 0, 0, 10, 0, 10, 10, 0};
    const int32_t tri[6] = {0, 1, 2, 1, 3, 2};
    memcpy(d.P, sheet, sizeof sheet), memcpy(d.t, tri, sizeof tri);
    VP_CHECK(vp_mesh_heal(&d, NULL, NULL) == VP_ERR_ARG);
    VP_CHECK(strstr(vp_error_message(), "removed all 2 triangles") && strstr(vp_error_message(), "no closed part"));
    vp_mesh_free(&d), vp_mesh_free(&clean), vp_labels_free(&L);
    VP_TEST_END();
}
