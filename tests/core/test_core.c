/* Core types: grid index <-> world, tissue table lookups, labels copy and id checks, atomic
 * output leaving nothing behind on abort, zeroed large blocks. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "vp_atomic.h"
#include "vp_grid.h"
#include "vp_labels.h"
#include "vp_memory.h"
#include "vp_test.h"

int main(void)
{
    vp_grid g = {4, 5, 6, {0.5, 1.0, 2.0}, {-10.0, 20.0, 3.0}};
    double w[3], ijk[3];
    vp_grid_to_world(&g, 1, 2, 3, w);
    VP_CHECK_NEAR(w[0], -9.5, 1e-12);
    VP_CHECK_NEAR(w[1], 22.0, 1e-12);
    VP_CHECK_NEAR(w[2], 9.0, 1e-12);
    vp_grid_to_index(&g, w, ijk);
    VP_CHECK_NEAR(ijk[0], 1, 1e-12);
    VP_CHECK_NEAR(ijk[2], 3, 1e-12);
    VP_CHECK(vp_grid_index(&g, 1, 2, 3) == 1 + 4 * (2 + 5 * 3));
    int n[3];
    double far[3] = {100, 0, 0};
    VP_CHECK(!vp_grid_nearest(&g, far, n));
    VP_CHECK(vp_grid_nearest(&g, w, n) && n[0] == 1 && n[1] == 2 && n[2] == 3);

    vp_labels v;
    vp_labels_init(&v);
    VP_CHECK_OK(vp_labels_alloc(&v, &g, 1));
    vp_tissue skin = {.id = 5, .name = "skin", .sigma = 0.0002};
    VP_CHECK_OK(vp_tissue_table_add(&v.tissues, &skin));
    VP_CHECK(vp_tissue_table_add(&v.tissues, &skin) != VP_OK); /* duplicate id */
    VP_CHECK(vp_tissue_table_find_name(&v.tissues, "SKIN") != NULL);
    v.labels[7] = 5;
    VP_CHECK_OK(vp_labels_check_ids(&v, "test"));
    v.labels[8] = 9;
    VP_CHECK(vp_labels_check_ids(&v, "test.nii") == VP_ERR_FORMAT);
    VP_CHECK(strstr(vp_error_message(), "test.nii") && strstr(vp_error_message(), "label 9"));
    double lm[3] = {1, 2, 3};
    VP_CHECK_OK(vp_labels_set_landmark(&v, "nasion", lm));
    vp_labels c;
    VP_CHECK_OK(vp_labels_copy(&c, &v));
    VP_CHECK(c.labels[8] == 9 && c.n_landmarks == 1 && c.tissues.n == 1);
    VP_CHECK(vp_labels_find_landmark(&c, "nasion")->xyz_mm[2] == 3);
    vp_labels_free(&c);
    vp_labels_free(&v);

    vp_grid huge = {100000, 100000, 1000, {1, 1, 1}, {0, 0, 0}};
    VP_CHECK(vp_labels_alloc(&v, &huge, 0) == VP_ERR_MEM);

    vp_atomic a;
    VP_CHECK_OK(vp_atomic_fopen(&a, "atomic_test.txt"));
    fputs("partial", a.fp);
    vp_atomic_abort(&a);
    VP_CHECK(access("atomic_test.txt", F_OK) != 0);
    VP_CHECK_OK(vp_atomic_fopen(&a, "atomic_test.txt"));
    fputs("whole", a.fp);
    VP_CHECK_OK(vp_atomic_commit(&a));
    VP_CHECK(access("atomic_test.txt", F_OK) == 0);
    unlink("atomic_test.txt");

    /* vp_calloc_huge's blocks are zero, also the large ones the threads clear, in memory the heap
     * had handed out and got back dirty (after vp_tune_allocator nothing goes back to the system) */
    vp_tune_allocator();
    for (int big = 0; big < 2; big++) {
        const size_t n = big ? (size_t)40 << 20 : (size_t)1 << 20;
        unsigned char *dirty = malloc(n + 4096);
        VP_CHECK(dirty != NULL);
        if (dirty) memset(dirty, 0xA5, n + 4096);
        free(dirty);
        unsigned char *z = vp_calloc_huge(n / 8, 8);
        VP_CHECK(z != NULL);
        size_t nonzero = 0;
        for (size_t i = 0; z && i < n; i++) nonzero += z[i] != 0;
        VP_CHECK(nonzero == 0);
        free(z);
    }
    VP_CHECK(vp_calloc_huge(SIZE_MAX / 2, 4) == NULL); /* n * size overflows */
    VP_TEST_END();
}
