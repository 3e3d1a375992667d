/* The JSON segmentation configuration (cJSON): input, geometry, methods per tissue, clean-up and
 * keyframes in one file; the schema is documented in docs/segmentation.md. */
#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_labels_io.h"
#include "vp_segment.h"

static void rel_path(char *dst, size_t n, const char *dir, const char *p)
{
    if (p[0] == '/' || !dir[0]) snprintf(dst, n, "%s", p);
    else snprintf(dst, n, "%s/%s", dir, p);
}

static const cJSON *item(const cJSON *o, const char *k) { return cJSON_GetObjectItemCaseSensitive(o, k); }

static vp_status tissue_id(const vp_seg_config *c, const char *path, const char *name, uint16_t *id)
{
    const vp_tissue *t = vp_tissue_table_find_name(&c->tissues, name);
    if (!t) return vp_error_set(VP_ERR_FORMAT, "%s: unknown tissue '%s' (not in the tissue table)", path, name);
    *id = t->id;
    return VP_OK;
}

static vp_status numbers(const cJSON *a, const char *path, const char *key, double *out, int n)
{
    if (!cJSON_IsArray(a) || cJSON_GetArraySize(a) != n)
        return vp_error_set(VP_ERR_FORMAT, "%s: \"%s\" must be an array of %d numbers", path, key, n);
    for (int i = 0; i < n; i++) {
        const cJSON *v = cJSON_GetArrayItem(a, i);
        if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble))
            return vp_error_set(VP_ERR_FORMAT, "%s: \"%s\" must be an array of %d finite numbers", path, key, n);
        out[i] = v->valuedouble;
    }
    return VP_OK;
}

