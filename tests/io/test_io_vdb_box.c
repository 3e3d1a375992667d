/* vp_vdb_read_labels_box against vp_vdb_read_labels on the 4 mm head phantom (labels, regions and
 * a sub-voxel geometry): every cell of a box read equals the whole read's cell at the same place
 * (labels, regions, every geometry field's value and block mask), its grid is the whole grid's
 * moved to the box; a box outside the grid, and one that does not start on the geometry's 8^3
 * blocks, fail with a message naming the file; reads of damaged copies of the file, whole or by
 * box, fail naming the copy or succeed, never crash. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "vp_geometry.h"
#include "vp_labels_io.h"
#include "vp_phantom.h"
#include "vp_test.h"
#include "vp_vdb.h"

static void same_box(const vp_labels *w, const vp_labels *b, const int lo[3])
{
    const vp_grid *gw = &w->grid, *gb = &b->grid;
    for (int a = 0; a < 3; a++) {
        VP_CHECK(fabs(gb->spacing_mm[a] - gw->spacing_mm[a]) < 1e-12);
        VP_CHECK(fabs(gb->origin_mm[a] - (gw->origin_mm[a] + lo[a] * gw->spacing_mm[a])) < 1e-9);
    }
    VP_CHECK((w->regions != NULL) == (b->regions != NULL));
    VP_CHECK((w->geometry != NULL) == (b->geometry != NULL));
    VP_CHECK(b->tissues.n == w->tissues.n);
    const int nf = w->geometry ? w->geometry->n_field : 0;
    VP_CHECK(!b->geometry || b->geometry->n_field == nf);
    size_t bad = 0, bad_geo = 0, nonzero = 0;
    for (int k = 0; k < gb->nz; k++)
        for (int j = 0; j < gb->ny; j++)
            for (int i = 0; i < gb->nx; i++) {
                const size_t cb = vp_grid_index(gb, i, j, k), cw = vp_grid_index(gw, i + lo[0], j + lo[1], k + lo[2]);
                bad += b->labels[cb] != w->labels[cw];
                nonzero += b->labels[cb] != 0;
                if (w->regions) bad += b->regions[cb] != w->regions[cw];
                if (!nf) continue;
                float vw[VP_GEOM_MAX_FIELDS], vb[VP_GEOM_MAX_FIELDS];
                vp_geometry_values(w->geometry, i + lo[0], j + lo[1], k + lo[2], vw);
                vp_geometry_values(b->geometry, i, j, k, vb);
                for (int f = 0; f < nf; f++) {
                    if (getenv("VP_DEBUG_BOX") && memcmp(&vw[f], &vb[f], sizeof(float)) && bad_geo < 20)
                        printf("cell %d %d %d field %d: %g vs %g\n", i, j, k, f, vw[f], vb[f]);
                    bad_geo += memcmp(&vw[f], &vb[f], sizeof(float)) != 0;
                }
                bad_geo += vp_geometry_mask(w->geometry, i + lo[0], j + lo[1], k + lo[2]) !=
                           vp_geometry_mask(b->geometry, i, j, k);
            }
    printf("box %dx%dx%d at (%d,%d,%d): %zu tissue cells, %zu label and %zu geometry differences\n", gb->nx, gb->ny,
           gb->nz, lo[0], lo[1], lo[2], nonzero, bad, bad_geo);
    VP_CHECK(nonzero > 0); /* the box cuts the head */
    VP_CHECK(bad == 0);
    VP_CHECK(bad_geo == 0);
}

/* Copies of path with 8 bytes changed at one of 16 places over its last three quarters (leaves'
 * data mostly): every read either succeeds or fails naming the copy, and some fail. */
static void damaged_reads(const char *path, const int lo[3], const int hi[3])
{
    FILE *f = fopen(path, "rb");
    VP_CHECK(f != NULL);
    if (!f) return;
    fseek(f, 0, SEEK_END);
    const size_t n = (size_t)ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *src = malloc(n), *c = malloc(n);
    VP_CHECK(src && c && fread(src, 1, n, f) == n);
    fclose(f);
    int failed = 0;
    for (int t = 0; t < 16; t++) {
        memcpy(c, src, n);
        const size_t at = n / 4 + (size_t)t * (n * 3 / 4 - 8) / 16;
        for (int i = 0; i < 8; i++) c[at + i] ^= 0x5a;
        FILE *o = fopen("damaged.vdb", "wb");
        VP_CHECK(o && fwrite(c, 1, n, o) == n);
        if (o) fclose(o);
        for (int box = 0; box < 2; box++) {
            vp_labels v;
            int has = 0;
            vp_labels_init(&v);
            vp_status s = box ? vp_vdb_read_labels_box("damaged.vdb", lo, hi, &v, &has) : vp_vdb_read_labels("damaged.vdb", &v, &has);
            if (s) {
                failed++;
                VP_CHECK(strstr(vp_error_message(), "damaged.vdb") && !strchr(vp_error_message(), '\n'));
            }
            vp_labels_free(&v);
        }
    }
    VP_CHECK(failed > 0);
    printf("damaged copies: %d of 32 reads failed\n", failed);
    free(src), free(c);
    unlink("damaged.vdb");
}

int main(void)
{
    unlink("box.vdb");
    vp_labels v, w;
    VP_CHECK_OK(vp_phantom_head(4.0, &v));
    VP_CHECK(v.geometry != NULL);
    VP_CHECK_OK(vp_vdb_write_labels("box.vdb", &v));
    int has = 0;
    vp_labels_init(&w);
    VP_CHECK_OK(vp_vdb_read_labels("box.vdb", &w, &has));
    const vp_grid *g = &w.grid;
    /* boxes on the geometry's blocks: one inside, one to the grid's far corner (uneven sizes) */
    const int boxes[3][6] = {{0, 0, 0, g->nx - 1, g->ny - 1, g->nz - 1}, {8, 16, 8, 37, 30, 45}, {16, 8, 24, g->nx - 1, g->ny - 1, g->nz - 1}};
    for (int q = 0; q < 3; q++) {
        vp_labels b;
        vp_labels_init(&b);
        VP_CHECK_OK(vp_vdb_read_labels_box("box.vdb", boxes[q], boxes[q] + 3, &b, &has));
        VP_CHECK(has == 1);
        VP_CHECK(b.grid.nx == boxes[q][3] - boxes[q][0] + 1 && b.grid.nz == boxes[q][5] - boxes[q][2] + 1);
        same_box(&w, &b, boxes[q]);
        vp_labels_free(&b);
    }
    /* a box beyond the grid; a box off the geometry's blocks */
    vp_labels b;
    vp_labels_init(&b);
    const int lo1[3] = {0, 0, 0}, hi1[3] = {g->nx, 5, 5}, lo2[3] = {3, 0, 0}, hi2[3] = {20, 20, 20};
    VP_CHECK(vp_vdb_read_labels_box("box.vdb", lo1, hi1, &b, &has) != VP_OK);
    VP_CHECK(strstr(vp_error_message(), "box.vdb") && strstr(vp_error_message(), "not inside"));
    VP_CHECK(vp_vdb_read_labels_box("box.vdb", lo2, hi2, &b, &has) != VP_OK);
    VP_CHECK(strstr(vp_error_message(), "box.vdb") && strstr(vp_error_message(), "multiple of 8"));
    damaged_reads("box.vdb", boxes[1], boxes[1] + 3);
    vp_labels_free(&w), vp_labels_free(&v);
    unlink("box.vdb");
    VP_TEST_END();
}
