/* A small test label volume shared by the io tests: anisotropic spacing, a non-zero origin,
 * an ellipsoid of nested tissues, a regions layer, two landmarks and provenance, so that every
 * part of the format scheme is exercised. Built here with the core API only. */
#ifndef IO_TEST_VOLUME_H
#define IO_TEST_VOLUME_H

#include <math.h>
#include <string.h>

#include "vp_labels.h"
#include "vp_test.h"

static const vp_tissue io_test_tissues[4] = {
    {1, "skin", {255, 200, 170}, 0.465, "SkinWet", 1},
    {2, "skull bone", {230, 220, 190}, 0.01, "BoneCortical", 2},
    {3, "grey matter", {160, 160, 160}, 0.276, "BrainGreyMatter", 3},
    {7, "CSF", {85, 170, 255}, 1.65, "CerebroSpinalFluid", 4},
};

static inline void io_test_volume(vp_labels *v, int nx, int ny, int nz)
{
    vp_grid g = {nx, ny, nz, {1.25, 0.8, 2.0}, {-31.3, 17.125, -40.0625}};
    vp_labels_init(v);
    VP_CHECK_OK(vp_labels_alloc(v, &g, 1));
    for (int i = 0; i < 4; i++) VP_CHECK_OK(vp_tissue_table_add(&v->tissues, &io_test_tissues[i]));
    vp_tissue r1 = {1, "frontal lobe", {200, 50, 50}, 0, "", 0}, r2 = {2, "motor cortex", {50, 200, 50}, 0, "", 0};
    VP_CHECK_OK(vp_tissue_table_add(&v->regions_table, &r1));
    VP_CHECK_OK(vp_tissue_table_add(&v->regions_table, &r2));
    for (int k = 0; k < nz; k++)
        for (int j = 0; j < ny; j++)
            for (int i = 0; i < nx; i++) {
                double x = (i - 0.5 * nx) / (0.45 * nx), y = (j - 0.5 * ny) / (0.45 * ny),
                       z = (k - 0.5 * nz) / (0.45 * nz), r = sqrt(x * x + y * y + z * z);
                size_t q = vp_grid_index(&g, i, j, k);
                v->labels[q] = r < 0.4 ? 3 : r < 0.6 ? 7 : r < 0.8 ? 2 : r < 1 ? 1 : 0;
                if (r < 0.4) v->regions[q] = x > 0 ? 1 : 2;
            }
    double nasion[3] = {0.5, 31.25, -3.125}, vertex[3] = {-1.0 / 3.0, 2.0, 44.4};
    VP_CHECK_OK(vp_labels_set_landmark(v, "nasion", nasion));
    VP_CHECK_OK(vp_labels_set_landmark(v, "vertex", vertex));
    VP_CHECK_OK(vp_labels_set_provenance(v, "io test volume: nested ellipsoids"));
}

/* Everything equal: labels and regions bit-exact, geometry to 1e-6 mm, tables and landmarks. */
static inline void io_test_same(const vp_labels *a, const vp_labels *b, int with_regions)
{
    VP_CHECK(a->grid.nx == b->grid.nx && a->grid.ny == b->grid.ny && a->grid.nz == b->grid.nz);
    for (int d = 0; d < 3; d++) {
        VP_CHECK_NEAR(b->grid.spacing_mm[d], a->grid.spacing_mm[d], 1e-6);
        VP_CHECK_NEAR(b->grid.origin_mm[d], a->grid.origin_mm[d], 1e-6);
    }
    size_t n = vp_grid_count(&a->grid);
    if (a->grid.nx != b->grid.nx || a->grid.ny != b->grid.ny || a->grid.nz != b->grid.nz) return;
    VP_CHECK(b->labels && memcmp(a->labels, b->labels, n * sizeof(uint16_t)) == 0);
    if (with_regions) VP_CHECK(b->regions && memcmp(a->regions, b->regions, n * sizeof(uint16_t)) == 0);
    VP_CHECK(a->tissues.n == b->tissues.n);
    for (int i = 0; i < a->tissues.n; i++) {
        const vp_tissue *x = &a->tissues.rows[i], *y = vp_tissue_table_find_id(&b->tissues, x->id);
        VP_CHECK(y != NULL);
        if (!y) continue;
        VP_CHECK(strcmp(x->name, y->name) == 0 && strcmp(x->gabriel, y->gabriel) == 0);
        VP_CHECK(memcmp(x->rgb, y->rgb, 3) == 0 && x->priority == y->priority);
        VP_CHECK_NEAR(y->sigma, x->sigma, 1e-12);
    }
    if (with_regions) {
        VP_CHECK(a->regions_table.n == b->regions_table.n);
        for (int i = 0; i < a->regions_table.n; i++) {
            const vp_tissue *y = vp_tissue_table_find_id(&b->regions_table, a->regions_table.rows[i].id);
            VP_CHECK(y && strcmp(y->name, a->regions_table.rows[i].name) == 0);
        }
    }
    VP_CHECK(a->n_landmarks == b->n_landmarks);
    for (int i = 0; i < a->n_landmarks; i++) {
        const vp_landmark *l = vp_labels_find_landmark(b, a->landmarks[i].name);
        VP_CHECK(l != NULL);
        for (int d = 0; l && d < 3; d++) VP_CHECK_NEAR(l->xyz_mm[d], a->landmarks[i].xyz_mm[d], 1e-9);
    }
    VP_CHECK(b->provenance && a->provenance && strcmp(a->provenance, b->provenance) == 0);
}

#endif
