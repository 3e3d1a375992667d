/* The segmentation pipeline: a cryosection stack in, a tissue label volume out. Slices are read,
 * segmented (VHP background removal, the colour classifier, polygons, clean-up) and stored one
 * batch after another on all cores; with keyframes only every k-th slice is segmented and the
 * slices between are filled by shape-based interpolation. Configured from the command line or a
 * JSON file (docs/segmentation.md). */
#ifndef VP_SEGMENT_H
#define VP_SEGMENT_H

#include "vp_api.h"

#include "vp_labels.h"
#include "vp_polygons.h"
#include "vp_seg2d.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    char image[4096];    /* training image, or "" to take the stack's slice named `slice` */
    char slice[128];
    char labels[4096];   /* label image (8/16-bit grey, tissue ids), or "" */
    char polygons[4096]; /* polygon file, or "" */
} vp_seg_train;

typedef struct {
    uint16_t id;
    double p;
} vp_seg_threshold;

/* Seeded region growing on the slices named `slice` ("*": every slice), painted as tissue id. */
#define VP_SEG_MAX_SEEDS 16
typedef struct {
    uint16_t id;
    char slice[128];
    int n_seeds;
    int xy[2 * VP_SEG_MAX_SEEDS]; /* original-image pixels */
    double tol;                   /* CIELAB tolerance per channel (8-bit units) */
} vp_seg_grow;

#define VP_SEG_MAX_GROW 32
#define VP_SEG_MAX_TRAIN 64
#define VP_SEG_MAX_RULES 256

typedef struct {
    /* input */
    char images[4096];
    int step;             /* every step-th image of the stack (1) */
    int downsample;       /* pixel binning factor (1) */
    int crop[4];          /* x, y, w, h in original pixels; w = 0: none */
    double spacing_mm[3]; /* pixel x, pixel y, and slice spacing per sequence step */
    int has_origin;
    double origin_mm[3];  /* centre of voxel (0,0,0); else the VHP-F system */
    char ref_slice[64];   /* z origin of the VHP-F system (avf1152a) */
    char like[4096];      /* copy the output geometry from this label file, or "" */
    int fill_gaps;
    /* methods */
    vp_tissue_table tissues;
    int body_mask;        /* VHP background removal */
    double body_min_area_mm2;
    vp_seg_train train[VP_SEG_MAX_TRAIN];
    int n_train;
    double context_mm;    /* classifier context window (0 = off, the default; else at least 5 px) */
    int depth_prior;      /* classifier depth prior (vp_classifier_set_depth; with body_mask; on) */
    vp_seg_threshold thresholds[VP_SEG_MAX_RULES];
    int n_thresholds;
    char polygons[4096];  /* polygons painted over the result (method 1), or "" */
    vp_seg_grow grow[VP_SEG_MAX_GROW];
    int n_grow;
    vp_seg_rule rules[VP_SEG_MAX_RULES];
    int n_rules;
    int min_area_px;      /* small-component removal of every tissue (2D) */
    int keyframes;        /* segment every k-th slice, interpolate the rest (1: all) */
    vp_seg_interp interpolation; /* between keyframes (guided, the default) */
    int register_slices;  /* align every frame to its predecessor first (0: off, the default) */
    int register_window;  /* drift removal: local straight-line fit over +-window slices (0: none,
                             the drift is corrected) */
    long min_voxels3d;    /* 3D small-component removal (0: off) */
    uint16_t keep3d[VP_SEG_MAX_RULES]; /* tissues keeping only their largest 3D component */
    int n_keep3d;         /* either 3D step holds the whole volume in memory before writing */
    char provenance_cmd[1024];
} vp_seg_config;

VP_API void vp_seg_config_init(vp_seg_config *c);
/* "guided", "nested" or "per-tissue" into *m; -1 for anything else. */
VP_API int vp_seg_interp_parse(const char *name, vp_seg_interp *m);
VP_API void vp_seg_config_free(vp_seg_config *c);
/* Reads a JSON configuration into c (on top of what is set); paths in it are relative to the
 * file's folder. */
VP_API vp_status vp_seg_config_read(const char *path, vp_seg_config *c);

typedef struct {
    int slices_segmented, slices_interpolated, gaps_filled;
    double seconds;
    /* with registration: n_shifts (z index, dx, dy) triples, one per segmented slice, the
     * whole-pixel shift applied (aligned(x, y) = frame(x + dx, y + dy)); free with
     * vp_seg_report_free */
    int n_shifts;
    int *shifts;
} vp_seg_report;
VP_API void vp_seg_report_free(vp_seg_report *r);

/* Runs the pipeline and writes the label volume to out_path (any vp_labels_write format),
 * atomically: on any error nothing is written. */
VP_API vp_status vp_segment_run(const vp_seg_config *c, const char *out_path, vp_seg_report *rep);

/* Per-tissue agreement of a segmentation with a reference on the same grid. */
typedef struct {
    uint16_t id;
    char name[VP_NAME_MAX];
    int64_t n_seg, n_ref, n_both;
    double dice, vol_seg_ml, vol_ref_ml, vol_diff_pct;
} vp_seg_score;

/* Scores every tissue present in either volume (id 0 excluded); *scores is malloc'd. Groups:
 * "name=a+b+c" lines score the union of the named tissues as one. */
VP_API vp_status vp_seg_evaluate(const vp_labels *seg, const vp_labels *ref, const char *const *groups, int n_groups,
                          vp_seg_score **scores, int *n);

#ifdef __cplusplus
}
#endif
#endif
