/* Slice-to-slice registration of a cryosection stack: every frame's translation against the
 * previous one by phase correlation (C. D. Kuglin & D. C. Hines, "The phase correlation image
 * alignment method", IEEE Conf. Cybernetics and Society, 1975; on OpenCV's DFT); the smooth part
 * of the steps (anatomy that changes shape from slice to slice) is removed, and only significant
 * shifts are applied, so that an aligned stack stays as it is and the slice-to-slice jitter and
 * drift of the photographs are corrected, in whole pixels. */
#ifndef VP_REGISTER_H
#define VP_REGISTER_H

#include "vp_api.h"

#include <stdint.h>

#include "vp_error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Translation of img against ref (both w x h float, row-major): img(x, y) ~ ref(x - dx, y - dy),
 * sub-pixel; *significance (may be NULL) is the correlation peak against the noise of the rest
 * of the correlation surface (peak-to-sidelobe ratio: its height above the surface's mean, in
 * standard deviations of the surface away from the peak). */
VP_API vp_status vp_seg_phase_shift(const float *ref, const float *img, int w, int h, double *dx, double *dy,
                             double *significance);

/* The registration signal of an 8-bit RGB frame: its grey value (R + G + B) / 3 as float. */
VP_API void vp_seg_register_signal(const uint8_t *rgb, int w, int h, float *out);

/* A step whose peak is less significant than this (a featureless slice, or two sections too
 * different to match) says nothing about the shifts: consecutive 1 mm Colin27 sections rendered
 * by cryosim give 40-150, the last few mm below the vertex under 20. */
#define VP_REGISTER_MIN_SIGNIFICANCE 20.0
/* Shifts are looked for within +-this many pixels of the stack's reference. */
#define VP_REGISTER_MAX_SHIFT 24
/* The body in a frame: the pixels whose colour, averaged over 5 x 5, lies farther from the
 * background's (the median colour of the frame's border: gel, or whatever surrounds the body)
 * than VP_REGISTER_BODY_CONTRAST (8-bit units) and than 4 times the border's own median distance
 * (its noise and illumination gradient). *area gets its pixel count, (*cx, *cy) its centroid
 * (0 when it is empty). On small sections (the skull cap towards the vertex) the centroid says
 * more about a frame's shift than its phase correlation with the neighbour, whose peak follows
 * the one side of a shrinking section that matches best. */
VP_API vp_status vp_seg_body_centroid(const uint8_t *rgb, int w, int h, double *area, double *cx, double *cy);
#define VP_REGISTER_BODY_CONTRAST 30.0

/* A frame pair whose smaller body is under this share of the stack's largest is registered by
 * the step of the body's centroid instead of phase correlation (the Colin27 head: consecutive
 * sections of the skull cap phase-correlate with an apparent motion of 2-5 px a slice in y, their
 * centroids move by under 1 px). */
#define VP_REGISTER_SMALL_SECTION 0.5
/* A centroid step's weight grows with the pair's smaller body up to this share of the largest
 * (and is 1 above it): the last few sections below the vertex are tips whose centroid jumps. */
#define VP_REGISTER_TIP_SECTION 0.1

/* The model the shifts are found with. The anatomy's own motion (px per slice, sub-pixel)
 * changes from one step to the next by about this much (px): on 1 mm Colin27 sections by
 * 0.02-0.4, up to 0.75 in the last 2 cm below the vertex. A change of x costs |x| / this (the
 * total variation of the anatomy's motion). */
#define VP_REGISTER_ANATOMY_SD 0.1
/* A centroid step's anatomy motion is itself small (a section's centroid moves by under 0.8 px
 * a slice on 1 mm Colin27 sections, by 0.2-0.7 px in y on the skull cap): its size x costs
 * |x| / this besides. Without it a turn of the centroid's motion by about half a pixel near the
 * end of the stack is taken for a run of shifts that grows by a pixel a frame. */
#define VP_REGISTER_CENTROID_SD 0.3
/* The cost of a change of shift from one frame to the next, per pixel, in the units of the
 * anatomy's cost, for a stack whose frames do not move (divided by (1 + s)^2 like the next): only
 * a slight preference for fewer changes. */
#define VP_REGISTER_STEP_COST 0.5
/* The cost of a shift, per pixel and frame, for a stack whose frames do not move (it is divided
 * by (1 + s)^2 for a stack whose shifts spread by s px): it keeps an aligned stack aligned where
 * its anatomy's motion changes fast, and sets the stack's reference (the median frame's place). */
#define VP_REGISTER_REFERENCE 1.0

/* What the registration knows of frame k against frame k - 1. */
typedef struct {
    double dx, dy; /* the step (px): img(x, y) ~ ref(x - dx, y - dy) */
    double weight; /* how much it says, 0 (nothing: an insignificant peak, no body) to 1 */
    int centroid;  /* 1: the body's centroid step (its anatomy motion is small itself), 0: phase
                    * correlation (only the change of its anatomy motion is small) */
} vp_seg_reg_step;

/* The whole-pixel shift of every one of n frames (aligned(x, y) = frame(x + sx, y + sy)) from the
 * steps of each frame against its predecessor (step[0] ignored): the integer shifts j in
 * +-VP_REGISTER_MAX_SHIFT for which the anatomy's own motion, a_k = step_k - (j_k - j_{k-1}),
 * changes least from step to step (the anatomy moves smoothly through the stack, the
 * photographs jump by whole pixels), with the prior costs above: dynamic programming over the
 * pairs (j_{k-1}, j_k), per axis. A frame moved by d px against its neighbours is found when d is
 * more than half a pixel; steps of weight 0 carry no cost (the frames after such a gap keep the
 * stack's reference). A slow drift of the photographs (whole-pixel steps now and then) is
 * corrected too; with drift_window > 0 the shifts less their local straight-line fit over
 * +-drift_window frames are returned instead, which leaves a slow drift alone. */
VP_API vp_status vp_seg_register_solve(const vp_seg_reg_step *step, int n, int drift_window, int *sx, int *sy);

/* Shifts an 8-bit RGB frame in place: out(x, y) = in(x + sx, y + sy), edge pixels repeated. */
VP_API vp_status vp_seg_shift_rgb(uint8_t *rgb, int w, int h, int sx, int sy);

/* out(x, y) = in(x + sx, y + sy) for a float image, edge pixels repeated (out != in). */
VP_API void vp_seg_shift_float(const float *in, int w, int h, int sx, int sy, float *out);

#ifdef __cplusplus
}
#endif
#endif
