/* Image I/O: PNG/TIFF round trips at 8 and 16 bits, the VHP planar .raw frame, and clean
 * one-line errors for missing, corrupt and truncated files (with no partial output). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "vp_image_io.h"
#include "vp_test.h"

static int same_bytes(const void *a, const void *b, size_t n) { return memcmp(a, b, n) == 0; }

int main(void)
{
    const int w = 37, h = 23;
    uint8_t *rgb = malloc((size_t)w * h * 3);
    uint16_t *grey = malloc((size_t)w * h * 2);
    for (int i = 0; i < w * h; i++) {
        rgb[3 * i] = (uint8_t)(i * 7), rgb[3 * i + 1] = (uint8_t)(i * 13 + 5), rgb[3 * i + 2] = (uint8_t)(i / 3);
        grey[i] = (uint16_t)(i * 71 + 300);
    }
    const char *names[] = {"rgb.png", "rgb.tif"};
    for (int k = 0; k < 2; k++) {
        VP_CHECK_OK(vp_image_write_rgb8(names[k], w, h, rgb));
        vp_image im;
        VP_CHECK_OK(vp_image_read(names[k], &im));
        VP_CHECK(im.w == w && im.h == h && im.channels == 3 && im.bits == 8);
        VP_CHECK(im.data && same_bytes(im.data, rgb, (size_t)w * h * 3));
        vp_image_free(&im);
    }
    VP_CHECK_OK(vp_image_write_grey16("grey.png", w, h, grey));
    vp_image g;
    VP_CHECK_OK(vp_image_read("grey.png", &g));
    VP_CHECK(g.channels == 1 && g.bits == 16 && same_bytes(g.data, grey, (size_t)w * h * 2));
    vp_image_free(&g);
    int pw, ph, pc;
    VP_CHECK_OK(vp_image_probe("grey.png", &pw, &ph, &pc));
    VP_CHECK(pw == w && ph == h && pc == 1);

    /* VHP planar raw: pixel (x,y) has R = x&255, G = y&255, B = (x+y)&255. */
    const size_t plane = (size_t)VP_VHP_RAW_W * VP_VHP_RAW_H;
    uint8_t *raw = malloc(3 * plane);
    for (int y = 0; y < VP_VHP_RAW_H; y++)
        for (int x = 0; x < VP_VHP_RAW_W; x++) {
            size_t i = (size_t)y * VP_VHP_RAW_W + x;
            raw[i] = (uint8_t)x, raw[plane + i] = (uint8_t)y, raw[2 * plane + i] = (uint8_t)(x + y);
        }
    FILE *fp = fopen("avf1001a.raw", "wb");
    fwrite(raw, 1, 3 * plane, fp);
    fclose(fp);
    vp_image r;
    VP_CHECK_OK(vp_image_read("avf1001a.raw", &r));
    VP_CHECK(r.w == 2048 && r.h == 1216 && r.channels == 3);
    if (r.data) {
        const uint8_t *p = (const uint8_t *)r.data + 3 * ((size_t)700 * 2048 + 1500);
        VP_CHECK(p[0] == (uint8_t)1500 && p[1] == (uint8_t)700 && p[2] == (uint8_t)2200);
    }
    vp_image_free(&r);
    fp = fopen("short.raw", "wb");
    fwrite(raw, 1, 1000, fp);
    fclose(fp);
    VP_CHECK(vp_image_read("short.raw", &r) == VP_ERR_FORMAT);
    VP_CHECK(strstr(vp_error_message(), "short.raw") && strstr(vp_error_message(), "7471104"));

    /* Missing, corrupt (random bytes) and truncated PNG. */
    VP_CHECK(vp_image_read("nope.png", &r) == VP_ERR_IO);
    VP_CHECK(strstr(vp_error_message(), "nope.png") != NULL);
    fp = fopen("junk.png", "wb");
    fwrite(raw + 5000, 1, 4000, fp);
    fclose(fp);
    VP_CHECK(vp_image_read("junk.png", &r) != VP_OK);
    VP_CHECK(strstr(vp_error_message(), "junk.png") && !strchr(vp_error_message(), '\n'));
    fp = fopen("rgb.png", "rb");
    uint8_t buf[4096];
    size_t n = fread(buf, 1, sizeof buf, fp);
    fclose(fp);
    fp = fopen("trunc.png", "wb");
    fwrite(buf, 1, n / 2, fp);
    fclose(fp);
    VP_CHECK(vp_image_read("trunc.png", &r) != VP_OK);
    VP_CHECK(strstr(vp_error_message(), "trunc.png") && !strchr(vp_error_message(), '\n'));
    fprintf(stderr, "truncated: %s\n", vp_error_message());

    /* A failed write (bad extension, missing folder) leaves nothing. */
    VP_CHECK(vp_image_write_rgb8("x.bmpx", w, h, rgb) == VP_ERR_ARG);
    VP_CHECK(vp_image_write_rgb8("no/such/dir/x.png", w, h, rgb) != VP_OK);
    VP_CHECK(access("x.bmpx", F_OK) != 0);
    free(raw), free(rgb), free(grey);
    VP_TEST_END();
}
