/* Polygon files: per-slice tissue contours (the scripted form of the study's click-to-trace
 * workflow, main_direct_zoom.m), in pixel or mm coordinates, with holes. JSON:
 *   {"units": "px" | "mm", "spacing_mm": [sx, sy], "image_size": [w, h],
 *    "polygons": [{"tissue": "fat", "slice": "avf1432a", "rings": [[[x, y], ...], [[x, y], ...]]}]}
 * A ring inside another ring is a hole (even-odd). Pixel coordinates: x right, y down, the centre
 * of the top-left pixel is (0, 0). mm: the VHP-F system, origin at the image centre (needs
 * spacing_mm and image_size). "slice" matches the image's base name without extension; "*" or
 * no slice matches every slice. Tissue "outside" (id 0) marks background. */
#ifndef VP_POLYGONS_H
#define VP_POLYGONS_H

#include "vp_api.h"

#include <stdint.h>

#include "vp_error.h"
#include "vp_tissue.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    uint16_t id;
    char slice[128];
    int n_rings;
    int *counts;
    double *xy; /* pixel coordinates of the original image */
} vp_polygon;

typedef struct {
    vp_polygon *items;
    int n;
} vp_polyset;

/* Reads a polygon file; tissue names are looked up in t (an unknown name is an error). */
VP_API vp_status vp_polyset_read(const char *path, const vp_tissue_table *t, vp_polyset *ps);
VP_API void vp_polyset_free(vp_polyset *ps);

/* Paints the polygons of slice `slice` (base name) into lab (w x h, the processed image), in
 * file order, later ones on top. Coordinates map from the original image by the crop offset
 * (cx, cy) and downsampling factor ds. Returns the number of polygons painted in *n_painted. */
VP_API vp_status vp_polyset_paint(const vp_polyset *ps, const char *slice, int cx, int cy, int ds, uint16_t *lab, int w,
                           int h, int *n_painted);

#ifdef __cplusplus
}
#endif
#endif
