/* The segmentation picture of `voxphantom report`: one axial cryosection photograph, the
 * segmentation's tissue colours blended over it, and the voxels where the segmentation differs
 * from the truth in red over the greyed photograph, side by side, anterior up. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_image_io.h"
#include "vp_labels_io.h"
#include "vp_report.h"

/* the most telling head slice: with brain, the most tissues of at least 20 voxels, then the most brain */
static int pick_slice(const vp_labels *t)
{
    const vp_tissue *gm = vp_tissue_table_find_name(&t->tissues, "grey_matter");
    const vp_tissue *wm = vp_tissue_table_find_name(&t->tissues, "white_matter");
    const vp_grid *g = &t->grid;
    size_t *cnt = malloc(65536 * sizeof *cnt);
    if (!cnt) return g->nz / 2;
    int best = g->nz / 2, best_kinds = -1;
    size_t best_brain = 0;
    for (int k = 0; k < g->nz; k++) {
        memset(cnt, 0, 65536 * sizeof *cnt);
        for (int j = 0; j < g->ny; j++)
            for (int i = 0; i < g->nx; i++) cnt[t->labels[vp_grid_index(g, i, j, k)]]++;
        int kinds = 0;
        for (int id = 1; id < 65536; id++) kinds += cnt[id] >= 20;
        size_t brain = (gm ? cnt[gm->id] : 0) + (wm ? cnt[wm->id] : 0);
        if (brain < 20) kinds -= 1000; /* a torso slice only where no slice shows brain */
        if (kinds > best_kinds || (kinds == best_kinds && brain > best_brain)) best = k, best_kinds = kinds, best_brain = brain;
    }
    free(cnt);
    return best;
}

vp_status vp_report_overlay(const char *photo_fmt, const char *seg_path, const char *truth_path, int k,
                            const char *png_out, int *k_used)
{
    vp_labels seg, tru;
    vp_labels_init(&seg), vp_labels_init(&tru);
    vp_image photo;
    vp_image_init(&photo);
    uint8_t *rgb = NULL;
    vp_status st = vp_labels_read(seg_path, NULL, &seg);
    if (!st) st = vp_labels_read(truth_path, NULL, &tru);
    const vp_grid *g = &seg.grid;
    if (!st && (g->nx != tru.grid.nx || g->ny != tru.grid.ny || g->nz != tru.grid.nz))
        st = vp_error_set(VP_ERR_FORMAT, "%s: grid %d x %d x %d differs from the truth %s (%d x %d x %d)", seg_path, g->nx,
                          g->ny, g->nz, truth_path, tru.grid.nx, tru.grid.ny, tru.grid.nz);
    if (!st && k < 0) k = pick_slice(&tru);
    if (!st && k >= g->nz) st = vp_error_set(VP_ERR_ARG, "%s: slice %d outside 0..%d", seg_path, k, g->nz - 1);
    char path[4096];
    if (!st) {
        snprintf(path, sizeof path, photo_fmt, k);
        st = vp_image_read(path, &photo);
    }
    if (!st && (photo.w != g->nx || photo.h != g->ny || photo.channels != 3 || photo.bits != 8))
        st = vp_error_set(VP_ERR_FORMAT, "%s: expected an 8-bit RGB photograph of %d x %d pixels", path, g->nx, g->ny);
    /* the body's box in this slice (truth or segmentation not 0) plus a margin, each pixel drawn as
     * z x z so that a 2 or 4 mm slice is not a thumbnail */
    int i0 = g->nx, i1 = -1, j0 = g->ny, j1 = -1;
    for (int j = 0; !st && j < g->ny; j++)
        for (int i = 0; i < g->nx; i++) {
            size_t v = vp_grid_index(g, i, j, k);
            if (seg.labels[v] || tru.labels[v]) i0 = i < i0 ? i : i0, i1 = i > i1 ? i : i1, j0 = j < j0 ? j : j0, j1 = j > j1 ? j : j1;
        }
    if (i1 < 0) i0 = 0, i1 = g->nx - 1, j0 = 0, j1 = g->ny - 1;
    i0 = i0 > 4 ? i0 - 4 : 0, j0 = j0 > 4 ? j0 - 4 : 0;
    i1 = i1 + 4 < g->nx ? i1 + 4 : g->nx - 1, j1 = j1 + 4 < g->ny ? j1 + 4 : g->ny - 1;
    int bw = i1 - i0 + 1, bh = j1 - j0 + 1, z = 1;
    while ((z + 1) * bw * 3 <= 1200 && (z + 1) * bh <= 500) z++;
    int gap = 8, pw = z * bw, W = 3 * pw + 2 * gap, H = z * bh;
    if (!st && !(rgb = malloc((size_t)W * H * 3))) st = vp_error_set(VP_ERR_MEM, "overlay: out of memory");
    if (!st) {
        memset(rgb, 255, (size_t)W * H * 3);
        const uint8_t *ph = photo.data;
        for (int y = 0; y < H; y++)
            for (int x = 0; x < pw; x++) {
                /* photograph row j is grid row j (posterior at the top): flip so anterior is up */
                int i = i0 + x / z, j = j1 - y / z;
                const uint8_t *p = ph + 3 * ((size_t)j * g->nx + i);
                size_t v = vp_grid_index(g, i, j, k);
                uint16_t s = seg.labels[v], t = tru.labels[v];
                uint8_t *o0 = rgb + 3 * ((size_t)y * W + x), *o1 = o0 + 3 * (pw + gap), *o2 = o1 + 3 * (pw + gap);
                memcpy(o0, p, 3);
                const vp_tissue *ts = s ? vp_tissue_table_find_id(&seg.tissues, s) : NULL;
                for (int c = 0; c < 3; c++) o1[c] = ts ? (uint8_t)((p[c] * 2 + ts->rgb[c] * 3) / 5) : p[c];
                int grey = (p[0] + p[1] + p[2]) / 3;
                if (s != t) o2[0] = 230, o2[1] = 20, o2[2] = 20;
                else for (int c = 0; c < 3; c++) o2[c] = (uint8_t)(128 + grey / 2);
            }
        st = vp_image_write_rgb8(png_out, W, H, rgb);
    }
    if (!st && k_used) *k_used = k;
    free(rgb);
    vp_image_free(&photo);
    vp_labels_free(&seg), vp_labels_free(&tru);
    return st;
}
