/* The entry of libvp_segment_cv.so (segment/vp_segment_cv_module.h): segment_cv_v1 takes the
 * program's table and returns the module's. The program's functions the OpenCV code calls are
 * defined here as calls through the program's table (core/vp_module_host.h); the module's version
 * script keeps them, like everything but segment_cv_v1, local to the module. */
#include "vp_segment_cv_module.h"

VP_MODULE_ENTRY(segment_cv, VP_SEGMENT_CV_MODULE_FUNCS)

VP_FORWARD_VOID(vp_image_init, (vp_image *img), (img))
VP_FORWARD(vp_status, vp_image_alloc, (vp_image *img, int w, int h, int channels, int bits), (img, w, h, channels, bits))
VP_FORWARD_VOID(vp_image_free, (vp_image *img), (img))
VP_FORWARD_VOID(vp_annot_image_to_screen, (const vp_annot_view *v, double ux, double uy, double *sx, double *sy),
                (v, ux, uy, sx, sy))
VP_FORWARD(int, vp_annot_on_image, (const vp_annot_state *s, int k), (s, k))
VP_FORWARD_VOID(vp_annot_status, (const vp_annot_state *s, char *buf, size_t n), (s, buf, n))
VP_FORWARD_VOID(vp_annot_tissue_rgb, (const vp_annot_state *s, uint16_t id, uint8_t rgb[3]), (s, id, rgb))
