/* Registration of a whole stack before anything is segmented (docs/segmentation.md, method 7):
 * every frame present (also those between keyframes: neighbouring slices differ least) is
 * phase-correlated with the previous one, or where the pair's sections are small its body's
 * centroid is compared, and vp_seg_register_solve turns these steps into whole-pixel shifts.
 * Each frame is read once more than without registration. */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "seg_internal.h"
#include "vp_log.h"
#include "vp_register.h"

typedef struct {
    const vp_seg_methods *M;
    const vp_stack *s;
    const vp_seg_plan *p;
    int *frame; /* output slice of each present frame */
    int ns;     /* present frames */
    int C;      /* frames per chunk */
    float **sig;
    uint8_t **rgb;          /* C + 1 buffers each */
    double *area, *cx, *cy; /* the body of every present frame (vp_seg_body_centroid) */
    char msg[1024];
} reg_ctx;

/* The first error of a parallel loop (its message kept; the loop's other iterations skip). */
static void keep_error(reg_ctx *R, vp_status *bad, vp_status r)
{
    if (!r) return;
#pragma omp critical(vp_seg_reg_err)
    if (!*bad) *bad = r, snprintf(R->msg, sizeof R->msg, "%s", vp_error_message());
}

/* Loads present frames lo..hi into sig[q0 ..] and measures their bodies (in parallel). */
static vp_status load_signals(reg_ctx *R, int lo, int hi, int q0)
{
    const vp_seg_geom *g = &R->M->g;
    vp_status bad = VP_OK;
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = lo; i <= hi; i++) {
        if (bad) continue;
        int q = q0 + i - lo;
        vp_status r = vp_seg_load_frame(R->M, R->s->files[R->p->file[R->frame[i]]].path, R->rgb[q]);
        if (!r) vp_seg_register_signal(R->rgb[q], g->w, g->h, R->sig[q]);
        if (!r) r = vp_seg_body_centroid(R->rgb[q], g->w, g->h, &R->area[i], &R->cx[i], &R->cy[i]);
        keep_error(R, &bad, r);
    }
    return bad ? vp_error_set(bad, "%s", R->msg) : VP_OK;
}

/* Phase-correlation steps of every present frame against its predecessor (sub-pixel), their
 * significance, and every frame's body. */
static vp_status steps(reg_ctx *R, double *stx, double *sty, double *sg)
{
    const vp_seg_geom *g = &R->M->g;
    vp_status st = VP_OK;
    /* sig[0] holds the frame before the chunk; sig[1..C] the chunk's frames */
    for (int i0 = 0; !st && i0 < R->ns; i0 += R->C) {
        int nc = R->ns - i0 < R->C ? R->ns - i0 : R->C;
        if ((st = load_signals(R, i0, i0 + nc - 1, 1))) break;
        vp_status bad = VP_OK;
#pragma omp parallel for schedule(dynamic, 1)
        for (int q = 0; q < nc; q++) {
            int i = i0 + q;
            double dx = 0, dy = 0, s = 0;
            if (i) keep_error(R, &bad, vp_seg_phase_shift(R->sig[q], R->sig[q + 1], g->w, g->h, &dx, &dy, &s));
            stx[i] = dx, sty[i] = dy, sg[i] = s;
            vp_log_debug("registration: phase correlation %d: (%.2f, %.2f) px, significance %.1f", i, dx, dy, s);
        }
        if (bad) st = vp_error_set(bad, "%s", R->msg);
        float *t = R->sig[0];
        R->sig[0] = R->sig[nc], R->sig[nc] = t;
    }
    return st;
}

/* The frame buffers of a registration: C + 1 frames (signal and colour). */
static vp_status alloc_buffers(reg_ctx *R, size_t np)
{
    R->sig = calloc((size_t)R->C + 1, sizeof *R->sig), R->rgb = calloc((size_t)R->C + 1, sizeof *R->rgb);
    if (!R->sig || !R->rgb) return vp_error_set(VP_ERR_MEM, "registration: out of memory");
    for (int i = 0; i <= R->C; i++)
        if (!(R->sig[i] = malloc(np * sizeof **R->sig)) || !(R->rgb[i] = malloc(3 * np)))
            return vp_error_set(VP_ERR_MEM, "registration: out of memory");
    return VP_OK;
}

