/* Slice registration (segment/vp_register.h): phase correlation finds known shifts of a textured
 * image, whole and sub-pixel, with its sign convention, on frames of odd and even size, and
 * reports a significant peak for them and an insignificant one for unrelated noise; shifting back
 * restores the image; the solver turns steps made of random whole-pixel shifts of up to 10 px, a
 * slow drift, an anatomy that moves by up to 4 px a slice and noise back into the exact shifts,
 * and leaves the frames of an aligned stack (the same anatomy, no shifts) exactly where they are. */
#include <math.h>
#include <stdlib.h>

#include "vp_register.h"
#include "vp_test.h"

enum { W = 161, H = 121, N = 120 };

/* Smooth value noise (cells of 3 px): a texture that moves with the section. */
static double lattice(int x, int y)
{
    unsigned h = (unsigned)x * 73856093u ^ (unsigned)y * 19349663u;
    h = (h ^ (h >> 13)) * 1274126177u;
    return ((h >> 8) % 1000) / 1000.0;
}

static double value_noise(double x, double y)
{
    double fx = x / 3, fy = y / 3;
    int ix = (int)floor(fx), iy = (int)floor(fy);
    double tx = fx - ix, ty = fy - iy;
    return (lattice(ix, iy) * (1 - tx) + lattice(ix + 1, iy) * tx) * (1 - ty) +
           (lattice(ix, iy + 1) * (1 - tx) + lattice(ix + 1, iy + 1) * tx) * ty;
}

/* textured blobs on a flat background, like a body section in gel, moved by (ox, oy) */
static void section(float *a, int w, int h, double ox, double oy)
{
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            double v = 40, u = x - ox, t = y - oy;
            for (int k = 0; k < 6; k++) {
                double cx = 40 + 15 * k, cy = 30 + 11 * ((k * 5) % 6), r2 = (u - cx) * (u - cx) + (t - cy) * (t - cy);
                v += (60 + 25 * k) * exp(-r2 / (2 * (6.0 + k) * (6.0 + k)));
            }
            v *= 1 + 0.1 * value_noise(u + 100, t + 100); /* texture, moving with the section */
            a[y * w + x] = (float)v;
        }
}

static unsigned rnd(unsigned *s) { return (*s = *s * 1103515245u + 12345u) >> 16; }

static void phase_correlation(int w, int h)
{
    float *a = malloc(sizeof *a * w * h), *b = malloc(sizeof *b * w * h), *c = malloc(sizeof *c * w * h);
    double dx, dy, sg;
    section(a, w, h, 0, 0);
    VP_CHECK_OK(vp_seg_phase_shift(a, a, w, h, &dx, &dy, &sg));
    VP_CHECK_NEAR(dx, 0, 1e-6);
    VP_CHECK_NEAR(dy, 0, 1e-6); /* cv::phaseCorrelate says 0.5 px on odd sizes */
    const double shifts[][2] = {{3, -2}, {1, 0}, {-10, 7}, {0.5, 0.25}, {-2.3, 1.7}};
    for (int i = 0; i < 5; i++) {
        /* b shows a's content moved by s: b(x, y) = a(x - sx, y - sy) */
        section(b, w, h, shifts[i][0], shifts[i][1]);
        VP_CHECK_OK(vp_seg_phase_shift(a, b, w, h, &dx, &dy, &sg));
        fprintf(stderr, "%d x %d: moved (%.2f, %.2f): (%.3f, %.3f) px, significance %.0f\n", w, h, shifts[i][0],
                shifts[i][1], dx, dy, sg);
        VP_CHECK_NEAR(dx, shifts[i][0], 0.1);
        VP_CHECK_NEAR(dy, shifts[i][1], 0.1);
        VP_CHECK(sg > 5 * VP_REGISTER_MIN_SIGNIFICANCE);
    }
    /* aligned(x) = frame(x + d) restores a away from the borders */
    section(b, w, h, -4, 3);
    VP_CHECK_OK(vp_seg_phase_shift(a, b, w, h, &dx, &dy, &sg));
    vp_seg_shift_float(b, w, h, (int)lround(dx), (int)lround(dy), c);
    double err = 0;
    for (int y = 10; y < h - 10; y++)
        for (int x = 10; x < w - 10; x++) err = fmax(err, fabs(c[y * w + x] - a[y * w + x]));
    VP_CHECK(err < 1e-3);
    /* unrelated noise: no significant peak */
    unsigned r = 7;
    for (int i = 0; i < w * h; i++) b[i] = (float)(rnd(&r) % 1000);
    VP_CHECK_OK(vp_seg_phase_shift(a, b, w, h, &dx, &dy, &sg));
    fprintf(stderr, "noise: significance %.1f\n", sg);
    VP_CHECK(sg < VP_REGISTER_MIN_SIGNIFICANCE);
    free(a), free(b), free(c);
}

