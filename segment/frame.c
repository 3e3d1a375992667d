/* Frames of a stack at the processed size: crop and box-average downsampling of colour frames,
 * label images taken at each block's centre, and the checks that every frame fits the first. */
#include <stdio.h>
#include <string.h>

#include "seg_internal.h"

const char *vp_seg_base_name(const char *path, char *buf, size_t n)
{
    const char *b = strrchr(path, '/');
    b = b ? b + 1 : path;
    snprintf(buf, n, "%s", b);
    char *dot = strrchr(buf, '.');
    if (dot) *dot = '\0';
    return buf;
}

vp_status vp_seg_geom_setup(const vp_seg_config *c, const char *first, vp_seg_geom *g)
{
    int ch;
    vp_status st = vp_image_probe(first, &g->W, &g->H, &ch);
    if (st) return st;
    g->cx = c->crop[2] ? c->crop[0] : 0, g->cy = c->crop[2] ? c->crop[1] : 0;
    g->cw = c->crop[2] ? c->crop[2] : g->W, g->ch = c->crop[2] ? c->crop[3] : g->H;
    if (g->cx < 0 || g->cy < 0 || g->cw <= 0 || g->ch <= 0 || g->cx + g->cw > g->W || g->cy + g->ch > g->H)
        return vp_error_set(VP_ERR_ARG, "--crop %d,%d,%d,%d: outside the %d x %d frames", g->cx, g->cy, g->cw, g->ch,
                            g->W, g->H);
    g->ds = c->downsample, g->w = g->cw / g->ds, g->h = g->ch / g->ds;
    if (g->w < 1 || g->h < 1) return vp_error_set(VP_ERR_ARG, "--downsample %d: larger than the frame", g->ds);
    return VP_OK;
}

/* Crop + box-average downsampling of an RGB frame into out (w x h x 3, 8-bit). */
vp_status vp_seg_frame_rgb(const vp_image *in, const vp_seg_geom *g, const char *path, uint8_t *out)
{
    if (in->w != g->W || in->h != g->H)
        return vp_error_set(VP_ERR_FORMAT, "%s: %d x %d pixels, but the stack's frames are %d x %d", path, in->w, in->h,
                            g->W, g->H);
    if (in->channels != 3)
        return vp_error_set(VP_ERR_FORMAT, "%s: a grey image; colour (RGB) is needed to segment", path);
    const int ds = g->ds;
    if (ds == 1 && in->bits == 8) {
        /* the common case, full resolution: a crop is a row copy */
        for (int y = 0; y < g->h; y++)
            memcpy(out + (size_t)3 * g->w * y, (const uint8_t *)in->data + 3 * ((size_t)(g->cy + y) * g->W + g->cx),
                   (size_t)3 * g->w);
        return VP_OK;
    }
    for (int y = 0; y < g->h; y++)
        for (int x = 0; x < g->w; x++)
            for (int c = 0; c < 3; c++) {
                unsigned sum = 0;
                for (int v = 0; v < ds; v++) {
                    size_t row = (size_t)(g->cy + y * ds + v) * g->W;
                    for (int u = 0; u < ds; u++) {
                        size_t i = 3 * (row + (size_t)(g->cx + x * ds + u)) + c;
                        sum += in->bits == 8 ? ((const uint8_t *)in->data)[i] : ((const uint16_t *)in->data)[i] >> 8;
                    }
                }
                out[3 * ((size_t)y * g->w + x) + c] = (uint8_t)((sum + ds * ds / 2) / (ds * ds));
            }
    return VP_OK;
}

/* A label image (grey, 8/16-bit ids) cropped and downsampled by taking each block's centre. */
vp_status vp_seg_frame_labels(const vp_image *in, const vp_seg_geom *g, const char *path, const vp_tissue_table *t,
                              uint16_t *out)
{
    if (in->w != g->W || in->h != g->H)
        return vp_error_set(VP_ERR_FORMAT, "%s: %d x %d pixels, but the frames are %d x %d", path, in->w, in->h, g->W, g->H);
    if (in->channels != 1) return vp_error_set(VP_ERR_FORMAT, "%s: a label image must be grey (tissue ids)", path);
    for (int y = 0; y < g->h; y++)
        for (int x = 0; x < g->w; x++) {
            size_t i = (size_t)(g->cy + y * g->ds + g->ds / 2) * g->W + (size_t)(g->cx + x * g->ds + g->ds / 2);
            uint16_t v = in->bits == 8 ? ((const uint8_t *)in->data)[i] : ((const uint16_t *)in->data)[i];
            if (v && v != VP_SEG_UNSET && !vp_tissue_table_find_id(t, v))
                return vp_error_set(VP_ERR_FORMAT, "%s: pixel (%zu, %zu) has id %u, not in the tissue table", path,
                                    i % g->W, i / g->W, v);
            out[(size_t)y * g->w + x] = v;
        }
    return VP_OK;
}

/* Reads one frame at the processed size (crop, downsampling) into rgb (w x h x 3). */
vp_status vp_seg_load_frame(const vp_seg_methods *M, const char *path, uint8_t *rgb)
{
    const vp_seg_geom *g = &M->g;
    vp_image im;
    vp_status st = vp_image_read(path, &im);
    if (st) return st;
    size_t np = (size_t)g->w * g->h;
    int needs_colour = M->clf || M->c->body_mask || M->c->register_slices;
    if (!needs_colour && im.channels != 3) {
        /* polygons only: colour is not needed; any frame is fine */
        if (im.w != g->W || im.h != g->H)
            st = vp_error_set(VP_ERR_FORMAT, "%s: %d x %d pixels, but the stack's frames are %d x %d", path, im.w, im.h,
                              g->W, g->H);
        memset(rgb, 0, 3 * np);
    } else {
        st = vp_seg_frame_rgb(&im, g, path, rgb);
    }
    vp_image_free(&im);
    return st;
}
