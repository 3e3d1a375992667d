/* Slice-to-slice registration of a cryosection stack: every segmented frame's translation
 * against the previous one by phase correlation (C. D. Kuglin & D. C. Hines, "The phase
 * correlation image alignment method", IEEE Conf. Cybernetics and Society, 1975; OpenCV's
 * cv::phaseCorrelate); the smooth part of the steps (anatomy that changes shape from slice to
 * slice) is removed, so only the slice-to-slice jitter of the photographs is corrected, in whole
 * pixels. */
#ifndef VP_REGISTER_H
#define VP_REGISTER_H

#include "vp_api.h"

#include <stdint.h>

#include "vp_error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Translation of img against ref (both w x h float, row-major): img(x, y) ~ ref(x - dx, y - dy),
 * sub-pixel; *response (may be NULL) is the correlation peak's strength (0..1). */
VP_API vp_status vp_seg_phase_shift(const float *ref, const float *img, int w, int h, double *dx, double *dy,
                             double *response);

/* The registration signal of an 8-bit RGB frame: its grey value (R + G + B) / 3 as float. */
VP_API void vp_seg_register_signal(const uint8_t *rgb, int w, int h, float *out);

/* Correlation peaks weaker than this (a featureless slice) give no step. */
#define VP_REGISTER_MIN_RESPONSE 0.3

/* From the sub-pixel displacements of n frames against their predecessors (step[0] ignored) and
 * their peak strengths, the whole-pixel shift of every frame: each step less its smooth part
 * (the circular mean of the fractional parts over +-window frames: anatomy changing from slice
 * to slice) is rounded, the whole-pixel steps are chained, and the chain less its local
 * straight-line fit over +-window frames (the reference the stack is aligned to) is the shift. */
VP_API void vp_seg_register_chain(const double *step_x, const double *step_y, const double *response, int n, int window,
                           int *sx, int *sy);

/* Shifts an 8-bit RGB frame in place: out(x, y) = in(x + sx, y + sy), edge pixels repeated. */
VP_API vp_status vp_seg_shift_rgb(uint8_t *rgb, int w, int h, int sx, int sy);

/* out(x, y) = in(x + sx, y + sy) for a float image, edge pixels repeated (out != in). */
VP_API void vp_seg_shift_float(const float *in, int w, int h, int sx, int sy, float *out);

#ifdef __cplusplus
}
#endif
#endif