/* The anatomy's own step (px per slice): still, then growing smoothly to -4 px a slice (the
 * sections of the skull cap towards the vertex), plus estimation noise. */
static double anatomy_step(int i, int axis)
{
    double t = i / (double)(N - 1), noise = 0.06 * sin(i * 2.3 + axis) * cos(i * 1.7);
    return (axis ? -0.3 - 3.7 * t * t * t : 0.1 * sin(6 * t)) + noise;
}

static int cmp_int(const void *a, const void *b) { return *(const int *)a - *(const int *)b; }

static int median_shift(int (*j)[2], int axis)
{
    int v[N];
    for (int i = 0; i < N; i++) v[i] = j[i][axis];
    qsort(v, N, sizeof *v, cmp_int);
    return v[N / 2];
}

static void solver(void)
{
    int j[N][2], sx[N], sy[N];
    vp_seg_reg_step st[N];
    unsigned r = 12345;
    /* random whole-pixel shifts in -10..10 and a drift of 6 px in x over the stack */
    for (int i = 0; i < N; i++)
        for (int d = 0; d < 2; d++) j[i][d] = (int)(rnd(&r) % 21) - 10 + (d ? 0 : (int)lround(6.0 * i / (N - 1)));
    for (int i = 0; i < N; i++) {
        st[i].dx = i ? j[i][0] - j[i - 1][0] + anatomy_step(i, 0) : 0;
        st[i].dy = i ? j[i][1] - j[i - 1][1] + anatomy_step(i, 1) : 0;
        st[i].weight = 1, st[i].centroid = 0;
    }
    VP_CHECK_OK(vp_seg_register_solve(st, N, 0, sx, sy));
    /* shifts are relative: the solution may differ from j by one constant offset, which takes
     * the stack's median frame as the reference (the drift's half in x) */
    int ox = sx[0] - j[0][0], oy = sy[0] - j[0][1], good = 0;
    for (int i = 0; i < N; i++) {
        good += sx[i] - j[i][0] == ox && sy[i] - j[i][1] == oy;
        if (sx[i] - j[i][0] != ox || sy[i] - j[i][1] != oy)
            fprintf(stderr, "  frame %d: (%d, %d), shifted by (%d, %d)\n", i, sx[i], sy[i], j[i][0], j[i][1]);
    }
    fprintf(stderr, "solver: %d of %d frames exact (offset %d, %d)\n", good, N, ox, oy);
    VP_CHECK(good == N);
    int mx = median_shift(j, 0), my = median_shift(j, 1);
    VP_CHECK(abs(ox + mx) <= 1 && abs(oy + my) <= 1);

    /* aligned: the same anatomy, no shifts at all */
    for (int i = 0; i < N; i++) st[i].dx = i ? anatomy_step(i, 0) : 0, st[i].dy = i ? anatomy_step(i, 1) : 0;
    VP_CHECK_OK(vp_seg_register_solve(st, N, 0, sx, sy));
    int moved = 0;
    for (int i = 0; i < N; i++) moved += sx[i] || sy[i];
    fprintf(stderr, "aligned: %d of %d frames moved\n", moved, N);
    VP_CHECK(moved == 0);

    /* a single frame moved by 2 px among aligned ones, and an insignificant step that carries no
     * information: the frame is found, the rest stays */
    for (int i = 0; i < N; i++) j[i][0] = j[i][1] = 0;
    j[40][0] = 2, j[41][1] = -3;
    for (int i = 0; i < N; i++) {
        st[i].dx = i ? j[i][0] - j[i - 1][0] + anatomy_step(i, 0) : 0;
        st[i].dy = i ? j[i][1] - j[i - 1][1] + anatomy_step(i, 1) : 0;
        st[i].weight = i != 80;
    }
    st[80].dx = 17, st[80].dy = -9; /* a wild step, but insignificant */
    VP_CHECK_OK(vp_seg_register_solve(st, N, 0, sx, sy));
    good = 0;
    for (int i = 0; i < N; i++) good += sx[i] == j[i][0] && sy[i] == j[i][1];
    fprintf(stderr, "one frame moved: %d of %d frames exact\n", good, N);
    VP_CHECK(good == N);
}

int main(void)
{
    phase_correlation(W, H);
    phase_correlation(W + 1, H + 1);
    solver();
    VP_TEST_END();
}
