/* The colour classifier on a two-tissue image: learns the classes from a half-annotated slice,
 * labels an unseen noisy slice almost perfectly, leaves pixels below a confidence threshold
 * undecided (only where the colours are ambiguous) and skips under-annotated tissues. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "vp_classifier.h"
#include "vp_seg2d.h"
#include "vp_test.h"

#define W 120
#define H 80

static uint32_t rng = 12345;
static double gauss(void)
{
    double u = 0;
    for (int i = 0; i < 12; i++) rng = rng * 1664525u + 1013904223u, u += (rng >> 8) / 16777216.0;
    return u - 6;
}

/* Left half tissue 2 (fat yellow), right half tissue 3 (a darker yellow-brown). */
static void render(uint8_t *rgb, uint16_t *truth, double noise)
{
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            int id = x < W / 2 ? 2 : 3;
            double base[2][3] = {{238, 218, 140}, {205, 185, 125}};
            double *b = base[id - 2];
            for (int c = 0; c < 3; c++) {
                double v = b[c] + noise * gauss();
                rgb[3 * (y * W + x) + c] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v);
            }
            truth[y * W + x] = (uint16_t)id;
        }
}

int main(void)
{
    static uint8_t rgb[W * H * 3];
    static uint16_t truth[W * H], lab[W * H], out[W * H];
    vp_image im = {W, H, 3, 8, rgb};
    render(rgb, truth, 8);
    /* Annotate only the top half. */
    for (int i = 0; i < W * H; i++) lab[i] = i < W * H / 2 ? truth[i] : VP_SEG_UNSET;
    lab[W * H - 1] = 7; /* a tissue with 1 annotated pixel is left out */
    vp_classifier *c;
    VP_CHECK_OK(vp_classifier_new(&c));
    VP_CHECK_OK(vp_classifier_add(c, &im, lab, NULL, "train"));
    VP_CHECK_OK(vp_classifier_train(c));
    VP_CHECK(vp_classifier_n_classes(c) == 2);
    render(rgb, truth, 8); /* a new noise draw */
    VP_CHECK_OK(vp_classifier_apply(c, &im, NULL, out));
    long right = 0;
    for (int i = 0; i < W * H; i++) right += out[i] == truth[i];
    VP_CHECK(right >= 0.995 * W * H);
    /* With heavy noise and a 0.99999 threshold, some pixels are undecided; fill_unset resolves
     * them from their neighbours and improves on the plain argmax. */
    render(rgb, truth, 30);
    VP_CHECK_OK(vp_classifier_apply(c, &im, NULL, out));
    long plain = 0;
    for (int i = 0; i < W * H; i++) plain += out[i] == truth[i];
    VP_CHECK_OK(vp_classifier_set_threshold(c, 2, 0.999));
    VP_CHECK_OK(vp_classifier_set_threshold(c, 3, 0.999));
    VP_CHECK(vp_classifier_set_threshold(c, 9, 0.5) != VP_OK);
    VP_CHECK_OK(vp_classifier_apply(c, &im, NULL, out));
    long unset = 0;
    for (int i = 0; i < W * H; i++) unset += out[i] == VP_SEG_UNSET;
    VP_CHECK(unset > 0 && unset < W * H / 2);
    VP_CHECK_OK(vp_seg_fill_unset(out, W, H));
    long filled = 0;
    for (int i = 0; i < W * H; i++) filled += out[i] == truth[i];
    fprintf(stderr, "noisy: argmax %ld, %ld undecided, after filling %ld of %d right\n", plain, unset, filled, W * H);
    VP_CHECK(filled > plain);
    /* Grey input is refused. */
    uint8_t grey[W * H];
    vp_image g = {W, H, 1, 8, grey};
    VP_CHECK(vp_classifier_apply(c, &g, NULL, out) == VP_ERR_FORMAT);
    vp_classifier_free(c);
    VP_TEST_END();
}
