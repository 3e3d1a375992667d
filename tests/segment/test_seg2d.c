/* The per-slice operators against analytic answers: polygon areas with a hole, shape-based
 * interpolation of two discs (the middle slice is the disc of the mean radius) and of nested
 * shells moved by more than their thickness (they stay closed shells), clean-up of
 * small components, filling undecided pixels, region growing, and the body mask of a synthetic
 * frame with a grey scale and a card outside the gel. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "vp_seg2d.h"
#include "vp_test.h"

#define W 200
#define H 160

static long count(const uint16_t *l, uint16_t v)
{
    long n = 0;
    for (int i = 0; i < W * H; i++) n += l[i] == v;
    return n;
}

static void disc(uint16_t *l, double cx, double cy, double r, uint16_t v)
{
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r) l[y * W + x] = v;
}

/* The label sequence along a ray from (cx, cy) at angle a: how many times it changes, and
 * whether it is 3 (brain), 2 (skull), 1 (skin), 0 in that order with each present. */
static int ray_nested(const uint16_t *l, double cx, double cy, double a)
{
    const uint16_t want[4] = {3, 2, 1, 0};
    int k = 0;
    for (double r = 0; r < 70; r += 0.25) {
        int x = (int)lround(cx + r * cos(a)), y = (int)lround(cy + r * sin(a));
        uint16_t v = (x >= 0 && y >= 0 && x < W && y < H) ? l[y * W + x] : 0;
        if (v == want[k]) continue;
        if (k < 3 && v == want[k + 1]) k++;
        else return 0;
    }
    return k == 3;
}

/* Concentric skin (r 46-50), skull (42-46) and brain (< 42) moved by 12 pixels, three times the
 * skull's thickness, between the keyframes: the nested boundaries keep a closed skull of the
 * right area halfway; each tissue's own distance breaks it where it moved across itself. */
static void shells(uint16_t **outs)
{
    static uint16_t A[W * H], B[W * H];
    memset(A, 0, sizeof A), memset(B, 0, sizeof B);
    const double r[3] = {50, 46, 42};
    for (int t = 0; t < 3; t++) disc(A, 90, 80, r[t], (uint16_t)(t + 1)), disc(B, 102, 80, r[t], (uint16_t)(t + 1));
    VP_CHECK_OK(vp_seg_interpolate(A, B, W, H, 3, VP_SEG_INTERP_NESTED, outs));
    const double ring = M_PI * (46 * 46 - 42 * 42);
    fprintf(stderr, "nested: skull %ld px halfway (ring %.0f)\n", count(outs[1], 2), ring);
    VP_CHECK_REL(count(outs[1], 2), ring, 0.05);
    VP_CHECK_REL(count(outs[1], 1), M_PI * (50 * 50 - 46 * 46), 0.05);
    int closed = 0;
    for (int i = 0; i < 72; i++) closed += ray_nested(outs[1], 96, 80, i * M_PI / 36);
    VP_CHECK(closed == 72); /* every ray from the centre: brain, skull, skin, outside */
    VP_CHECK_OK(vp_seg_interpolate(A, B, W, H, 3, VP_SEG_INTERP_PER_TISSUE, outs));
    closed = 0;
    for (int i = 0; i < 72; i++) closed += ray_nested(outs[1], 96, 80, i * M_PI / 36);
    fprintf(stderr, "per tissue: skull %ld px halfway, %d of 72 rays cross brain, skull, skin in order\n",
            count(outs[1], 2), closed);
    VP_CHECK(closed < 72);
}

