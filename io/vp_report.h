/* Self-contained HTML reports (voxphantom report): a growable page buffer with HTML escaping,
 * images embedded as base64 data URIs, grouped bar charts as inline SVG, and a z-buffer picture
 * of closed tissue surfaces. No scripts, no network: the page opens anywhere. */
#ifndef VP_REPORT_H
#define VP_REPORT_H

#include <stddef.h>
#include <stdint.h>

#include "vp_error.h"
#include "vp_mesh.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    char *s;
    size_t len, cap;
    int oom; /* set once an append failed; vp_html_write then reports it */
} vp_html;

void vp_html_init(vp_html *h);
void vp_html_free(vp_html *h);
/* printf-style append of raw HTML */
void vp_html_printf(vp_html *h, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* append text with & < > " escaped */
void vp_html_text(vp_html *h, const char *text);
/* <img src="data:image/png;base64,..." alt=ALT> of a PNG file; an error names the file when it is
 * missing or not a PNG (the signature is checked, so a broken file never reaches the page). */
vp_status vp_html_img_png(vp_html *h, const char *png_path, const char *alt, const char *style);
/* Writes the page to path through a temporary file and a rename. */
vp_status vp_html_write(const vp_html *h, const char *path);

/* A grouped bar chart: n_groups groups (x labels) of n_series bars, values[g * n_series + s]. */
typedef struct {
    const char *title, *y_label;
    int n_groups, n_series;
    const char *const *groups;
    const char *const *series;
    const char *const *colors; /* n_series CSS colours */
    const double *values;
    int width, height; /* px */
} vp_bar_chart;

void vp_html_bar_chart(vp_html *h, const vp_bar_chart *c);

/* Renders meshes (P in mm) into an RGB8 picture, w x h pixels, with a z-buffer: orthographic
 * view from azimuth az_deg (0 = from the front, +y; 90 = from the patient's right, +x; -90 from
 * the left) and elevation el_deg (up), Lambert shading plus ambient light, each mesh in its colour rgb[3 * i] with
 * opacity alpha[i] (1 = opaque; < 1 is drawn after the opaque ones, blended, without z-write),
 * so inner surfaces show through a translucent skin. rgb_out holds w * h * 3 bytes. */
vp_status vp_mesh_render(const vp_mesh *meshes, int n, const uint8_t *rgb, const double *alpha, double az_deg,
                         double el_deg, int w, int h, uint8_t *rgb_out);

struct cJSON;
/* Reads a JSON file (cJSON); NULL and *st set, with the file named, when it is missing or invalid. */
struct cJSON *vp_report_json_read(const char *path, vp_status *st);

/* The tDCS sections from a sweep folder (sweep.json, the J_ PNGs in fields/CASE/): the |J|/J_in planes of
 * the cases with fields side by side, Table 5.3 with the study's numbers, Fig. 5.10 as bar charts
 * and its numbers. href: the folder as the page links it (relative to the page). */
vp_status vp_report_sweep(vp_html *h, const char *sweep_dir, const char *href);

/* The segmentation overlay of one axial slice k (photo | segmentation over the photo | where it
 * differs from the truth, in red), anterior up, written to png_out. k < 0: of the slices with brain,
 * the one that shows the most tissues (then the most brain) in truth. The grids of seg and truth must be equal. */
vp_status vp_report_overlay(const char *photo_fmt, const char *seg_path, const char *truth_path, int k,
                            const char *png_out, int *k_used);

#ifdef __cplusplus
}
#endif
#endif
