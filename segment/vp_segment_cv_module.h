/* OpenCV's core and imgproc as a module (core/vp_module.h): libvp_segment_cv.so holds every
 * file that uses them (segment/cv/: the per-slice operators of vp_seg2d.h, the classifier, the
 * slice registration's phase correlation and centroids, the annotate picture vp_annot_render)
 * and segment/cv/segment_cv_module.c, so that only segmentation, training, registration and
 * annotate load OpenCV and the ~20 libraries behind it (LAPACK, BLAS, gfortran, GLX, X11).
 * segment/segment_cv_load.c loads it on the first call and implements those functions for the
 * rest of the program (and libvoxphantom.so's users) through its table. The annotate window's own
 * module (segment/vp_annot_window_module.h, HighGUI) is separate and links OpenCV itself.
 *
 * As with the PETSc module (fd_solver/vp_petsc_module.h), the module calls the program back (the
 * images, the annotate state): the program hands it the table VP_SEGMENT_CV_HOST_FUNCS, and
 * segment_cv_module.c defines each of them in the module as a call through it. A function the
 * module starts to call must be added there: the module is linked with --no-undefined, so a
 * missing one is a link error. */
#ifndef VP_SEGMENT_CV_MODULE_H
#define VP_SEGMENT_CV_MODULE_H

#include "vp_annotate.h"
#include "vp_classifier.h"
#include "vp_log.h"
#include "vp_module_host.h"
#include "vp_register.h"
#include "vp_seg2d.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The program's functions the module calls (besides vp_error_set and vp_log, which cross as
 * formatted text). */
#define VP_SEGMENT_CV_HOST_FUNCS(X)                                                                                     \
    X(vp_image_init) X(vp_image_alloc) X(vp_image_free) X(vp_annot_image_to_screen) X(vp_annot_on_image)              \
    X(vp_annot_status) X(vp_annot_tissue_rgb)

/* The module's functions the program calls. */
#define VP_SEGMENT_CV_MODULE_FUNCS(X)                                                                                   \
    X(vp_seg_set_cv_threads) X(vp_seg_body_mask) X(vp_seg_region_grow) X(vp_seg_fill_unset) X(vp_seg_cleanup)         \
    X(vp_seg_interpolate) X(vp_seg_phase_shift) X(vp_seg_body_centroid) X(vp_classifier_new) X(vp_classifier_free)    \
    X(vp_classifier_add) X(vp_classifier_train) X(vp_classifier_set_context) X(vp_classifier_set_depth)               \
    X(vp_classifier_n_classes) X(vp_classifier_class_id) X(vp_classifier_class_pixels) X(vp_classifier_set_threshold) \
    X(vp_classifier_apply) X(vp_classifier_apply_prior) X(vp_annot_render)

/* vp_segment_cv_host, vp_segment_cv_table and the entry's type vp_segment_cv_entry, found by
 * name: "segment_cv" -> segment_cv_v1 */
VP_MODULE_TABLES(segment_cv, VP_SEGMENT_CV_HOST_FUNCS, VP_SEGMENT_CV_MODULE_FUNCS)

#ifdef __cplusplus
}
#endif
#endif
