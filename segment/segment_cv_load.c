/* OpenCV's segmentation operators as the rest of the program (and libvoxphantom.so) sees them:
 * the first call loads libvp_segment_cv.so (segment/vp_segment_cv_module.h) and every call goes
 * through its table, so the commands that segment nothing (info, phantom, a solve, an export)
 * never load OpenCV. A missing module is the one-line error of core/vp_module.h, returned by every
 * function that returns a status (the others need a classifier, which only the module makes). */
#include <pthread.h>
#include <stdio.h>

#include "vp_module.h"
#include "vp_segment_cv_module.h"

VP_MODULE_HOST(segment_cv, VP_SEGMENT_CV_HOST_FUNCS)

/* Loaded once (the slices of a stack call in from many threads); why it failed is kept, since
 * error messages are per thread. */
static pthread_once_t g_once = PTHREAD_ONCE_INIT;
static const vp_segment_cv_table *g_mod;
static char g_why[2048];

static void load(void)
{
    vp_segment_cv_entry entry = (vp_segment_cv_entry)vp_module_entry("segment_cv");
    if (!entry) snprintf(g_why, sizeof g_why, "%s", vp_error_message());
    else if (!(g_mod = entry(&k_host)))
        snprintf(g_why, sizeof g_why, "libvp_segment_cv.so is of another build of voxphantom");
}

static const vp_segment_cv_table *module(void)
{
    pthread_once(&g_once, load);
    if (!g_mod) vp_error_set(VP_ERR_IO, "%s", g_why);
    return g_mod;
}

/* f(params) { return the module's f(args), or VP_ERR_IO when it does not load; } */
#define VP_CV_CALL(f, params, args)                                                                                    \
    vp_status f params                                                                                                 \
    {                                                                                                                  \
        const vp_segment_cv_table *t = module();                                                                       \
        return t ? t->f args : VP_ERR_IO;                                                                              \
    }
/* the same for the functions of a classifier, which exists only when the module is loaded */
#define VP_CV_GET(ret, f, params, args)                                                                                \
    ret f params { return g_mod->f args; }

void vp_seg_set_cv_threads(int n)
{
    const vp_segment_cv_table *t = module();
    if (t) t->vp_seg_set_cv_threads(n);
}

VP_CV_CALL(vp_seg_body_mask, (const vp_image *rgb, double min_area_px, uint8_t *mask), (rgb, min_area_px, mask))
VP_CV_CALL(vp_seg_region_grow,
           (const vp_image *rgb, const int *seeds_xy, int n_seeds, double tol, const uint8_t *limit, uint8_t *mask),
           (rgb, seeds_xy, n_seeds, tol, limit, mask))
VP_CV_CALL(vp_seg_fill_unset, (uint16_t *lab, int w, int h), (lab, w, h))
VP_CV_CALL(vp_seg_cleanup, (uint16_t *lab, int w, int h, const vp_seg_clean *clean), (lab, w, h, clean))
VP_CV_CALL(vp_seg_interpolate,
           (const uint16_t *a, const uint16_t *b, int w, int h, int n_between, vp_seg_interp method, uint16_t **out),
           (a, b, w, h, n_between, method, out))
VP_CV_CALL(vp_seg_phase_shift,
           (const float *ref, const float *img, int w, int h, double *dx, double *dy, double *significance),
           (ref, img, w, h, dx, dy, significance))
VP_CV_CALL(vp_seg_body_centroid, (const uint8_t *rgb, int w, int h, double *area, double *cx, double *cy),
           (rgb, w, h, area, cx, cy))
VP_CV_CALL(vp_classifier_new, (vp_classifier **c), (c))

void vp_classifier_free(vp_classifier *c)
{
    if (c) g_mod->vp_classifier_free(c);
}

VP_CV_GET(vp_status, vp_classifier_add,
          (vp_classifier *c, const vp_image *rgb, const uint16_t *labels, const uint8_t *body, const char *what),
          (c, rgb, labels, body, what))
VP_CV_GET(vp_status, vp_classifier_train, (vp_classifier *c), (c))
VP_CV_GET(vp_status, vp_classifier_set_context, (vp_classifier *c, int px), (c, px))
VP_CV_GET(vp_status, vp_classifier_set_depth, (vp_classifier *c, double mm_per_px), (c, mm_per_px))
VP_CV_GET(int, vp_classifier_n_classes, (const vp_classifier *c), (c))
VP_CV_GET(uint16_t, vp_classifier_class_id, (const vp_classifier *c, int k), (c, k))
VP_CV_GET(int64_t, vp_classifier_class_pixels, (const vp_classifier *c, int k), (c, k))
VP_CV_GET(vp_status, vp_classifier_set_threshold, (vp_classifier *c, uint16_t id, double p), (c, id, p))
VP_CV_GET(vp_status, vp_classifier_apply, (const vp_classifier *c, const vp_image *rgb, const uint8_t *mask, uint16_t *out),
          (c, rgb, mask, out))
VP_CV_GET(vp_status, vp_classifier_apply_prior,
          (const vp_classifier *c, const vp_image *rgb, const uint8_t *mask, const uint16_t *prior, double radius_px,
           double cost_per_px, uint16_t *out),
          (c, rgb, mask, prior, radius_px, cost_per_px, out))
VP_CV_CALL(vp_annot_render, (const vp_annot_state *s, const vp_image *img, vp_image *out), (s, img, out))
