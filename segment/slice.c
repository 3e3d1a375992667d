/* The method chain on one slice: registration shift, VHP background removal, the colour
 * classifier (guided by the interpolation between keyframes on the slices between them),
 * region growing, polygons, clean-up (docs/segmentation.md, Methods). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "seg_internal.h"
#include "vp_register.h"
#include "vp_seg2d.h"

/* The classifier, guided by the prior when there is one (a copy: prior may be lab). */
static vp_status classify(const vp_seg_methods *M, const vp_image *fr, const uint8_t *mask, const uint16_t *prior,
                          uint16_t *lab)
{
    if (!prior) return vp_classifier_apply(M->clf, fr, mask, lab);
    size_t np = (size_t)fr->w * fr->h;
    uint16_t *p = malloc(np * sizeof *p);
    if (!p) return vp_error_set(VP_ERR_MEM, "guided interpolation: out of memory");
    memcpy(p, prior, np * sizeof *p);
    double r = VP_SEG_GUIDE_MM / M->pixel_mm;
    vp_status st = vp_classifier_apply_prior(M->clf, fr, mask, p, r < 1 ? 1 : r > 30 ? 30 : r,
                                             VP_SEG_GUIDE_COST_MM * M->pixel_mm, lab);
    free(p);
    return st;
}

vp_status vp_seg_frame_segment(const vp_seg_methods *M, const char *path, int sx, int sy, const uint16_t *prior,
                               uint16_t *lab)
{
    const vp_seg_geom *g = &M->g;
    vp_status st = VP_OK;
    size_t np = (size_t)g->w * g->h;
    uint8_t *rgb = malloc(3 * np), *mask = M->c->body_mask ? malloc(np) : NULL;
    if (!rgb || (M->c->body_mask && !mask)) st = vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    if (!st) st = vp_seg_load_frame(M, path, rgb);
    if (!st) st = vp_seg_shift_rgb(rgb, g->w, g->h, sx, sy);
    vp_image fr = {g->w, g->h, 3, 8, rgb};
    if (!st && mask) st = vp_seg_body_mask(&fr, M->body_min_area_px, mask);
    if (!st) {
        if (M->clf) st = classify(M, &fr, mask, prior, lab);
        else if (mask)
            for (size_t i = 0; i < np; i++) lab[i] = 0;
        else memset(lab, 0, np * sizeof *lab);
    }
    for (int q = 0; !st && q < M->c->n_grow; q++) {
        const vp_seg_grow *gr = &M->c->grow[q];
        char nm[256];
        if (strcmp(gr->slice, "*") != 0 && strcmp(gr->slice, vp_seg_base_name(path, nm, sizeof nm)) != 0) continue;
        int xy[2 * VP_SEG_MAX_SEEDS];
        for (int i = 0; i < gr->n_seeds; i++) {
            xy[2 * i] = (gr->xy[2 * i] - g->cx) / g->ds;
            xy[2 * i + 1] = (gr->xy[2 * i + 1] - g->cy) / g->ds;
        }
        uint8_t *gm = calloc(np, 1);
        if (!gm) st = vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
        else st = vp_seg_region_grow(&fr, xy, gr->n_seeds, gr->tol, mask, gm);
        for (size_t i = 0; !st && i < np; i++)
            if (gm[i]) lab[i] = gr->id;
        free(gm);
    }
    if (!st && M->polys) {
        char nm[256];
        int painted;
        st = vp_polyset_paint(M->polys, vp_seg_base_name(path, nm, sizeof nm), g->cx, g->cy, g->ds, lab, g->w, g->h, &painted);
    }
    if (!st) {
        vp_seg_clean cl = {M->c->min_area_px, M->c->rules, M->c->n_rules};
        st = vp_seg_cleanup(lab, g->w, g->h, &cl);
    }
    if (!st && mask)
        for (size_t i = 0; i < np; i++)
            if (!mask[i]) lab[i] = 0;
    free(rgb), free(mask);
    return st;
}

static int polygon_priority(const vp_polygon *p, const vp_tissue_table *t)
{
    const vp_tissue *r = p->id ? vp_tissue_table_find_id(t, p->id) : NULL;
    return r ? r->priority : -1000000;
}

void vp_seg_polys_sort(vp_polyset *ps, const vp_tissue_table *t)
{
    /* insertion sort: stable, and polygon files are short */
    for (int i = 1; i < ps->n; i++)
        for (int j = i; j > 0 && polygon_priority(&ps->items[j - 1], t) > polygon_priority(&ps->items[j], t); j--) {
            vp_polygon tmp = ps->items[j];
            ps->items[j] = ps->items[j - 1], ps->items[j - 1] = tmp;
        }
}
