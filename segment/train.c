/* Training the colour classifier from the configuration's annotated slices: label images or
 * polygons over stack slices or separate images, cropped and downsampled like the stack. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "seg_internal.h"
#include "vp_log.h"
#include "vp_seg2d.h"

/* The stack's file whose base name is `slice`, or NULL. */
static const char *stack_slice(const vp_stack *s, const char *slice)
{
    char nm[256];
    for (int i = 0; i < s->n; i++)
        if (strcmp(vp_seg_base_name(s->files[i].path, nm, sizeof nm), slice) == 0) return s->files[i].path;
    return NULL;
}

vp_status vp_seg_train_classifier(const vp_seg_config *c, const vp_stack *s, const vp_seg_methods *M,
                                  vp_classifier **out)
{
    const vp_seg_geom *g = &M->g;
    *out = NULL;
    if (!c->n_train) return VP_OK;
    vp_classifier *clf;
    vp_status st = vp_classifier_new(&clf);
    if (st) return st;
    int ctx = c->context_mm > 0 ? (int)(c->context_mm / M->pixel_mm + 0.5) | 1 : 0;
    if (ctx && ctx < 5) ctx = 5;
    st = vp_classifier_set_context(clf, ctx > 255 ? 255 : ctx);
    /* the depth prior needs the body's surface: the VHP background removal finds it */
    const int depth = c->depth_prior && c->body_mask;
    if (!st && depth) st = vp_classifier_set_depth(clf, M->pixel_mm);
    if (st) {
        vp_classifier_free(clf);
        return st;
    }
    size_t np = (size_t)g->w * g->h;
    uint8_t *rgb = malloc(3 * np), *body = depth ? malloc(np) : NULL;
    uint16_t *lab = malloc(np * sizeof *lab);
    if (!rgb || !lab || (depth && !body)) st = vp_error_set(VP_ERR_MEM, "training: out of memory");
    for (int t = 0; !st && t < c->n_train; t++) {
        const vp_seg_train *tr = &c->train[t];
        vp_image im, li;
        const char *ipath = tr->image[0] ? tr->image : stack_slice(s, tr->slice);
        if (!ipath) {
            st = vp_error_set(VP_ERR_ARG, "%s: training slice '%s' is not in the stack", c->images, tr->slice);
            break;
        }
        if ((st = vp_image_read(ipath, &im))) break;
        st = vp_seg_frame_rgb(&im, g, ipath, rgb);
        vp_image_free(&im);
        if (st) break;
        for (size_t i = 0; i < np; i++) lab[i] = VP_SEG_UNSET;
        if (tr->labels[0]) {
            if ((st = vp_image_read(tr->labels, &li))) break;
            st = vp_seg_frame_labels(&li, g, tr->labels, &c->tissues, lab);
            vp_image_free(&li);
            if (st) break;
        }
        if (tr->polygons[0]) {
            vp_polyset ps;
            if ((st = vp_polyset_read(tr->polygons, &c->tissues, &ps))) break;
            char nm[256];
            int painted;
            st = vp_polyset_paint(&ps, vp_seg_base_name(ipath, nm, sizeof nm), g->cx, g->cy, g->ds, lab, g->w, g->h, &painted);
            vp_polyset_free(&ps);
            if (!st && !painted)
                st = vp_error_set(VP_ERR_ARG, "%s: no polygon for slice %s", tr->polygons, nm);
            if (st) break;
        }
        vp_image fr = {g->w, g->h, 3, 8, rgb};
        if (body) st = vp_seg_body_mask(&fr, M->body_min_area_px, body);
        if (!st) st = vp_classifier_add(clf, &fr, lab, body, ipath);
    }
    free(rgb), free(lab), free(body);
    if (!st) st = vp_classifier_train(clf);
    for (int i = 0; !st && i < c->n_thresholds; i++) st = vp_classifier_set_threshold(clf, c->thresholds[i].id, c->thresholds[i].p);
    for (int k = 0; !st && k < vp_classifier_n_classes(clf); k++) {
        uint16_t id = vp_classifier_class_id(clf, k);
        if (id && !vp_tissue_table_find_id(&c->tissues, id))
            st = vp_error_set(VP_ERR_ARG, "training: tissue id %u is not in the tissue table", id);
        else
            vp_log_debug("trained tissue %u on %lld pixels", id, (long long)vp_classifier_class_pixels(clf, k));
    }
    if (st) {
        vp_classifier_free(clf);
        return st;
    }
    *out = clf;
    return VP_OK;
}