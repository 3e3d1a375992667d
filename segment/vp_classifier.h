/* Supervised colour classifier for cryosection slices: a quadratic discriminant over 7 features
 * per pixel: CIELAB of the pixel, CIELAB of its 3x3 mean and the 5x5 standard deviation of
 * lightness (local texture); optionally 3 more, CIELAB of the mean over a context window, which
 * separates tissues of similar colour but different texture at a larger scale (the lung and the
 * muscle of a VHP frame) but blurs small structures. Each tissue is a mixture of two Gaussians:
 * its own look (window features over its own annotated pixels only) and its look next to other
 * tissues (the plain features of its pixels near another tissue). Trained from annotated slices
 * (label images or rasterised polygons), applied slice by slice; a pixel whose posterior is below
 * its tissue's confidence threshold is left undecided and later resolved by its neighbours. */
#ifndef VP_CLASSIFIER_H
#define VP_CLASSIFIER_H

#include "vp_api.h"

#include <stdint.h>

#include "vp_error.h"
#include "vp_image_io.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct vp_classifier vp_classifier;

#define VP_CLASSIFIER_FEATURES 10
#define VP_CLASSIFIER_MAX_CLASSES 256

VP_API vp_status vp_classifier_new(vp_classifier **c);
VP_API void vp_classifier_free(vp_classifier *c);

/* Side of the context window in pixels (odd, 3..255; 0 = no context features, the default);
 * call before adding training slices (it drops the pixels added so far). */
VP_API vp_status vp_classifier_set_context(vp_classifier *c, int px);

/* The depth prior (mm_per_px > 0; 0 = off, the default): each tissue also learns how deep under
 * the body's surface it lies, as a histogram of the distances (mm) of its training pixels to
 * the border of the body mask, and every pixel's score gets -log P(its depth | tissue) (with a
 * floor, so that colour decides where it is clear). Skin and grey matter, skull and white
 * matter can look alike; they are never at the same depth. The body is the mask given to
 * vp_classifier_add and vp_classifier_apply (without one, no depth term). Call before adding
 * training slices (it drops the pixels added so far). */
VP_API vp_status vp_classifier_set_depth(vp_classifier *c, double mm_per_px);

/* Adds the pixels of one annotated slice: labels[i] is the tissue id of pixel i (0 = outside,
 * VP_SEG_UNSET = not annotated, ignored); body is the slice's body mask (needed with the depth
 * prior, else may be NULL). `what` names the slice in errors. */
VP_API vp_status vp_classifier_add(vp_classifier *c, const vp_image *rgb, const uint16_t *labels, const uint8_t *body,
                            const char *what);
/* Fits the per-tissue Gaussians; a tissue with fewer than 20 training pixels is left out (with a
 * warning); fails when none is left. */
VP_API vp_status vp_classifier_train(vp_classifier *c);

VP_API int vp_classifier_n_classes(const vp_classifier *c);
VP_API uint16_t vp_classifier_class_id(const vp_classifier *c, int k);
VP_API int64_t vp_classifier_class_pixels(const vp_classifier *c, int k);
/* Confidence threshold (posterior probability, 0..1) of one tissue; default 0. */
VP_API vp_status vp_classifier_set_threshold(vp_classifier *c, uint16_t id, double p);

/* Classifies the pixels where mask is non-zero (all when mask is NULL); others get 0. Pixels
 * below their threshold get VP_SEG_UNSET. Thread-safe for concurrent calls after training. */
VP_API vp_status vp_classifier_apply(const vp_classifier *c, const vp_image *rgb, const uint8_t *mask, uint16_t *out);

/* Classifies like vp_classifier_apply, guided by a prior label image (the shape-based
 * interpolation between two keyframes): each pixel takes, of the tissues the prior puts within
 * radius_px of it (0 < radius < 31), the one of least cost, its score under the tissue's
 * Gaussians (the negative log-likelihood) plus cost_per_px times the distance to the tissue in
 * the prior. Pixels the prior gives a tissue the classifier was not trained on keep it;
 * thresholds are not used. prior and out must not overlap. */
VP_API vp_status vp_classifier_apply_prior(const vp_classifier *c, const vp_image *rgb, const uint8_t *mask,
                                    const uint16_t *prior, double radius_px, double cost_per_px, uint16_t *out);

#ifdef __cplusplus
}
#endif
#endif
