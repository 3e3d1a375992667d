/* Slice registration, the stack-level part (vp_register.h): the registration signal, the
 * whole-pixel shifts of the photographs that make the anatomy's own motion smoothest (dynamic
 * programming over the steps between consecutive frames), and shifting frames. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "vp_register.h"

void vp_seg_register_signal(const uint8_t *rgb, int w, int h, float *out)
{
    size_t n = (size_t)w * h;
    for (size_t i = 0; i < n; i++) out[i] = (float)(rgb[3 * i] + rgb[3 * i + 1] + rgb[3 * i + 2]) * (1.0f / 3.0f);
}

/* The cost of a change of the anatomy's share between consecutive steps (x px): its size in
 * units of VP_REGISTER_ANATOMY_SD, capped at 8 px so that one odd pair of sections does not pull
 * the shifts of all the others. Linear (the total variation of the anatomy's motion), so that
 * one sudden change of the anatomy's motion (a structure that begins) costs what it costs
 * whether it is taken at once or spread over a run of shifted frames. */
static double rho(double x)
{
    double a = fabs(x) < 8 ? fabs(x) : 8;
    return a / VP_REGISTER_ANATOMY_SD;
}

/* The cost of the shift pair (j_{k-1}, j_k) = (p - R, q - R) at frame k on its own: the priors on
 * the shifts, in the stack's scale ps, and for a centroid step of weight c1 (0 otherwise) the size
 * of its anatomy motion s - (q - p). */
static double prior(int p, int q, int R, double ps, double s, double c1)
{
    double a = c1 > 0 ? c1 * fabs(s - (q - p)) / VP_REGISTER_CENTROID_SD : 0;
    return ps * (VP_REGISTER_REFERENCE * abs(q - R) + VP_REGISTER_STEP_COST * abs(q - p)) + a;
}

/* One axis: the integer shifts j[0..n) in -R..R that make the anatomy's share a_k = s_k - (j_k -
 * j_{k-1}) smoothest, by dynamic programming over the states (j_{k-1}, j_k): V(p, q) is the least
 * cost of frames 0..k with j_{k-1} = p - R, j_k = q - R; back[k - 2](p, q) the j_{k-2} it took.
 * wt[k] is step k's weight, c1[k] its centroid weight (0 for phase correlation). */
static void solve_axis(const double *s, const double *wt, const double *c1, int n, int R, double ps, int *j, double *V,
                       double *Vn, uint8_t *back)
{
    const int S = 2 * R + 1;
    const size_t SS = (size_t)S * S;
    for (int p = 0; p < S; p++)
        for (int q = 0; q < S; q++) V[p * S + q] = ps * VP_REGISTER_REFERENCE * abs(p - R) + prior(p, q, R, ps, s[1], c1[1]);
    for (int k = 2; k < n; k++) {
        /* a_k - a_{k-1} = (s_k - s_{k-1}) - (j_k - 2 j_{k-1} + j_{k-2}) */
        const double c = wt[k] < wt[k - 1] ? wt[k] : wt[k - 1], ds = s[k] - s[k - 1];
        uint8_t *bk = back + SS * (size_t)(k - 2);
        for (int p = 0; p < S; p++)
            for (int q = 0; q < S; q++) {
                double best = 1e300;
                int arg = 0;
                const double base = ds - (q - 2 * p);
                for (int r = 0; r < S; r++) {
                    double v = V[r * S + p] + c * rho(base - r);
                    if (v < best) best = v, arg = r;
                }
                Vn[p * S + q] = best + prior(p, q, R, ps, s[k], c1[k]);
                bk[p * S + q] = (uint8_t)arg;
            }
        memcpy(V, Vn, SS * sizeof *V);
    }
    size_t best = 0;
    for (size_t i = 1; i < SS; i++)
        if (V[i] < V[best]) best = i;
    int p = (int)(best / S), q = (int)(best % S);
    j[n - 1] = q - R, j[n - 2] = p - R;
    for (int k = n - 1; k >= 2; k--) {
        int r = back[SS * (size_t)(k - 2) + (size_t)p * S + q];
        j[k - 2] = r - R;
        q = p, p = r;
    }
}

