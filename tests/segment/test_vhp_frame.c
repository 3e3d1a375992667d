/* Acceptance on the real VHP-Female frame avf1432a (skipped when ../shared/data is absent): the
 * body mask excludes the gelatin, the black surround, the Kodak grey scale and the slice card;
 * segmented by examples/vhp/avf1432a_seg.json (classifier trained on the polygons of
 * avf1432a_train.json, clean-up), fat, muscle and lung are separated, checked against the
 * separate reference polygons of avf1432a_reference.json.
 * Writes overlay.png (the result over the photograph; docs/img/vhp_avf1432a_overlay.png). */
#include <string.h>
#include <unistd.h>

#include "seg_test_util.h"
#include "vp_image_io.h"
#include "vp_labels_io.h"
#include "vp_polygons.h"
#include "vp_seg2d.h"
#include "vp_test.h"

int main(void)
{
    const char *data = getenv("VP_DATA"), *src = getenv("VP_SRC");
    char frame[4096], train[4096], ref[4096], tsv[4096], args[18000];
    snprintf(frame, sizeof frame, "%s/vhp/avf1432a.png", data ? data : "");
    if (!data || access(frame, R_OK) != 0) VP_SKIP("vhp/avf1432a.png not found under ../shared/data (VP_DATA)");
    snprintf(train, sizeof train, "%s/examples/vhp/avf1432a_seg.json", src);
    snprintf(ref, sizeof ref, "%s/examples/vhp/avf1432a_reference.json", src);
    snprintf(tsv, sizeof tsv, "%s/data/tissues_table51.tsv", src);
    snprintf(args, sizeof args,
             "segment --images %s --config %s -o vhp.nii.gz -q", frame, train);
    VP_CHECK(seg_run(args) == 0);
    vp_labels seg;
    VP_CHECK_OK(vp_labels_read("vhp.nii.gz", tsv, &seg));
    if (!seg.labels) VP_TEST_END();
    VP_CHECK(seg.grid.nx == 2048 && seg.grid.ny == 1216 && seg.grid.nz == 1);
    /* VHP-F system: x/y origin at the image centre. */
    VP_CHECK_NEAR(seg.grid.origin_mm[0], -1023.5 * 0.33, 1e-6);
    VP_CHECK_NEAR(seg.grid.origin_mm[1], -607.5 * 0.33, 1e-6);
    VP_CHECK_NEAR(seg.grid.origin_mm[2], (3.0 * 1152 - 3.0 * 1432) * 0.33, 1e-6);

    vp_tissue_table t;
    VP_CHECK_OK(vp_tissue_table_read_tsv(tsv, &t));
    vp_polyset ps;
    VP_CHECK_OK(vp_polyset_read(ref, &t, &ps));
    const size_t np = (size_t)2048 * 1216;
    uint16_t *refl = malloc(np * sizeof *refl);
    for (int p = 0; p < ps.n; p++) {
        /* Each reference polygon on its own: the share of its pixels with its tissue. */
        for (size_t i = 0; i < np; i++) refl[i] = VP_SEG_UNSET;
        vp_polyset one = {&ps.items[p], 1};
        int painted;
        VP_CHECK_OK(vp_polyset_paint(&one, "avf1432a", 0, 0, 1, refl, 2048, 1216, &painted));
        long in = 0, agree = 0;
        for (size_t i = 0; i < np; i++)
            if (refl[i] != VP_SEG_UNSET) in++, agree += seg.labels[i] == refl[i];
        double frac = in ? (double)agree / in : 0;
        const vp_tissue *row = vp_tissue_table_find_id(&t, ps.items[p].id);
        fprintf(stderr, "reference %d (%s): %ld pixels, %.4f agree\n", p, row ? row->name : "outside", in, frac);
        VP_CHECK(in > 1000);
        /* Background regions: not a single body pixel; tissues: at least 90 %. */
        if (ps.items[p].id == 0) VP_CHECK(agree == in);
        else VP_CHECK(frac >= 0.90);
    }
    /* Class areas: each of the three classes covers a plausible share of the body. */
    long area[4] = {0, 0, 0, 0};
    for (size_t i = 0; i < np; i++) {
        uint16_t v = seg.labels[i];
        area[0] += v != 0, area[1] += v == 2, area[2] += v == 3, area[3] += v == 17;
    }
    double mm2 = 0.33 * 0.33;
    fprintf(stderr, "body %.0f mm2: fat %.0f, muscle %.0f, lung %.0f\n", area[0] * mm2, area[1] * mm2, area[2] * mm2,
            area[3] * mm2);
    VP_CHECK(area[1] > 0.2 * area[0] && area[2] > 0.1 * area[0] && area[3] > 0.1 * area[0]);
    /* The body (torso + two arms) is ~ 40-60 % of the tray, never the whole frame. */
    VP_CHECK(area[0] > 0.15 * (double)np && area[0] < 0.5 * (double)np);

    /* Overlay: tissue colours blended over the photograph, reference outlines untouched. */
    vp_image im;
    VP_CHECK_OK(vp_image_read(frame, &im));
    if (im.data) {
        uint8_t *px = im.data;
        for (size_t i = 0; i < np; i++) {
            static const uint8_t col[4][3] = {{0, 0, 0}, {255, 230, 0}, {230, 0, 0}, {0, 200, 255}};
            int c = seg.labels[i] == 2 ? 1 : seg.labels[i] == 3 ? 2 : seg.labels[i] == 17 ? 3 : 0;
            if (!seg.labels[i]) { /* outside: darkened */
                for (int k = 0; k < 3; k++) px[3 * i + k] = (uint8_t)(px[3 * i + k] / 3);
            } else if (c) {
                for (int k = 0; k < 3; k++) px[3 * i + k] = (uint8_t)((px[3 * i + k] + col[c][k]) / 2);
            }
        }
        VP_CHECK_OK(vp_image_write("overlay.png", &im));
        vp_image_free(&im);
    }
    free(refl);
    vp_polyset_free(&ps);
    vp_tissue_table_free(&t);
    vp_labels_free(&seg);
    VP_TEST_END();
}
