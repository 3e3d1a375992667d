/* Procedural conductivity models shared by the solver tests and benchmarks: concentric shells
 * of a head-like sphere (scalp, skull, CSF, brain) with an air cavity, in a box with air around.
 * Radii in units of the outer radius, so one model serves several resolutions. */
#ifndef TEST_FD_MODELS_H
#define TEST_FD_MODELS_H

#include <math.h>
#include <stdlib.h>

/* sigma (S/m) for a sphere of n^3 cells (outer radius 0.45 n cells, centred): shells at radius
 * fractions 1, 0.95, 0.89, 0.86 with conductivities skin, 0.01, 2.0, 0.3; an air ellipsoid
 * (sinus) inside the skull-brain region when `cavity`. */
static inline float *vp_test_shell_model(int n, double skin, int cavity)
{
    float *s = malloc(sizeof(float) * (size_t)n * n * n);
    const double c = 0.5 * (n - 1), R = 0.45 * n;
    for (int k = 0; k < n; k++)
        for (int j = 0; j < n; j++)
            for (int i = 0; i < n; i++) {
                double x = (i - c) / R, y = (j - c) / R, z = (k - c) / R, r = sqrt(x * x + y * y + z * z);
                double v = 0;
                if (r <= 1) v = skin;
                if (r <= 0.95) v = 0.01;
                if (r <= 0.89) v = 2.0;
                if (r <= 0.86) v = 0.3;
                if (cavity) {
                    double ex = (x - 0.0) / 0.25, ey = (y - 0.6) / 0.2, ez = (z + 0.1) / 0.15;
                    if (ex * ex + ey * ey + ez * ez <= 1) v = 0;
                }
                s[(size_t)i + (size_t)n * ((size_t)j + (size_t)n * k)] = (float)v;
            }
    return s;
}

/* the conducting cell nearest to the direction (dx,dy,dz) from the centre, on the surface */
static inline size_t vp_test_surface_cell(const float *s, int n, double dx, double dy, double dz)
{
    const double c = 0.5 * (n - 1);
    double norm = sqrt(dx * dx + dy * dy + dz * dz);
    for (double t = 0.5 * n; t >= 0; t -= 0.25) {
        int i = (int)lround(c + t * dx / norm), j = (int)lround(c + t * dy / norm), k = (int)lround(c + t * dz / norm);
        if (i < 0 || j < 0 || k < 0 || i >= n || j >= n || k >= n) continue;
        size_t q = (size_t)i + (size_t)n * ((size_t)j + (size_t)n * k);
        if (s[q] > 0) return q;
    }
    return 0;
}

/* Dirichlet pad: the conducting cells within `rad` cells of the surface cell q0's position and
 * at most 1.5 cells inside the surface; g = 2 sigma A / h per cell */
static inline int vp_test_pad_cells(const float *s, int n, size_t q0, double rad, size_t *cells, int max)
{
    int i0 = (int)(q0 % n), j0 = (int)((q0 / n) % n), k0 = (int)(q0 / ((size_t)n * n));
    const double c = 0.5 * (n - 1), R = 0.45 * n;
    int m = 0;
    for (int k = k0 - (int)rad - 1; k <= k0 + (int)rad + 1; k++)
        for (int j = j0 - (int)rad - 1; j <= j0 + (int)rad + 1; j++)
            for (int i = i0 - (int)rad - 1; i <= i0 + (int)rad + 1; i++) {
                if (i < 0 || j < 0 || k < 0 || i >= n || j >= n || k >= n) continue;
                size_t q = (size_t)i + (size_t)n * ((size_t)j + (size_t)n * k);
                double d2 = (double)(i - i0) * (i - i0) + (double)(j - j0) * (j - j0) + (double)(k - k0) * (k - k0);
                double r = sqrt((i - c) * (i - c) + (j - c) * (j - c) + (k - c) * (k - c));
                if (s[q] > 0 && d2 <= rad * rad && r >= R - 1.5 && m < max) cells[m++] = q;
            }
    return m;
}

#endif
