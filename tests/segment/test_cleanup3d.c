/* 3D clean-up: components under the voxel limit vanish and are filled by their surroundings, a
 * keep-largest tissue keeps only its largest component, everything else is untouched. */
#include "vp_cleanup3d.h"
#include "vp_test.h"

#define N 32

static long ball(vp_labels *v, int cx, int cy, int cz, double r, uint16_t id)
{
    long n = 0;
    for (int k = 0; k < N; k++)
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++)
                if ((i - cx) * (i - cx) + (j - cy) * (j - cy) + (k - cz) * (k - cz) <= r * r)
                    v->labels[vp_grid_index(&v->grid, i, j, k)] = id, n++;
    return n;
}

static long count(const vp_labels *v, uint16_t id)
{
    long n = 0;
    for (size_t i = 0; i < vp_grid_count(&v->grid); i++) n += v->labels[i] == id;
    return n;
}

int main(void)
{
    vp_labels v;
    vp_labels_init(&v);
    vp_grid g = {N, N, N, {1, 1, 1}, {0, 0, 0}};
    VP_CHECK_OK(vp_labels_alloc(&v, &g, 0));
    long big = ball(&v, 16, 16, 16, 8, 5);
    ball(&v, 4, 4, 4, 2, 5);                                 /* 33 voxels: too small */
    v.labels[vp_grid_index(&g, 16, 16, 16)] = 7;             /* a speck inside the big ball */
    long b9 = ball(&v, 26, 26, 26, 4, 9);
    long s9 = ball(&v, 26, 4, 26, 3, 9);                     /* second, smaller component of 9 */
    VP_CHECK(s9 >= 50);                                      /* not removed by size alone */
    uint16_t keep[] = {9};
    VP_CHECK_OK(vp_seg_cleanup3d(&v, 50, keep, 1));
    VP_CHECK(count(&v, 7) == 0);
    VP_CHECK(v.labels[vp_grid_index(&g, 16, 16, 16)] == 5);
    VP_CHECK_NEAR(count(&v, 5), big, 0);
    VP_CHECK(v.labels[vp_grid_index(&g, 4, 4, 4)] == 0);
    VP_CHECK_NEAR(count(&v, 9), b9, 0);
    VP_CHECK(v.labels[vp_grid_index(&g, 26, 4, 26)] == 0);
    VP_CHECK(count(&v, VP_SEG_UNSET) == 0);
    vp_labels_free(&v);
    VP_TEST_END();
}
