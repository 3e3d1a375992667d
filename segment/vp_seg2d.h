/* Per-slice segmentation operators on 2D label images (uint16 tissue ids, row-major, w x h):
 * VHP background removal, polygon rasterisation, seeded region growing, clean-up and shape-based
 * interpolation between keyframes. OpenCV implements them in segment/cv/seg2d_bridge.cpp and
 * segment/cv/interpolate_bridge.cpp, except the polygon scanline fill (polygons.c). */
#ifndef VP_SEG2D_H
#define VP_SEG2D_H

#include "vp_api.h"

#include <stdint.h>

#include "vp_error.h"
#include "vp_image_io.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A pixel no method has decided yet ("not annotated" in training labels). */
#define VP_SEG_UNSET ((uint16_t)0xFFFF)

/* Body mask of a VHP-like colour frame (8-bit RGB): 1 where tissue, 0 for the blue gelatin, the
 * black surround and everything outside the gel tray (Kodak grey scale, slice card). The body is
 * the union of the holes of the gel region larger than min_area_px; holes inside the body (air
 * spaces) stay body. */
VP_API vp_status vp_seg_body_mask(const vp_image *rgb, double min_area_px, uint8_t *mask);

/* Rasterises polygons into mask (value 1), even-odd over all rings, so that a ring inside
 * another is a hole. xy holds the rings' vertices (pixel coordinates, x right, y down; the
 * centre of pixel (0,0) is (0,0)), counts[r] the vertex count of ring r. */
VP_API vp_status vp_seg_fill_polygons(uint8_t *mask, int w, int h, const double *xy, const int *counts, int n_rings);

/* Seeded region growing: the 4-connected region around each seed whose CIELAB colour (8-bit
 * OpenCV scaling) lies within tol in each of L, a, b of the seed pixel's colour, after a 5x5
 * median that suppresses noise. mask gets 1 there;
 * pixels where limit is 0 (when limit is non-NULL) are never entered. */
VP_API vp_status vp_seg_region_grow(const vp_image *rgb, const int *seeds_xy, int n_seeds, double tol,
                             const uint8_t *limit, uint8_t *mask);

/* Per-tissue clean-up rule. Radii in pixels (0 = off). */
typedef struct {
    uint16_t id;
    int open_px, close_px; /* morphological opening / closing of the tissue's mask */
    int fill_holes;        /* pixels of other tissues fully enclosed by this one become it */
    int keep_largest;      /* keep only the largest 8-connected component (2D) */
    int min_area_px;       /* components smaller than this are removed (0: use the global one) */
} vp_seg_rule;

typedef struct {
    int min_area_px; /* any component of any tissue smaller than this is removed */
    const vp_seg_rule *rules;
    int n_rules;
} vp_seg_clean;

/* Applies the rules (in order) and then removes small components: removed pixels are filled
 * from the surrounding tissues (vp_seg_fill_unset). Background (id 0) is treated as a
 * tissue, so small islands of background inside the body are closed too. */
VP_API vp_status vp_seg_cleanup(uint16_t *lab, int w, int h, const vp_seg_clean *clean);

/* Shape-based interpolation between keyframes (interpolate_bridge.cpp): the n_between slices
 * between keyframes a and b, slice i at t = (i+1)/(n_between+1), from linearly interpolated
 * signed distances (negative inside), clamped at 64 pixels.
 * - VP_SEG_INTERP_NESTED: of nested boundaries. The tissues are put in order from the outside
 *   in (by the 10th percentile of their pixels' distance to the body's surface in the two
 *   keyframes: skin, fat, skull, CSF, brain); boundary j encloses the tissues from the j-th on
 *   (outer skin, outer skull, inner skull, brain surface, ...), and a pixel takes the innermost
 *   tissue whose boundary encloses it. A shell between two boundaries stays a closed shell whose
 *   thickness goes linearly from one keyframe's to the other's.
 * - VP_SEG_INTERP_PER_TISSUE: of each tissue's own mask (Raya & Udupa 1990, extended to many
 *   labels): each pixel takes the tissue of least distance. A shell thinner than the distance
 *   it moves between the keyframes can break.
 * A tissue or boundary present in one keyframe only shrinks to its centroid in the other.
 * VP_SEG_INTERP_GUIDED is the pipeline's: nested here, then each slice's photograph is
 * classified with the interpolation as its prior (segment/slice.c). */
typedef enum { VP_SEG_INTERP_NESTED = 0, VP_SEG_INTERP_PER_TISSUE = 1, VP_SEG_INTERP_GUIDED = 2 } vp_seg_interp;
VP_API vp_status vp_seg_interpolate(const uint16_t *a, const uint16_t *b, int w, int h, int n_between, vp_seg_interp method,
                             uint16_t **out);

/* Resolves undecided pixels (VP_SEG_UNSET: unsure, removed by clean-up) from their
 * neighbours: each takes the tissue of the nearest decided pixel. */
VP_API vp_status vp_seg_fill_unset(uint16_t *lab, int w, int h);

/* Threads OpenCV may use inside one call (1 while slices are processed in parallel). */
VP_API void vp_seg_set_cv_threads(int n);

#ifdef __cplusplus
}
#endif
#endif
