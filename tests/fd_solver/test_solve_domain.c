/* The solve domain cropped in place in the volume's own arrays (vp_domain_build_taking) holds
 * the same cells as the cropped copy (vp_domain_build): labels, regions (the volume's region ids
 * beyond the body are cleared, as the copy leaves them air), grid, offset; where the margin
 * reaches beyond the volume it falls back to the copy and leaves the volume's arrays. */
#include <stdlib.h>
#include <string.h>

#include "vp_electrode.h"
#include "vp_test.h"

/* A volume of n cells with a body in [lo, hi] (labels 1..3 by position) and region ids in every
 * cell, inside the body and out. */
static void make(vp_labels *v, const int n[3], const int lo[3], const int hi[3])
{
    vp_labels_init(v);
    vp_grid g = {.nx = n[0], .ny = n[1], .nz = n[2], .spacing_mm = {1, 1, 1}, .origin_mm = {-5, 2, 7}};
    VP_CHECK_OK(vp_labels_alloc(v, &g, 1));
    for (int k = 0; k < n[2]; k++)
        for (int j = 0; j < n[1]; j++)
            for (int i = 0; i < n[0]; i++) {
                size_t c = vp_grid_index(&g, i, j, k);
                int in = i >= lo[0] && i <= hi[0] && j >= lo[1] && j <= hi[1] && k >= lo[2] && k <= hi[2];
                v->labels[c] = in ? (uint16_t)(1 + (i * 7 + j * 3 + k) % 3) : 0;
                v->regions[c] = (uint16_t)(1 + (i + 2 * j + 5 * k) % 9);
            }
}

static int same(const vp_domain *a, const vp_domain *b)
{
    if (memcmp(&a->grid, &b->grid, sizeof a->grid) || memcmp(a->off, b->off, sizeof a->off)) return 0;
    size_t n = vp_grid_count(&a->grid);
    for (size_t c = 0; c < n; c++)
        if (a->labels[c] != b->labels[c] || a->regions[c] != b->regions[c] || a->owner[c] || b->owner[c]) return 0;
    return 1;
}

int main(void)
{
    /* the body and its margin of 3 inside the volume, off centre (each axis its own offset) */
    const int n[3] = {23, 17, 19}, lo[3] = {4, 5, 3}, hi[3] = {15, 10, 14};
    vp_labels v, w;
    make(&v, n, lo, hi);
    make(&w, n, lo, hi);
    vp_domain a, b;
    VP_CHECK_OK(vp_domain_build(&v, 3, 4, &a));
    VP_CHECK_OK(vp_domain_build_taking(&w, 3, 4, &b));
    VP_CHECK(a.grid.nx == 18 && a.grid.ny == 12 && a.grid.nz == 18 && a.off[0] == 1 && a.off[1] == 2 && a.off[2] == 0);
    VP_CHECK(w.labels == NULL && w.regions == NULL && v.labels != NULL);
    VP_CHECK(same(&a, &b));
    /* a region id beyond the body is air in both */
    VP_CHECK(b.regions[vp_grid_index(&b.grid, 0, 0, 0)] == 0 && b.labels[vp_grid_index(&b.grid, 3, 3, 3)] != 0);
    vp_domain_free(&a), vp_domain_free(&b);
    vp_labels_free(&v), vp_labels_free(&w);

    /* a margin beyond the volume (the body 2 cells from its lower x side): the copy, the
     * volume's arrays left to their owner */
    const int lo2[3] = {2, 5, 3};
    make(&v, n, lo2, hi);
    make(&w, n, lo2, hi);
    VP_CHECK_OK(vp_domain_build(&v, 3, 4, &a));
    VP_CHECK_OK(vp_domain_build_taking(&w, 3, 4, &b));
    VP_CHECK(a.off[0] == -1);
    VP_CHECK(w.labels != NULL && w.regions != NULL);
    VP_CHECK(same(&a, &b));
    vp_domain_free(&a), vp_domain_free(&b);
    vp_labels_free(&v), vp_labels_free(&w);
    VP_TEST_END();
}