static void free_buffers(reg_ctx *R)
{
    for (int i = 0; i <= R->C; i++) {
        if (R->sig) free(R->sig[i]);
        if (R->rgb) free(R->rgb[i]);
    }
    free(R->sig), free(R->rgb);
}

/* The steps the shifts are solved from: phase correlation where both sections are large (a
 * significant peak counts fully, any other nothing), the body's centroid where one is small
 * (VP_REGISTER_SMALL_SECTION), weighed down for tips (VP_REGISTER_TIP_SECTION), nothing where a
 * frame shows no body. */
static void choose_steps(const reg_ctx *R, const double *stx, const double *sty, const double *sg,
                         vp_seg_reg_step *st)
{
    double top = 0;
    for (int i = 0; i < R->ns; i++) top = R->area[i] > top ? R->area[i] : top;
    int nc = 0;
    for (int i = 0; i < R->ns; i++) {
        double a = i ? (R->area[i] < R->area[i - 1] ? R->area[i] : R->area[i - 1]) : 0;
        vp_seg_reg_step *t = &st[i];
        if (i && a > 0 && a < VP_REGISTER_SMALL_SECTION * top) {
            t->dx = R->cx[i] - R->cx[i - 1], t->dy = R->cy[i] - R->cy[i - 1], t->centroid = 1, nc++;
            t->weight = a < VP_REGISTER_TIP_SECTION * top ? a / (VP_REGISTER_TIP_SECTION * top) : 1;
        } else {
            t->dx = stx[i], t->dy = sty[i], t->centroid = 0;
            t->weight = i && sg[i] >= VP_REGISTER_MIN_SIGNIFICANCE;
        }
        vp_log_debug("registration: step %d: (%.2f, %.2f) px by %s, weight %.2f (body %.0f px)", i, t->dx, t->dy,
                     t->centroid ? "centroid" : "phase correlation", t->weight, R->area[i]);
    }
    vp_log_debug("registration: %d of %d step(s) by the body's centroid (small sections)", nc, R->ns - 1);
}

vp_status vp_seg_register_stack(const vp_seg_methods *M, const vp_stack *s, const vp_seg_plan *p, int *sx, int *sy)
{
    const vp_seg_geom *g = &M->g;
    reg_ctx R = {.M = M, .s = s, .p = p, .C = 2 * omp_get_max_threads()};
    const size_t n = (size_t)p->n;
    R.frame = malloc(n * sizeof *R.frame);
    int *cx = malloc(n * sizeof *cx), *cy = malloc(n * sizeof *cy);
    double *stx = calloc(n, sizeof *stx), *sty = calloc(n, sizeof *sty), *sg = calloc(n, sizeof *sg);
    R.area = calloc(n, sizeof *R.area), R.cx = calloc(n, sizeof *R.cx), R.cy = calloc(n, sizeof *R.cy);
    vp_seg_reg_step *step = calloc(n, sizeof *step);
    vp_status st = (R.frame && cx && cy && stx && sty && sg && R.area && R.cx && R.cy && step)
                       ? alloc_buffers(&R, (size_t)g->w * g->h)
                       : vp_error_set(VP_ERR_MEM, "registration: out of memory");
    for (int m = 0; !st && m < p->n; m++)
        if (p->file[m] >= 0) R.frame[R.ns++] = m;
    if (!st) st = steps(&R, stx, sty, sg);
    if (!st) choose_steps(&R, stx, sty, sg, step);
    if (!st) st = vp_seg_register_solve(step, R.ns, M->c->register_window, cx, cy);
    if (!st) {
        for (int m = 0; m < p->n; m++) sx[m] = sy[m] = 0;
        for (int i = 0; i < R.ns; i++) sx[R.frame[i]] = cx[i], sy[R.frame[i]] = cy[i];
    }
    free_buffers(&R);
    free(R.frame), free(cx), free(cy), free(stx), free(sty), free(sg), free(R.area), free(R.cx), free(R.cy), free(step);
    return st;
}
