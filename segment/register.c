/* Slice registration, the stack-level part (vp_register.h): the registration signal, chaining
 * sub-pixel steps into whole-pixel shifts with local-fit drift removal, and shifting frames. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "vp_register.h"

void vp_seg_register_signal(const uint8_t *rgb, int w, int h, float *out)
{
    size_t n = (size_t)w * h;
    for (size_t i = 0; i < n; i++) out[i] = (float)(rgb[3 * i] + rgb[3 * i + 1] + rgb[3 * i + 2]) * (1.0f / 3.0f);
}

/* The smooth sub-pixel part of the steps around frame i: the circular mean of their fractional
 * parts over +-window frames (the jitter steps are whole pixels, so they drop out). */
static double smooth_part(const double *d, const double *resp, int n, int i, int window)
{
    double c = 0, sn = 0;
    for (int j = (i - window < 1 ? 1 : i - window); j <= i + window && j < n; j++) {
        if (!(resp[j] >= VP_REGISTER_MIN_RESPONSE)) continue;
        c += cos(6.283185307179586 * d[j]), sn += sin(6.283185307179586 * d[j]);
    }
    return c == 0 && sn == 0 ? 0 : atan2(sn, c) / 6.283185307179586;
}

/* Local straight-line fit of p over +-window around i, its value at i. */
static double line_fit(const double *p, int n, int i, int window)
{
    int a = i - window < 0 ? 0 : i - window, b = i + window >= n ? n - 1 : i + window;
    double m = b - a + 1, sj = 0, sjj = 0, sp = 0, sjp = 0;
    for (int j = a; j <= b; j++) {
        double t = j - i;
        sj += t, sjj += t * t, sp += p[j], sjp += t * p[j];
    }
    double den = m * sjj - sj * sj;
    return den > 0 ? (sp * sjj - sj * sjp) / den : p[i];
}

void vp_seg_register_chain(const double *step_x, const double *step_y, const double *response, int n, int window,
                           int *sx, int *sy)
{
    double *px = malloc((size_t)n * sizeof *px), *py = malloc((size_t)n * sizeof *py);
    if (!px || !py) {
        /* no memory for the fit (n is the slice count: tiny): leave the frames as they are */
        for (int i = 0; i < n; i++) sx[i] = sy[i] = 0;
        free(px), free(py);
        return;
    }
    /* Whole-pixel steps (after taking off the smooth part), chained without the sub-pixel noise
     * of each estimate; a weak correlation peak (featureless slice) counts as no step. */
    for (int i = 0; i < n; i++) {
        double ox = 0, oy = 0;
        if (i && response[i] >= VP_REGISTER_MIN_RESPONSE) {
            ox = (double)lround(step_x[i] - smooth_part(step_x, response, n, i, window));
            oy = (double)lround(step_y[i] - smooth_part(step_y, response, n, i, window));
        }
        px[i] = i ? px[i - 1] + ox : 0;
        py[i] = i ? py[i - 1] + oy : 0;
    }
    for (int i = 0; i < n; i++) {
        sx[i] = (int)lround(px[i] - line_fit(px, n, i, window));
        sy[i] = (int)lround(py[i] - line_fit(py, n, i, window));
    }
    free(px), free(py);
}

void vp_seg_shift_float(const float *in, int w, int h, int sx, int sy, float *out)
{
    for (int y = 0; y < h; y++) {
        int v = y + sy < 0 ? 0 : y + sy >= h ? h - 1 : y + sy;
        const float *src = in + (size_t)w * v;
        float *dst = out + (size_t)w * y;
        for (int x = 0; x < w; x++) dst[x] = src[x + sx < 0 ? 0 : x + sx >= w ? w - 1 : x + sx];
    }
}

vp_status vp_seg_shift_rgb(uint8_t *rgb, int w, int h, int sx, int sy)
{
    if (!sx && !sy) return VP_OK;
    size_t row = (size_t)3 * w;
    uint8_t *tmp = malloc(row * h);
    if (!tmp) return vp_error_set(VP_ERR_MEM, "registration: out of memory");
    memcpy(tmp, rgb, row * h);
    for (int y = 0; y < h; y++) {
        int v = y + sy < 0 ? 0 : y + sy >= h ? h - 1 : y + sy;
        const uint8_t *src = tmp + row * v;
        uint8_t *dst = rgb + row * y;
        for (int x = 0; x < w; x++) {
            int u = x + sx < 0 ? 0 : x + sx >= w ? w - 1 : x + sx;
            memcpy(dst + 3 * x, src + 3 * u, 3);
        }
    }
    free(tmp);
    return VP_OK;
}
