/* Synthetic cryosections: renders axial slices of a label volume as VHP-like colour photographs
 * (blue gelatin around the body, a colour per tissue with texture and noise, a smooth
 * illumination gradient, optional slice-to-slice jitter), with the ground truth of every slice.
 * The test bed of the segmentation methods (docs/segmentation.md). */
#ifndef VP_CRYOSIM_H
#define VP_CRYOSIM_H

#include "vp_api.h"

#include <stdint.h>

#include "vp_labels.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    double noise;     /* standard deviation of the per-pixel noise, 8-bit units (default 6) */
    double jitter_px; /* slices are shifted by whole pixels, uniformly in [-jitter, +jitter] */
    double drift_px;  /* plus a slow drift: (D k / (nz - 1), D / 2 sin(pi k / (nz - 1))), rounded */
    double texture;   /* relative amplitude of the tissue texture (default 0.04) */
    double texture_cell_px; /* size of the texture's cells (default 5 pixels) */
    double gradient;  /* relative illumination change across the frame (default 0.06) */
    uint64_t seed;
    /* photograph colours: the r g b of this table's row of each tissue id (NULL: the built-in
     * VHP-like colours of vp_cryosim_tissue_rgb); tissues missing from it take the built-in */
    const vp_tissue_table *palette;
    uint8_t gel[3];   /* the gelatin's colour (default 40, 130, 192) */
} vp_cryosim_opts;

VP_API void vp_cryosim_defaults(vp_cryosim_opts *o);

/* The photograph colour of a tissue: a VHP-like colour by name (skin, fat, muscle, bones, brain,
 * ...), else the table's display colour moved away from blue (blue is the gelatin). */
VP_API void vp_cryosim_tissue_rgb(const vp_tissue *t, uint8_t rgb[3]);

/* The whole-pixel shift of slice k of nz: the photograph shows the anatomy moved by (dx, dy). */
VP_API void vp_cryosim_jitter(const vp_cryosim_opts *o, int k, int nz, int *dx, int *dy);

/* Renders slice k (z index) of v: rgb gets nx * ny * 3 bytes (row j of the image is y index j),
 * truth the nx * ny tissue ids actually shown (after jitter). Thread-safe. */
VP_API vp_status vp_cryosim_slice(const vp_labels *v, int k, const vp_cryosim_opts *o, uint8_t *rgb, uint16_t *truth);

#ifdef __cplusplus
}
#endif
#endif
