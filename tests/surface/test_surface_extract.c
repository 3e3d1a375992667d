/* vp_surface_extract: every tissue surface of the sphere phantom and of random label volumes is
 * a closed, outward, intersection-free 2-manifold; surfaces of touching tissues never cross;
 * enclosed volumes match the voxel counts. */
#include <stdlib.h>
#include <string.h>

#include "vp_phantom.h"
#include "vp_surface.h"
#include "vp_test.h"

static void expect_clean(const vp_mesh *m, const char *what)
{
    vp_mesh_report r;
    VP_CHECK_OK(vp_mesh_check(m, &r));
    if (vp_mesh_report_defects(&r)) {
        fprintf(stderr,
                "%s: %d tris: boundary %lld nonmanifold e %lld v %lld dup %lld degen %lld incons %lld self %lld "
                "inward %d vol %g\n",
                what, r.triangles, (long long)r.boundary_edges, (long long)r.nonmanifold_edges,
                (long long)r.nonmanifold_vertices, (long long)r.duplicate_faces, (long long)r.degenerate_faces,
                (long long)r.inconsistent_edges, (long long)r.self_intersections, r.inward_components,
                r.signed_volume_mm3);
    }
    VP_CHECK(vp_mesh_report_defects(&r) == 0);
}

int main(void)
{
    /* spheres: three tissues, 2 mm */
    double radii[3] = {40, 46, 52}, sigma[3] = {0.3, 0.01, 0.4};
    vp_labels L;
    VP_CHECK_OK(vp_phantom_sphere(radii, sigma, NULL, 3, 2.0, &L));
    vp_mesh ms[3];
    for (int id = 1; id <= 3; id++) {
        VP_CHECK_OK(vp_surface_extract(L.labels, &L.grid, (uint16_t)id, &ms[id - 1]));
        expect_clean(&ms[id - 1], "sphere shell");
        /* enclosed volume close to the voxel volume (the midpoint surface cuts convex corners) */
        size_t n = 0;
        for (size_t x = 0; x < vp_grid_count(&L.grid); x++) n += L.labels[x] == id;
        double vv = n * vp_grid_voxel_mm3(&L.grid);
        VP_CHECK_REL(vp_mesh_volume(&ms[id - 1]), vv, 0.03);
    }
    int64_t x = -1;
    VP_CHECK_OK(vp_mesh_intersections(&ms[0], &ms[1], &x));
    VP_CHECK(x == 0);
    VP_CHECK_OK(vp_mesh_intersections(&ms[1], &ms[2], &x));
    VP_CHECK(x == 0);
    for (int i = 0; i < 3; i++) vp_mesh_free(&ms[i]);
    vp_labels_free(&L);

    /* random 4-tissue noise: the hardest topology (every cube configuration occurs) */
    vp_grid g = {14, 13, 12, {1, 1, 1}, {0, 0, 0}};
    uint16_t *ids = malloc(vp_grid_count(&g) * sizeof(uint16_t));
    srand(7);
    for (size_t i = 0; i < vp_grid_count(&g); i++) ids[i] = (uint16_t)(rand() % 4);
    vp_mesh rm[4];
    for (int id = 0; id < 4; id++) {
        VP_CHECK_OK(vp_surface_extract(ids, &g, (uint16_t)id, &rm[id]));
        expect_clean(&rm[id], "random labels");
    }
    for (int a = 0; a < 4; a++)
        for (int b = a + 1; b < 4; b++) {
            VP_CHECK_OK(vp_mesh_intersections(&rm[a], &rm[b], &x));
            if (x) fprintf(stderr, "tissues %d and %d cross in %lld face pairs\n", a, b, (long long)x);
            VP_CHECK(x == 0);
        }
    for (int i = 0; i < 4; i++) vp_mesh_free(&rm[i]);
    free(ids);
    VP_TEST_END();
}