static int cmp_int(const void *a, const void *b) { return *(const int *)a - *(const int *)b; }

/* The median distance of the shifts from their median, over the frames with a weight. */
static double spread(const int *j, const double *wt, int n, int *tmp)
{
    int m = 0;
    for (int i = 0; i < n; i++)
        if (wt[i] > 0) tmp[m++] = j[i];
    if (!m) return 0;
    qsort(tmp, (size_t)m, sizeof *tmp, cmp_int);
    int med = tmp[m / 2], q = 0;
    for (int i = 0; i < n; i++)
        if (wt[i] > 0) tmp[q++] = abs(j[i] - med);
    qsort(tmp, (size_t)q, sizeof *tmp, cmp_int);
    return tmp[q / 2];
}

/* Local straight-line fit of p over +-window around i, its value at i. */
static double line_fit(const int *p, int n, int i, int window)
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

vp_status vp_seg_register_solve(const vp_seg_reg_step *step, int n, int drift_window, int *sx, int *sy)
{
    for (int i = 0; i < n; i++) sx[i] = sy[i] = 0;
    if (n < 3) return VP_OK; /* two frames: a shift cannot be told from the anatomy */
    const int R = VP_REGISTER_MAX_SHIFT, S = 2 * R + 1;
    const size_t SS = (size_t)S * S;
    double *V = malloc(SS * sizeof *V), *Vn = malloc(SS * sizeof *Vn);
    uint8_t *back = malloc(SS * (size_t)(n - 2));
    double *wt = malloc((size_t)n * sizeof *wt), *c1 = malloc((size_t)n * sizeof *c1);
    double *sa = malloc((size_t)n * sizeof *sa);
    int *t = malloc((size_t)n * sizeof *t);
    if (!V || !Vn || !back || !wt || !c1 || !sa || !t) {
        free(V), free(Vn), free(back), free(wt), free(c1), free(sa), free(t);
        return vp_error_set(VP_ERR_MEM, "registration: out of memory (%d frames)", n);
    }
    for (int i = 0; i < n; i++) {
        wt[i] = i > 0 && step[i].weight > 0 ? (step[i].weight < 1 ? step[i].weight : 1) : 0;
        c1[i] = step[i].centroid ? wt[i] : 0;
    }
    /* The priors on the shifts (their size and their changes) say how far and how often the
     * photographs move: learnt from the stack (empirical Bayes). A first pass with weak ones
     * measures the shifts' spread; the second scales them by 1 / (1 + spread)^2: strong for a
     * stack that is aligned or nearly (a smooth if fast change of the anatomy's motion stays the
     * anatomy's), weak for one whose every frame jumps (the shifts are then what the data say,
     * also where a step weighs little, as at the tips of the sections towards the vertex). */
    for (int axis = 0; axis < 2; axis++) {
        for (int i = 0; i < n; i++) sa[i] = axis ? step[i].dy : step[i].dx;
        int *j = axis ? sy : sx;
        solve_axis(sa, wt, c1, n, R, 0.01, j, V, Vn, back);
        double sp = spread(j, wt, n, t);
        solve_axis(sa, wt, c1, n, R, 1 / ((1 + sp) * (1 + sp)), j, V, Vn, back);
    }
    for (int axis = 0; drift_window > 0 && axis < 2; axis++) {
        int *j = axis ? sy : sx;
        for (int i = 0; i < n; i++) t[i] = (int)lround(j[i] - line_fit(j, n, i, drift_window));
        memcpy(j, t, (size_t)n * sizeof *t);
    }
    free(V), free(Vn), free(back), free(wt), free(c1), free(sa), free(t);
    return VP_OK;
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
