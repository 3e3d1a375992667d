/* vp_labels_scan_vdb (one streamed pass over a .vdb's leaves and tiles) against the dense read
 * (vp_labels_read, OpenVDB's copyToDense) of the same file, the 4 mm head phantom (pruned tiles
 * inside the tissues, leaves at their borders): the body's box, the counted cells of every plane
 * along each axis, the coarse view's cells per block, for blocks that divide the grid and
 * blocks that do not, and the body mask at every cell (blocks all air, all body and mixed), all
 * exactly; a missing file and one that is not OpenVDB fail with a message
 * naming the file. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "vp_labels_io.h"
#include "vp_labels_scan.h"
#include "vp_phantom.h"
#include "vp_test.h"

/* The scan's summaries recomputed from the dense volume w: 0 differences expected. */
static size_t differences(const vp_labels *w, const uint8_t *counted, const vp_labels_scan *s)
{
    const vp_grid *g = &w->grid;
    const int dims[3] = {g->nx, g->ny, g->nz}, F = s->coarse;
    int lo[3] = {g->nx, g->ny, g->nz}, hi[3] = {-1, -1, -1};
    size_t *planes[3], nb = (size_t)s->cdims[0] * s->cdims[1] * s->cdims[2], bad = 0;
    uint32_t *view = calloc(nb, sizeof *view);
    for (int a = 0; a < 3; a++) planes[a] = calloc((size_t)dims[a], sizeof *planes[a]);
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++)
            for (int i = 0; i < g->nx; i++) {
                const uint16_t id = w->labels[vp_grid_index(g, i, j, k)];
                bad += vp_body_mask_at(&s->body, i, j, k) != (id != 0);
                if (!id) continue;
                const int q[3] = {i, j, k};
                for (int a = 0; a < 3; a++) {
                    lo[a] = q[a] < lo[a] ? q[a] : lo[a], hi[a] = q[a] > hi[a] ? q[a] : hi[a];
                    planes[a][q[a]] += counted[id] != 0;
                }
                view[(size_t)(i / F) + (size_t)s->cdims[0] * ((size_t)(j / F) + (size_t)s->cdims[1] * (size_t)(k / F))]++;
            }
    for (int a = 0; a < 3; a++) {
        bad += s->dims[a] != dims[a] || s->lo[a] != lo[a] || s->hi[a] != hi[a] || s->cdims[a] != (dims[a] + F - 1) / F;
        for (int p = 0; p < dims[a]; p++) bad += planes[a][p] != s->planes[a][p];
        free(planes[a]);
    }
    for (size_t b = 0; b < nb; b++) bad += view[b] != s->view[b];
    free(view);
    return bad;
}

int main(void)
{
    unlink("scan.vdb"), unlink("scan_bad.vdb");
    vp_labels v, w;
    VP_CHECK_OK(vp_phantom_head(4.0, &v));
    VP_CHECK_OK(vp_labels_write("scan.vdb", &v));
    VP_CHECK_OK(vp_labels_read("scan.vdb", NULL, &w));
    /* counted: every other tissue id, so that the planes' counts are not the body's */
    uint8_t *counted = calloc(65536, 1);
    for (int i = 0; i < w.tissues.n; i++) counted[w.tissues.rows[i].id] = w.tissues.rows[i].id % 2;
    const int blocks[] = {1, 4, 7};
    for (size_t q = 0; q < sizeof blocks / sizeof blocks[0]; q++) {
        vp_labels_scan s;
        VP_CHECK_OK(vp_labels_scan_vdb("scan.vdb", counted, blocks[q], &s));
        const size_t bad = differences(&w, counted, &s);
        printf("block %d: %dx%dx%d grid, body %d..%d x %d..%d x %d..%d, %zu leaves, %zu differences\n", blocks[q], s.dims[0],
               s.dims[1], s.dims[2], s.lo[0], s.hi[0], s.lo[1], s.hi[1], s.lo[2], s.hi[2], s.n_leaves, bad);
        VP_CHECK(bad == 0);
        VP_CHECK(s.n_leaves > 0 && s.hi[0] > s.lo[0]);
        /* the mask is sparse: mixed blocks (the body's surfaces) are a part of the grid's blocks */
        const size_t nb = (size_t)s.body.bdims[0] * s.body.bdims[1] * s.body.bdims[2];
        size_t n_body = 0;
        for (size_t b = 0; b < nb; b++) n_body += s.body.block[b] == VP_MASK_BODY;
        printf("body mask: %zu blocks, %zu all body, %zu mixed\n", nb, n_body, s.body.n_mixed);
        VP_CHECK(n_body > 0 && s.body.n_mixed > 0 && s.body.n_mixed < nb / 2);
        vp_labels_scan_free(&s);
    }
    vp_labels_scan s;
    VP_CHECK(vp_labels_scan_vdb("missing_scan.vdb", NULL, 4, &s) != VP_OK);
    VP_CHECK(strstr(vp_error_message(), "missing_scan.vdb") != NULL);
    FILE *f = fopen("scan_bad.vdb", "wb");
    fputs("not an OpenVDB file", f);
    fclose(f);
    VP_CHECK(vp_labels_scan_vdb("scan_bad.vdb", NULL, 4, &s) != VP_OK);
    VP_CHECK(strstr(vp_error_message(), "scan_bad.vdb") != NULL);
    VP_CHECK(vp_labels_scan_vdb("scan.vdb", NULL, 0, &s) != VP_OK);
    free(counted);
    vp_labels_free(&w), vp_labels_free(&v);
    unlink("scan.vdb"), unlink("scan_bad.vdb");
    VP_TEST_END();
}
