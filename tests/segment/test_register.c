/* Slice registration (segment/vp_register.h): phase correlation finds known shifts of a textured
 * image, whole and sub-pixel, with its sign convention, on frames of odd and even size, and
 * reports a significant peak for them and an insignificant one for unrelated noise; shifting back
 * restores the image; the solver turns steps made of random whole-pixel shifts of up to 10 px, a
 * slow drift, an anatomy that moves by up to 4 px a slice and noise back into the exact shifts,
 * and leaves the frames of an aligned stack (the same anatomy, no shifts) exactly where they are;
 * with the body's centroid steps of a skull cap (the anatomy motion measured on the Colin27
 * sections below the vertex) at the end of the stack, the same. The body's centroid: area and
 * centroid of a tissue ellipse on noisy gel with an illumination gradient, nothing on gel alone. */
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

/* The anatomy's own motion (px per slice) of the centroid steps between the 31 small sections of
 * the cryosim Colin27 stack below the vertex (under half the largest section; measured against
 * cryosim's known shifts), and their weights (tips weigh less): x is still (the head is
 * symmetric), y moves back by up to 0.7 px a slice and turns over the last 5 sections. */
static const double cap_x[] = {-0.01, 0.07, 0.04,  -0.01, -0.01, 0.03, 0.01,  -0.02, 0.07, -0.04, 0.05,
                               -0.03, -0.03, 0.06, 0.02, 0.05,  -0.03, 0.08,  0.10, 0.02,  0.10, 0.11,
                               -0.01, 0.17,  -0.06, -0.15, 0.23, 0.10,  -0.06, -0.37, 0.95};
static const double cap_y[] = {-0.15, -0.16, -0.12, -0.21, -0.24, -0.19, -0.21, -0.30, -0.19, -0.31, -0.38,
                               -0.31, -0.41, -0.46, -0.42, -0.53, -0.50, -0.53, -0.73, -0.63, -0.44, -0.30,
                               -0.05, -0.51, -0.21, -0.56, 0.05,  0.37,  0.10,  -0.03, -0.03};
static const double cap_w[] = {1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1,
                               0.97, 0.79, 0.61, 0.44, 0.25, 0.05};
enum { NP = 40, NC = sizeof cap_x / sizeof *cap_x, NE = 6, NS = NP + NC + NE };

/* A stack that ends in a skull cap: NP frames registered by phase correlation, NC by their
 * body's centroid, NE without a body (wild steps of weight 0); shifted by j (NULL: aligned). */
static void cap_steps(const int (*j)[2], unsigned *r, vp_seg_reg_step *st)
{
    for (int i = 0; i < NS; i++) {
        double ax, ay, w = 1;
        int c = 0;
        if (i < NP) ax = 0.1 * sin(6.0 * i / NS), ay = -0.3 * i / NS + 0.06 * sin(i * 2.3) * cos(i * 1.7);
        else if (i < NP + NC) ax = cap_x[i - NP], ay = cap_y[i - NP], w = cap_w[i - NP], c = 1;
        else ax = (int)(rnd(r) % 41) - 20, ay = (int)(rnd(r) % 41) - 20, w = 0;
        st[i].dx = i ? (j ? j[i][0] - j[i - 1][0] : 0) + ax : 0;
        st[i].dy = i ? (j ? j[i][1] - j[i - 1][1] : 0) + ay : 0;
        st[i].weight = i ? w : 0, st[i].centroid = c;
    }
}

static void solver_cap(void)
{
    int j[NS][2], sx[NS], sy[NS];
    vp_seg_reg_step st[NS];
    for (unsigned seed = 1; seed <= 8; seed++) {
        unsigned r = seed * 7919u;
        for (int i = 0; i < NS; i++)
            for (int d = 0; d < 2; d++) j[i][d] = (int)(rnd(&r) % 21) - 10 + (d ? 0 : (int)lround(6.0 * i / NS));
        cap_steps(j, &r, st);
        VP_CHECK_OK(vp_seg_register_solve(st, NS, 0, sx, sy));
        int ox = sx[0] - j[0][0], oy = sy[0] - j[0][1], exact = 0, near = 0;
        for (int i = 0; i < NP + NC; i++) {
            int e = abs(sx[i] - j[i][0] - ox) > abs(sy[i] - j[i][1] - oy) ? abs(sx[i] - j[i][0] - ox)
                                                                          : abs(sy[i] - j[i][1] - oy);
            exact += e == 0, near += e <= 1;
        }
        fprintf(stderr, "skull cap, seed %u: %d of %d frames with a body exact, %d within 1 px\n", seed, exact,
                NP + NC, near);
        /* the tip's centroid moves by 0.95 px: a pixel either way is what it can say */
        VP_CHECK(near == NP + NC && exact >= NP + NC - 1);
    }
    unsigned r = 99;
    cap_steps(NULL, &r, st);
    VP_CHECK_OK(vp_seg_register_solve(st, NS, 0, sx, sy));
    int moved = 0;
    for (int i = 0; i < NS; i++) moved += sx[i] || sy[i];
    fprintf(stderr, "skull cap, aligned: %d of %d frames moved\n", moved, NS);
    VP_CHECK(moved == 0);
}

/* A tissue ellipse (centre 70.3, 52.6; semi-axes 23 and 14 px) on gel with noise and a gradient. */
static void body_centroid(void)
{
    uint8_t *rgb = malloc(3 * W * H);
    unsigned r = 5;
    double area, cx, cy;
    for (int pass = 0; pass < 2; pass++) {
        long inside = 0, grown = 0; /* the ellipse, and the ellipse 2 px larger all round */
        for (int y = 0; y < H; y++)
            for (int x = 0; x < W; x++) {
                double u = (x - 70.3) / 23, v = (y - 52.6) / 14, light = 0.95 + 0.1 * x / W;
                double ug = (x - 70.3) / 25, vg = (y - 52.6) / 16;
                int in = pass && u * u + v * v <= 1;
                const double col[2][3] = {{40, 130, 192}, {200, 150, 120}};
                inside += in, grown += ug * ug + vg * vg <= 1;
                for (int c = 0; c < 3; c++) {
                    double val = col[in][c] * light + ((int)(rnd(&r) % 25) - 12);
                    rgb[3 * (y * W + x) + c] = (uint8_t)(val < 0 ? 0 : val > 255 ? 255 : val);
                }
            }
        VP_CHECK_OK(vp_seg_body_centroid(rgb, W, H, &area, &cx, &cy));
        fprintf(stderr, "body: %.0f px (ellipse %ld), centroid (%.2f, %.2f)\n", area, inside, cx, cy);
        if (!pass) {
            VP_CHECK(area == 0); /* gel alone: no body */
            continue;
        }
        /* the 5 x 5 mean spreads the contrast: the body is found a pixel or so larger */
        VP_CHECK(area >= inside && area <= grown);
        VP_CHECK_NEAR(cx, 70.3, 0.2);
        VP_CHECK_NEAR(cy, 52.6, 0.2);
    }
    free(rgb);
}

int main(void)
{
    phase_correlation(W, H);
    phase_correlation(W + 1, H + 1);
    solver();
    solver_cap();
    body_centroid();
    VP_TEST_END();
}
