/* Internal to segment/: the pieces of the pipeline (vp_segment.h) shared between its files.
 * frame.c reads frames at the processed size, plan.c decides which output slice comes from which
 * file and the output grid, slice.c runs the method chain on one slice, train.c trains the
 * classifier, register_stack.c registers the stack, pipeline.c runs it all. Not installed. */
#ifndef VP_SEG_INTERNAL_H
#define VP_SEG_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "vp_classifier.h"
#include "vp_grid.h"
#include "vp_image_io.h"
#include "vp_polygons.h"
#include "vp_segment.h"
#include "vp_stack.h"

/* Frames: original size, crop box, downsampling and the processed size. */
typedef struct {
    int W, H;           /* original frame size */
    int cx, cy, cw, ch; /* crop box */
    int ds, w, h;       /* downsampling and processed size */
} vp_seg_geom;

/* The output slices: which stack file each comes from, which are segmented. */
typedef struct {
    int n;        /* output slices */
    int *file;    /* stack file of output slice m (m in increasing sequence order), -1: missing */
    uint8_t *seg; /* 1: segmented, 0: interpolated */
    int reverse;  /* VHP names: z index k = n - 1 - m (superior up) */
} vp_seg_plan;

/* What segments one slice: the configuration, the trained classifier, the polygons. */
typedef struct {
    const vp_seg_config *c;
    const vp_classifier *clf;
    const vp_polyset *polys; /* sorted by priority (vp_seg_polys_sort) */
    vp_seg_geom g;
    double body_min_area_px;
    double pixel_mm; /* the output's pixel size (mm; x and y alike enough for distances) */
} vp_seg_methods;

/* frame.c */
const char *vp_seg_base_name(const char *path, char *buf, size_t n);
/* The crop box and processed size of the stack's frames (first file probed), checked. */
vp_status vp_seg_geom_setup(const vp_seg_config *c, const char *first, vp_seg_geom *g);
vp_status vp_seg_frame_rgb(const vp_image *in, const vp_seg_geom *g, const char *path, uint8_t *out);
vp_status vp_seg_frame_labels(const vp_image *in, const vp_seg_geom *g, const char *path, const vp_tissue_table *t,
                              uint16_t *out);
vp_status vp_seg_load_frame(const vp_seg_methods *M, const char *path, uint8_t *rgb);

/* plan.c */
vp_status vp_seg_plan_make(const vp_seg_config *c, const vp_stack *s, vp_seg_plan *p, int *gaps_filled);
void vp_seg_plan_free(vp_seg_plan *p);
vp_status vp_seg_plan_grid(const vp_seg_config *c, const vp_stack *s, const vp_seg_plan *p, const vp_seg_geom *g,
                           vp_grid *grid);

/* slice.c: segments one frame, shifted by (sx, sy) whole pixels first (registration); with a
 * prior (the interpolation between keyframes; may be lab itself) the classifier is guided by it
 * (vp_classifier_apply_prior): a tissue is looked for within VP_SEG_GUIDE_MM of where the prior
 * has it, at a cost of VP_SEG_GUIDE_COST_MM per mm away. */
#define VP_SEG_GUIDE_MM 3.0
#define VP_SEG_GUIDE_COST_MM 2.0
vp_status vp_seg_frame_segment(const vp_seg_methods *M, const char *path, int sx, int sy, const uint16_t *prior,
                               uint16_t *lab);
/* Polygons of higher-priority tissues are painted last, so they win overlaps (stable). */
void vp_seg_polys_sort(vp_polyset *ps, const vp_tissue_table *t);

/* train.c: the classifier of the configuration's training slices (NULL when there are none) */
vp_status vp_seg_train_classifier(const vp_seg_config *c, const vp_stack *s, const vp_seg_methods *M,
                                  vp_classifier **out);

/* register_stack.c: the whole-pixel shift of every output slice (0 for missing ones), with the
 * registration's own figures for the report */
vp_status vp_seg_register_stack(const vp_seg_methods *M, const vp_stack *s, const vp_seg_plan *p, int *sx, int *sy);

#endif