int main(void)
{
    /* Square 100 x 80 with a 40 x 20 hole: 8000 - 800 pixels (pixel centres inside). */
    static uint8_t m[W * H];
    double xy[] = {9.5, 9.5, 109.5, 9.5, 109.5, 89.5, 9.5, 89.5, 39.5, 29.5, 79.5, 29.5, 79.5, 49.5, 39.5, 49.5};
    int counts[] = {4, 4};
    VP_CHECK_OK(vp_seg_fill_polygons(m, W, H, xy, counts, 2));
    long a = 0;
    for (int i = 0; i < W * H; i++) a += m[i];
    VP_CHECK_NEAR(a, 8000 - 800, 0);
    VP_CHECK(m[40 * W + 60] == 0 && m[20 * W + 20] == 1);

    /* Interpolation, both methods: discs r = 20 and r = 40 -> the middle of 3 slices has r = 30
     * (area pi r^2). */
    static uint16_t A[W * H], B[W * H], O1[W * H], O2[W * H], O3[W * H];
    uint16_t *outs[3] = {O1, O2, O3};
    for (int method = 0; method < 2; method++) {
        memset(A, 0, sizeof A), memset(B, 0, sizeof B);
        disc(A, 100, 80, 20, 5);
        disc(B, 100, 80, 40, 5);
        VP_CHECK_OK(vp_seg_interpolate(A, B, W, H, 3, (vp_seg_interp)method, outs));
        VP_CHECK_REL(count(O2, 5), M_PI * 30 * 30, 0.03);
        VP_CHECK_REL(count(O1, 5), M_PI * 25 * 25, 0.04);
        VP_CHECK_REL(count(O3, 5), M_PI * 35 * 35, 0.03);
        /* A tissue in one keyframe only shrinks away: present near it, gone near the other. */
        memset(B, 0, sizeof B);
        VP_CHECK_OK(vp_seg_interpolate(A, B, W, H, 3, (vp_seg_interp)method, outs));
        VP_CHECK(count(O1, 5) > 0 && count(O3, 5) < count(O1, 5));
    }
    shells(outs);

    /* Clean-up: a 3 x 3 island of tissue 7 in tissue 2 is removed (min area 20) and filled by 2;
     * the big disc stays; keep_largest drops the smaller of two discs of tissue 9. */
    static uint16_t L[W * H];
    for (int i = 0; i < W * H; i++) L[i] = 2;
    disc(L, 60, 60, 15, 9);
    disc(L, 150, 100, 8, 9);
    for (int y = 20; y < 23; y++)
        for (int x = 150; x < 153; x++) L[y * W + x] = 7;
    vp_seg_rule r = {9, 0, 0, 0, 1, 0};
    vp_seg_clean cl = {20, &r, 1};
    long big = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) big += (x - 60) * (x - 60) + (y - 60) * (y - 60) <= 225;
    VP_CHECK_OK(vp_seg_cleanup(L, W, H, &cl));
    VP_CHECK(count(L, 7) == 0);
    VP_CHECK_NEAR(count(L, 9), big, 0);
    VP_CHECK(L[21 * W + 151] == 2 && L[100 * W + 150] == 2);

    /* Undecided pixels take the nearest decided tissue. */
    for (int i = 0; i < W * H; i++) L[i] = (i % W) < 100 ? 3 : 4;
    for (int y = 50; y < 60; y++)
        for (int x = 90; x < 106; x++) L[y * W + x] = VP_SEG_UNSET;
    VP_CHECK_OK(vp_seg_fill_unset(L, W, H));
    VP_CHECK(L[55 * W + 92] == 3 && L[55 * W + 104] == 4 && count(L, VP_SEG_UNSET) == 0);

    /* A synthetic VHP-like frame: black surround, a gel tray with a reddish body (and a dark air
     * hole in it), a grey scale and a yellow card in the black outside the tray. */
    static uint8_t rgb[W * H * 3];
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            uint8_t *p = &rgb[3 * (y * W + x)];
            p[0] = p[1] = p[2] = 12;
            if (x > 10 && x < 190 && y > 10 && y < 120) p[0] = 40, p[1] = 130 + (x % 7), p[2] = 190;
            if ((x - 100) * (x - 100) / 3600.0 + (y - 65) * (y - 65) / 1600.0 < 1) p[0] = 200, p[1] = 120, p[2] = 90;
            if ((x - 100) * (x - 100) + (y - 65) * (y - 65) < 36) p[0] = p[1] = p[2] = 5;
            if (y > 130 && y < 150 && x > 20 && x < 120) p[0] = p[1] = p[2] = (uint8_t)(x * 2);
            if (y > 128 && y < 152 && x > 140 && x < 170) p[0] = 240, p[1] = 230, p[2] = 90;
        }
    vp_image im = {W, H, 3, 8, rgb};
    VP_CHECK_OK(vp_seg_body_mask(&im, 50, m));
    long body = 0, expect = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            body += m[y * W + x];
            expect += (x - 100) * (x - 100) / 3600.0 + (y - 65) * (y - 65) / 1600.0 < 1;
        }
    VP_CHECK_REL(body, expect, 0.02);
    VP_CHECK(m[65 * W + 100] == 1);                 /* the air hole is body */
    VP_CHECK(m[140 * W + 60] == 0 && m[140 * W + 155] == 0); /* grey scale, card */
    VP_CHECK(m[20 * W + 20] == 0 && m[5 * W + 5] == 0);     /* gel, surround */

    /* Region growing from a seed in the body stops at the gel. */
    memset(m, 0, sizeof m);
    int seed[2] = {70, 65};
    VP_CHECK_OK(vp_seg_region_grow(&im, seed, 1, 12, NULL, m));
    long grown = 0;
    for (int i = 0; i < W * H; i++) grown += m[i];
    VP_CHECK(grown > 0.9 * (expect - 113) && grown <= expect);
    VP_CHECK(m[20 * W + 20] == 0);
    VP_TEST_END();
}
