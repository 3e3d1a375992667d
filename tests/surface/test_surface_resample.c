/* vp_labels_resample: majority vote never blends ids, ties go to priority, refining is nearest,
 * regions and landmarks travel along. */
#include <string.h>

#include "vp_resample.h"
#include "vp_test.h"

static void add_tissue(vp_labels *v, uint16_t id, const char *name, int prio)
{
    vp_tissue t;
    memset(&t, 0, sizeof t);
    t.id = id, t.priority = prio;
    strcpy(t.name, name);
    VP_CHECK_OK(vp_tissue_table_add(&v->tissues, &t));
}

int main(void)
{
    vp_labels in, out;
    vp_labels_init(&in);
    vp_grid g = {6, 4, 2, {1, 1, 1}, {10, 20, 30}};
    VP_CHECK_OK(vp_labels_alloc(&in, &g, 1));
    add_tissue(&in, 1, "skin", 1);
    add_tissue(&in, 5, "skull", 5);
    add_tissue(&in, 9, "brain", 2);
    /* block (0..1,0..1,0..1): 5 voxels of id 1, 3 of id 9 -> 1 (mean would be 4, a blend)
     * block (2..3,...): 4 of id 1, 4 of id 5 -> tie, skull wins by priority
     * block (4..5,...): 4 of id 0, 4 of id 9 -> tie against outside, brain wins */
    for (int k = 0; k < 2; k++)
        for (int j = 0; j < 4; j++)
            for (int i = 0; i < 6; i++) {
                size_t x = vp_grid_index(&g, i, j, k);
                uint16_t id;
                if (i < 2) id = (i + 2 * (j % 2) + 4 * k) < 5 ? 1 : 9;
                else if (i < 4) id = k == 0 ? 1 : 5;
                else id = k == 0 ? 0 : 9;
                in.labels[x] = id;
                in.regions[x] = (uint16_t)(i < 3 ? 7 : 8);
            }
    double lm[3] = {12.5, 21.5, 30.5};
    VP_CHECK_OK(vp_labels_set_landmark(&in, "nasion", lm));
    VP_CHECK_OK(vp_labels_resample(&in, 2.0, &out));
    VP_CHECK(out.grid.nx == 3 && out.grid.ny == 2 && out.grid.nz == 1);
    VP_CHECK_NEAR(out.grid.origin_mm[0], 10.5, 1e-12);
    VP_CHECK_NEAR(out.grid.origin_mm[2], 30.5, 1e-12);
    for (int j = 0; j < 2; j++) {
        VP_CHECK(out.labels[vp_grid_index(&out.grid, 0, j, 0)] == 1);
        VP_CHECK(out.labels[vp_grid_index(&out.grid, 1, j, 0)] == 5);
        VP_CHECK(out.labels[vp_grid_index(&out.grid, 2, j, 0)] == 9);
    }
    /* every output id occurs in the input */
    for (size_t x = 0; x < vp_grid_count(&out.grid); x++) {
        uint16_t id = out.labels[x];
        VP_CHECK(id == 0 || id == 1 || id == 5 || id == 9);
    }
    VP_CHECK(out.regions && out.regions[0] == 7 && out.regions[2] == 8);
    VP_CHECK(out.tissues.n == 3);
    const vp_landmark *l = vp_labels_find_landmark(&out, "nasion");
    VP_CHECK(l && l->xyz_mm[0] == 12.5 && l->xyz_mm[2] == 30.5);

    /* refining 1 mm -> 0.5 mm is nearest: each fine voxel keeps its parent's id */
    vp_labels fine;
    VP_CHECK_OK(vp_labels_resample(&in, 0.5, &fine));
    VP_CHECK(fine.grid.nx == 12 && fine.grid.ny == 8 && fine.grid.nz == 4);
    int bad = 0;
    for (int k = 0; k < 4; k++)
        for (int j = 0; j < 8; j++)
            for (int i = 0; i < 12; i++)
                bad += fine.labels[vp_grid_index(&fine.grid, i, j, k)] != in.labels[vp_grid_index(&g, i / 2, j / 2, k / 2)];
    VP_CHECK(bad == 0);
    vp_labels none; /* a failed call leaves its output empty; keep `out` for the checks above */
    vp_labels_init(&none);
    VP_CHECK(vp_labels_resample(&in, -1, &none) != VP_OK);
    vp_labels_free(&fine);
    vp_labels_free(&out);
    vp_labels_free(&in);
    VP_TEST_END();
}
