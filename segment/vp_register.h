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
/* The model the shifts are found with. The anatomy's own motion (px per slice, sub-pixel)
 * changes from one step to the next by about this much (px): on 1 mm Colin27 sections by
 * 0.02-0.4, up to 0.75 in the last 2 cm below the vertex. A change of x costs |x| / this (the
 * total variation of the anatomy's motion). */
#define VP_REGISTER_ANATOMY_SD 0.1
/* The cost of a change of shift from one frame to the next, per pixel, in the units of the
 * anatomy's cost: only a slight preference for fewer changes. */
#define VP_REGISTER_STEP_COST 0.5
/* The cost of a shift, per pixel and frame, for a stack whose frames do not move (it is divided
 * by (1 + s)^2 for a stack whose shifts spread by s px): it keeps an aligned stack aligned where
 * its anatomy's motion changes fast, and sets the stack's reference (the median frame's place). */
#define VP_REGISTER_REFERENCE 1.0

/* The whole-pixel shift of every one of n frames (aligned(x, y) = frame(x + sx, y + sy)) from the
 * sub-pixel steps of each frame against its predecessor (step[0] ignored) and their
 * significance: the integer shifts j in +-VP_REGISTER_MAX_SHIFT for which the anatomy's own
 * motion, a_k = step_k - (j_k - j_{k-1}), changes least from step to step (the anatomy moves
 * smoothly through the stack, the photographs jump by whole pixels), with the prior costs
 * above: dynamic programming over the pairs (j_{k-1}, j_k), per axis. A frame moved by d px
 * against its neighbours is found when d is more than half a pixel; steps below
 * VP_REGISTER_MIN_SIGNIFICANCE carry no cost (the frames after such a gap keep the stack's
 * reference). A slow drift of the photographs (whole-pixel steps now and then) is corrected
 * too; with drift_window > 0 the shifts less their local straight-line fit over +-drift_window
 * frames are returned instead, which leaves a slow drift alone. */
VP_API vp_status vp_seg_register_solve(const double *step_x, const double *step_y, const double *significance, int n,
                                int drift_window, int *sx, int *sy);

/* Shifts an 8-bit RGB frame in place: out(x, y) = in(x + sx, y + sy), edge pixels repeated. */
VP_API vp_status vp_seg_shift_rgb(uint8_t *rgb, int w, int h, int sx, int sy);

/* out(x, y) = in(x + sx, y + sy) for a float image, edge pixels repeated (out != in). */
VP_API void vp_seg_shift_float(const float *in, int w, int h, int sx, int sy, float *out);

#ifdef __cplusplus
}
#endif
#endif
