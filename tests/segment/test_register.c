/* Slice registration (segment/vp_register.h): phase correlation finds a known whole-pixel shift
 * of a textured image with its sign convention, shifting back restores the image, and the chain
 * turns steps made of whole-pixel jitter plus a smooth sub-pixel drift and noise back into the
 * exact jitter. */
#include <math.h>
#include <stdlib.h>

#include "vp_register.h"
#include "vp_test.h"

int main(void)
{
    enum { W = 160, H = 120, N = 60 };
    float *a = malloc(W * H * sizeof *a), *b = malloc(W * H * sizeof *b), *c = malloc(W * H * sizeof *c);
    /* textured blobs on a flat background, like a body section in gel */
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            double v = 40;
            for (int k = 0; k < 6; k++) {
                double cx = 40 + 15 * k, cy = 30 + 11 * ((k * 5) % 6), r2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
                v += (60 + 25 * k) * exp(-r2 / (2 * (6.0 + k) * (6.0 + k)));
            }
            unsigned hsh = (unsigned)(x * 73856093u) ^ (unsigned)(y * 19349663u);
            hsh = (hsh ^ (hsh >> 13)) * 1274126177u;
            a[y * W + x] = (float)(v * (1 + 0.1 * ((hsh >> 8) % 1000) / 1000.0)); /* texture */
        }
    /* b shows a's content moved by (+3, -2): b(x, y) = a(x - 3, y + 2) */
    vp_seg_shift_float(a, W, H, -3, 2, b);
    double dx, dy, resp;
    VP_CHECK_OK(vp_seg_phase_shift(a, b, W, H, &dx, &dy, &resp));
    fprintf(stderr, "phase correlation: (%.3f, %.3f) px, peak %.3f\n", dx, dy, resp);
    VP_CHECK(lround(dx) == 3 && lround(dy) == -2); /* the pipeline uses whole pixels */
    VP_CHECK(resp > 0.3);
    /* aligned(x) = frame(x + d) restores a away from the borders */
    vp_seg_shift_float(b, W, H, (int)lround(dx), (int)lround(dy), c);
    double err = 0;
    for (int y = 10; y < H - 10; y++)
        for (int x = 10; x < W - 10; x++) err = fmax(err, fabs(c[y * W + x] - a[y * W + x]));
    VP_CHECK(err == 0);

    /* chain: jitter in -1..1 (mean about 0), a smooth drift of up to 0.4 px per step, noise */
    int j[N][2], sx[N], sy[N];
    double stx[N], sty[N], rsp[N];
    unsigned r = 12345;
    for (int i = 0; i < N; i++)
        for (int d = 0; d < 2; d++) r = r * 1103515245u + 12345u, j[i][d] = (int)((r >> 16) % 3) - 1;
    for (int i = 0; i < N; i++) {
        double drift = 0.4 * sin(i * 0.05), noise = 0.08 * sin(i * 2.3) * cos(i * 1.7);
        stx[i] = i ? j[i][0] - j[i - 1][0] + drift + noise : 0;
        sty[i] = i ? j[i][1] - j[i - 1][1] - 0.5 * drift - noise : 0;
        rsp[i] = 0.8;
    }
    vp_seg_register_chain(stx, sty, rsp, N, 10, sx, sy);
    /* the anchor (line fit) is one-sided at the ends of the stack: exact from 3 frames in */
    int good = 0, moved = 0;
    for (int i = 3; i < N - 3; i++) {
        good += sx[i] == j[i][0] && sy[i] == j[i][1], moved += j[i][0] || j[i][1];
        if (sx[i] != j[i][0] || sy[i] != j[i][1])
            fprintf(stderr, "  frame %d: (%d, %d), jitter (%d, %d)\n", i, sx[i], sy[i], j[i][0], j[i][1]);
    }
    fprintf(stderr, "chain: %d of %d inner frames exact (%d jittered)\n", good, N - 6, moved);
    VP_CHECK(moved > N / 2);
    VP_CHECK(good == N - 6);
    free(a), free(b), free(c);
    VP_TEST_END();
}