static vp_status parse(const cJSON *r, const char *path, const char *dir, vp_seg_config *c)
{
    vp_status st = VP_OK;
    const cJSON *v;
    double d[4];
    if ((v = item(r, "tissues"))) {
        if (!cJSON_IsString(v)) return vp_error_set(VP_ERR_FORMAT, "%s: \"tissues\" must be a TSV path", path);
        char p[4096];
        rel_path(p, sizeof p, dir, v->valuestring);
        vp_tissue_table_free(&c->tissues);
        if ((st = vp_tissue_table_read_tsv(p, &c->tissues))) return st;
    }
    if ((v = item(r, "images")) && cJSON_IsString(v)) rel_path(c->images, sizeof c->images, dir, v->valuestring);
    if ((v = item(r, "step")) && cJSON_IsNumber(v)) c->step = v->valueint;
    if ((v = item(r, "downsample")) && cJSON_IsNumber(v)) c->downsample = v->valueint;
    if ((v = item(r, "keyframes")) && cJSON_IsNumber(v)) c->keyframes = v->valueint;
    if ((v = item(r, "interpolate"))) {
        if (!cJSON_IsString(v) || vp_seg_interp_parse(v->valuestring, &c->interpolation))
            return vp_error_set(VP_ERR_FORMAT, "%s: \"interpolate\" must be \"guided\", \"nested\" or \"per-tissue\"", path);
    }
    if ((v = item(r, "fill_gaps"))) c->fill_gaps = cJSON_IsTrue(v);
    if ((v = item(r, "register"))) c->register_slices = cJSON_IsTrue(v);
    if ((v = item(r, "register_window")) && cJSON_IsNumber(v)) c->register_window = v->valueint;
    if ((v = item(r, "crop"))) {
        if ((st = numbers(v, path, "crop", d, 4))) return st;
        for (int i = 0; i < 4; i++) {
            if (!(fabs(d[i]) < 2147483647.0)) /* the cast would be undefined */
                return vp_error_set(VP_ERR_FORMAT, "%s: \"crop\" value %g is out of range", path, d[i]);
            c->crop[i] = (int)d[i];
        }
    }
    if ((v = item(r, "spacing_mm")) && (st = numbers(v, path, "spacing_mm", c->spacing_mm, 3))) return st;
    if ((v = item(r, "origin_mm"))) {
        if ((st = numbers(v, path, "origin_mm", c->origin_mm, 3))) return st;
        c->has_origin = 1;
    }
    if ((v = item(r, "reference_slice")) && cJSON_IsString(v)) snprintf(c->ref_slice, sizeof c->ref_slice, "%s", v->valuestring);
    if ((v = item(r, "background"))) {
        const cJSON *w;
        c->body_mask = cJSON_IsTrue(item(v, "vhp")) || cJSON_IsTrue(v);
        if ((w = item(v, "min_area_mm2")) && cJSON_IsNumber(w)) c->body_min_area_mm2 = w->valuedouble;
    }
    if ((v = item(r, "polygons")) && cJSON_IsString(v)) rel_path(c->polygons, sizeof c->polygons, dir, v->valuestring);
    const cJSON *cl = item(r, "classifier");
    if (cl) {
        if ((v = item(cl, "depth_prior"))) c->depth_prior = cJSON_IsTrue(v);
        const cJSON *tr = item(cl, "train"), *e;
        cJSON_ArrayForEach(e, tr)
        {
            if (c->n_train >= VP_SEG_MAX_TRAIN) return vp_error_set(VP_ERR_FORMAT, "%s: too many training slices", path);
            vp_seg_train *t = &c->train[c->n_train];
            memset(t, 0, sizeof *t);
            const cJSON *im = item(e, "image"), *sl = item(e, "slice"), *lb = item(e, "labels"), *pg = item(e, "polygons");
            if ((!cJSON_IsString(im) && !cJSON_IsString(sl)) || (!cJSON_IsString(lb) && !cJSON_IsString(pg)))
                return vp_error_set(VP_ERR_FORMAT,
                                    "%s: each training entry needs \"image\" (or \"slice\", a slice of the stack) and "
                                    "\"labels\" or \"polygons\"",
                                    path);
            if (cJSON_IsString(im)) rel_path(t->image, sizeof t->image, dir, im->valuestring);
            else snprintf(t->slice, sizeof t->slice, "%s", sl->valuestring);
            if (cJSON_IsString(lb)) rel_path(t->labels, sizeof t->labels, dir, lb->valuestring);
            if (cJSON_IsString(pg)) rel_path(t->polygons, sizeof t->polygons, dir, pg->valuestring);
            c->n_train++;
        }
        const cJSON *cm = item(cl, "context_mm");
        if (cJSON_IsNumber(cm)) c->context_mm = cm->valuedouble;
        const cJSON *th = item(cl, "thresholds");
        cJSON_ArrayForEach(e, th)
        {
            if (!cJSON_IsNumber(e)) return vp_error_set(VP_ERR_FORMAT, "%s: threshold of '%s' is not a number", path, e->string);
            if (c->n_thresholds >= VP_SEG_MAX_RULES) return vp_error_set(VP_ERR_FORMAT, "%s: too many thresholds", path);
            vp_seg_threshold *t = &c->thresholds[c->n_thresholds];
            if ((st = tissue_id(c, path, e->string, &t->id))) return st;
            t->p = e->valuedouble;
            c->n_thresholds++;
        }
    }
    const cJSON *rg, *e;
    cJSON_ArrayForEach(rg, item(r, "region_grow"))
    {
        if (c->n_grow >= VP_SEG_MAX_GROW) return vp_error_set(VP_ERR_FORMAT, "%s: too many region_grow entries", path);
        vp_seg_grow *g = &c->grow[c->n_grow];
        memset(g, 0, sizeof *g);
        const cJSON *t = item(rg, "tissue"), *sl = item(rg, "slice"), *tol = item(rg, "tol");
        if (!cJSON_IsString(t)) return vp_error_set(VP_ERR_FORMAT, "%s: region_grow needs \"tissue\"", path);
        if ((st = tissue_id(c, path, t->valuestring, &g->id))) return st;
        snprintf(g->slice, sizeof g->slice, "%s", cJSON_IsString(sl) ? sl->valuestring : "*");
        g->tol = cJSON_IsNumber(tol) ? tol->valuedouble : 10;
        cJSON_ArrayForEach(e, item(rg, "seeds"))
        {
            double xy[2] = {0, 0};
            if (g->n_seeds >= VP_SEG_MAX_SEEDS) return vp_error_set(VP_ERR_FORMAT, "%s: too many seeds", path);
            if ((st = numbers(e, path, "seeds", xy, 2))) return st;
            if (!(fabs(xy[0]) < 2147483647.0 && fabs(xy[1]) < 2147483647.0))
                return vp_error_set(VP_ERR_FORMAT, "%s: seed (%g, %g) is out of range", path, xy[0], xy[1]);
            g->xy[2 * g->n_seeds] = (int)xy[0], g->xy[2 * g->n_seeds + 1] = (int)xy[1];
            g->n_seeds++;
        }
        if (!g->n_seeds) return vp_error_set(VP_ERR_FORMAT, "%s: region_grow for '%s' has no seeds", path, t->valuestring);
        c->n_grow++;
    }
    const cJSON *c3 = item(r, "cleanup3d");
    if (c3) {
        const cJSON *w = item(c3, "min_voxels");
        if (cJSON_IsNumber(w)) c->min_voxels3d = (long)w->valuedouble;
        cJSON_ArrayForEach(e, item(c3, "keep_largest"))
        {
            if (!cJSON_IsString(e) || c->n_keep3d >= VP_SEG_MAX_RULES)
                return vp_error_set(VP_ERR_FORMAT, "%s: cleanup3d.keep_largest must list tissue names", path);
            if ((st = tissue_id(c, path, e->valuestring, &c->keep3d[c->n_keep3d]))) return st;
            c->n_keep3d++;
        }
    }
    const cJSON *cu = item(r, "cleanup");
    if (cu) {
        const cJSON *e;
        if ((e = item(cu, "min_area_px")) && cJSON_IsNumber(e)) c->min_area_px = e->valueint;
        cJSON_ArrayForEach(e, item(cu, "tissues"))
        {
            if (c->n_rules >= VP_SEG_MAX_RULES) return vp_error_set(VP_ERR_FORMAT, "%s: too many clean-up rules", path);
            vp_seg_rule *ru = &c->rules[c->n_rules];
            memset(ru, 0, sizeof *ru);
            if ((st = tissue_id(c, path, e->string, &ru->id))) return st;
            const cJSON *w;
            if ((w = item(e, "open_px")) && cJSON_IsNumber(w)) ru->open_px = w->valueint;
            if ((w = item(e, "close_px")) && cJSON_IsNumber(w)) ru->close_px = w->valueint;
            if ((w = item(e, "min_area_px")) && cJSON_IsNumber(w)) ru->min_area_px = w->valueint;
            ru->fill_holes = cJSON_IsTrue(item(e, "fill_holes"));
            ru->keep_largest = cJSON_IsTrue(item(e, "keep_largest"));
            c->n_rules++;
        }
    }
    return VP_OK;
}

vp_status vp_seg_config_read(const char *path, vp_seg_config *c)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) return vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    fseek(fp, 0, SEEK_END);
    long n = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    char *text = n >= 0 ? malloc((size_t)n + 1) : NULL;
    if (!text || fread(text, 1, (size_t)n, fp) != (size_t)n) {
        free(text);
        fclose(fp);
        return vp_error_set(VP_ERR_IO, "%s: read failed", path);
    }
    text[n] = '\0';
    fclose(fp);
    cJSON *root = cJSON_Parse(text);
    free(text);
    if (!root || !cJSON_IsObject(root)) {
        cJSON_Delete(root);
        return vp_error_set(VP_ERR_FORMAT, "%s: not a JSON object", path);
    }
    char dir[4096] = "";
    const char *slash = strrchr(path, '/');
    if (slash) snprintf(dir, sizeof dir, "%.*s", (int)(slash - path), path);
    vp_status st = parse(root, path, dir, c);
    cJSON_Delete(root);
    return st;
}
