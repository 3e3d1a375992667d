/* Registration of a whole stack before anything is segmented (docs/segmentation.md, method 7):
 * every frame present (also those between keyframes: neighbouring slices differ least) is
 * phase-correlated with the previous one, and vp_seg_register_solve turns the significant steps
 * into whole-pixel shifts. Each frame is read once more than without registration. */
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
    uint8_t **rgb; /* C + 1 buffers each */
    char msg[1024];
} reg_ctx;

/* The first error of a parallel loop (its message kept; the loop's other iterations skip). */
static void keep_error(reg_ctx *R, vp_status *bad, vp_status r)
{
    if (!r) return;
#pragma omp critical(vp_seg_reg_err)
    if (!*bad) *bad = r, snprintf(R->msg, sizeof R->msg, "%s", vp_error_message());
}

/* Loads present frames lo..hi into sig[q0 ..] (in parallel). */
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
        keep_error(R, &bad, r);
    }
    return bad ? vp_error_set(bad, "%s", R->msg) : VP_OK;
}

/* Steps of every present frame against its predecessor (sub-pixel) and their significance. */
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
            vp_log_debug("registration: step %d: (%.2f, %.2f) px, significance %.1f", i, dx, dy, s);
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

vp_status vp_seg_register_stack(const vp_seg_methods *M, const vp_stack *s, const vp_seg_plan *p, int *sx, int *sy)
{
    const vp_seg_geom *g = &M->g;
    reg_ctx R = {.M = M, .s = s, .p = p, .C = 2 * omp_get_max_threads()};
    const size_t n = (size_t)p->n;
    R.frame = malloc(n * sizeof *R.frame);
    int *cx = malloc(n * sizeof *cx), *cy = malloc(n * sizeof *cy);
    double *stx = calloc(n, sizeof *stx), *sty = calloc(n, sizeof *sty), *sg = calloc(n, sizeof *sg);
    vp_status st = (R.frame && cx && cy && stx && sty && sg) ? alloc_buffers(&R, (size_t)g->w * g->h)
                                                             : vp_error_set(VP_ERR_MEM, "registration: out of memory");
    for (int m = 0; !st && m < p->n; m++)
        if (p->file[m] >= 0) R.frame[R.ns++] = m;
    if (!st) st = steps(&R, stx, sty, sg);
    if (!st) st = vp_seg_register_solve(stx, sty, sg, R.ns, M->c->register_window, cx, cy);
    if (!st) {
        for (int m = 0; m < p->n; m++) sx[m] = sy[m] = 0;
        for (int i = 0; i < R.ns; i++) sx[R.frame[i]] = cx[i], sy[R.frame[i]] = cy[i];
    }
    free_buffers(&R);
    free(R.frame), free(cx), free(cy), free(stx), free(sty), free(sg);
    return st;
}
