/* Polygon files (JSON, cJSON): reading per-slice tissue contours and painting them into label
 * slices through vp_seg_fill_polygons (even-odd, so inner rings are holes). */
#include "vp_polygons.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "vp_seg2d.h"

/* Even-odd scanline fill at pixel centres: exact for any rings, holes included. */
vp_status vp_seg_fill_polygons(uint8_t *mask, int w, int h, const double *xy, const int *counts, int n_rings)
{
    int nv = 0;
    for (int r = 0; r < n_rings; r++) {
        if (counts[r] < 3) return vp_error_set(VP_ERR_ARG, "polygon: ring %d has %d vertices (at least 3)", r, counts[r]);
        nv += counts[r];
    }
    double *xs = malloc((size_t)(nv > 0 ? nv : 1) * sizeof *xs);
    if (!xs) return vp_error_set(VP_ERR_MEM, "polygon: out of memory");
    double ymin = 1e300, ymax = -1e300;
    for (int i = 0; i < nv; i++) ymin = fmin(ymin, xy[2 * i + 1]), ymax = fmax(ymax, xy[2 * i + 1]);
    int y0 = (int)fmax(0, ceil(ymin)), y1 = (int)fmin(h - 1, floor(ymax));
    for (int y = y0; y <= y1; y++) {
        int nx = 0;
        const double *ring = xy;
        for (int r = 0; r < n_rings; r++) {
            for (int i = 0; i < counts[r]; i++) {
                const double *p = ring + 2 * i, *q = ring + 2 * ((i + 1) % counts[r]);
                /* half-open rule: an edge counts when the scanline lies in [min y, max y) */
                if ((p[1] <= y && q[1] > y) || (q[1] <= y && p[1] > y))
                    xs[nx++] = p[0] + (y - p[1]) * (q[0] - p[0]) / (q[1] - p[1]);
            }
            ring += 2 * counts[r];
        }
        for (int i = 1; i < nx; i++) /* insertion sort: few crossings per row */
            for (int j = i; j > 0 && xs[j - 1] > xs[j]; j--) {
                double t = xs[j];
                xs[j] = xs[j - 1], xs[j - 1] = t;
            }
        for (int i = 0; i + 1 < nx; i += 2) {
            int a = (int)fmax(0, ceil(xs[i])), b = (int)fmin(w - 1, ceil(xs[i + 1]) - 1);
            for (int x = a; x <= b; x++) mask[(size_t)y * w + x] = 1;
        }
    }
    free(xs);
    return VP_OK;
}

static char *slurp(const char *path)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) {
        vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    fseek(fp, 0, SEEK_END);
    long n = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    char *buf = n >= 0 ? malloc((size_t)n + 1) : NULL;
    if (!buf || fread(buf, 1, (size_t)n, fp) != (size_t)n) {
        free(buf);
        fclose(fp);
        vp_error_set(VP_ERR_IO, "%s: read failed", path);
        return NULL;
    }
    buf[n] = '\0';
    fclose(fp);
    return buf;
}

void vp_polyset_free(vp_polyset *ps)
{
    for (int i = 0; i < ps->n; i++) free(ps->items[i].counts), free(ps->items[i].xy);
    free(ps->items);
    memset(ps, 0, sizeof *ps);
}

static vp_status parse_polygon(const cJSON *p, const char *path, int k, const vp_tissue_table *t, int mm,
                               const double sp[2], const double centre[2], vp_polygon *out)
{
    memset(out, 0, sizeof *out);
    const cJSON *tis = cJSON_GetObjectItem(p, "tissue"), *sl = cJSON_GetObjectItem(p, "slice"),
                *rings = cJSON_GetObjectItem(p, "rings");
    if (!cJSON_IsString(tis) || !cJSON_IsArray(rings))
        return vp_error_set(VP_ERR_FORMAT, "%s: polygon %d needs \"tissue\" (a name) and \"rings\"", path, k);
    if (strcasecmp(tis->valuestring, "outside") == 0 || strcasecmp(tis->valuestring, "background") == 0) {
        out->id = 0;
    } else {
        const vp_tissue *row = vp_tissue_table_find_name(t, tis->valuestring);
        if (!row) return vp_error_set(VP_ERR_FORMAT, "%s: polygon %d: unknown tissue '%s'", path, k, tis->valuestring);
        out->id = row->id;
    }
    snprintf(out->slice, sizeof out->slice, "%s", cJSON_IsString(sl) ? sl->valuestring : "*");
    int nr = cJSON_GetArraySize(rings), nv = 0;
    for (int r = 0; r < nr; r++) nv += cJSON_GetArraySize(cJSON_GetArrayItem(rings, r));
    out->counts = calloc(nr > 0 ? (size_t)nr : 1u, sizeof *out->counts);
    out->xy = calloc(nv > 0 ? 2u * (size_t)nv : 1u, sizeof *out->xy);
    if (!out->counts || !out->xy) return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    out->n_rings = nr;
    double *q = out->xy;
    for (int r = 0; r < nr; r++) {
        const cJSON *ring = cJSON_GetArrayItem(rings, r);
        int n = cJSON_GetArraySize(ring);
        if (!cJSON_IsArray(ring) || n < 3)
            return vp_error_set(VP_ERR_FORMAT, "%s: polygon %d ring %d needs at least 3 [x, y] points", path, k, r);
        out->counts[r] = n;
        for (int i = 0; i < n; i++) {
            const cJSON *pt = cJSON_GetArrayItem(ring, i);
            const cJSON *x = cJSON_GetArrayItem(pt, 0), *y = cJSON_GetArrayItem(pt, 1);
            if (!cJSON_IsNumber(x) || !cJSON_IsNumber(y))
                return vp_error_set(VP_ERR_FORMAT, "%s: polygon %d ring %d point %d is not [x, y]", path, k, r, i);
            double px = x->valuedouble, py = y->valuedouble;
            if (mm) px = px / sp[0] + centre[0], py = py / sp[1] + centre[1];
            *q++ = px, *q++ = py;
        }
    }
    return VP_OK;
}

vp_status vp_polyset_read(const char *path, const vp_tissue_table *t, vp_polyset *ps)
{
    memset(ps, 0, sizeof *ps);
    char *text = slurp(path);
    if (!text) return VP_ERR_IO;
    cJSON *root = cJSON_Parse(text);
    free(text);
    if (!root) return vp_error_set(VP_ERR_FORMAT, "%s: not valid JSON", path);
    vp_status st = VP_OK;
    const cJSON *units = cJSON_GetObjectItem(root, "units"), *polys = cJSON_GetObjectItem(root, "polygons");
    int mm = cJSON_IsString(units) && strcmp(units->valuestring, "mm") == 0;
    if (cJSON_IsString(units) && !mm && strcmp(units->valuestring, "px") != 0)
        st = vp_error_set(VP_ERR_FORMAT, "%s: \"units\" must be \"px\" or \"mm\"", path);
    double sp[2] = {0, 0}, centre[2] = {0, 0};
    if (!st && mm) {
        const cJSON *s = cJSON_GetObjectItem(root, "spacing_mm"), *z = cJSON_GetObjectItem(root, "image_size");
        if (cJSON_GetArraySize(s) != 2 || cJSON_GetArraySize(z) != 2)
            st = vp_error_set(VP_ERR_FORMAT, "%s: mm polygons need \"spacing_mm\" [sx, sy] and \"image_size\" [w, h]", path);
        else {
            for (int a = 0; a < 2; a++) {
                sp[a] = cJSON_GetArrayItem(s, a)->valuedouble;
                centre[a] = (cJSON_GetArrayItem(z, a)->valuedouble - 1) / 2;
            }
            if (!(sp[0] > 0 && sp[1] > 0)) st = vp_error_set(VP_ERR_FORMAT, "%s: spacing_mm must be positive", path);
        }
    }
    if (!st && !cJSON_IsArray(polys)) st = vp_error_set(VP_ERR_FORMAT, "%s: needs a \"polygons\" array", path);
    if (!st) {
        int n = cJSON_GetArraySize(polys);
        ps->items = calloc(n > 0 ? (size_t)n : 1u, sizeof *ps->items);
        if (!ps->items) st = vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
        for (int k = 0; !st && k < n; k++) {
            st = parse_polygon(cJSON_GetArrayItem(polys, k), path, k, t, mm, sp, centre, &ps->items[k]);
            ps->n++;
        }
    }
    cJSON_Delete(root);
    if (st) vp_polyset_free(ps);
    return st;
}

vp_status vp_polyset_paint(const vp_polyset *ps, const char *slice, int cx, int cy, int ds, uint16_t *lab, int w,
                           int h, int *n_painted)
{
    *n_painted = 0;
    uint8_t *mask = NULL;
    for (int k = 0; k < ps->n; k++) {
        const vp_polygon *p = &ps->items[k];
        if (strcmp(p->slice, "*") != 0 && strcmp(p->slice, slice) != 0) continue;
        if (!mask && !(mask = malloc((size_t)w * h))) return vp_error_set(VP_ERR_MEM, "polygons: out of memory");
        memset(mask, 0, (size_t)w * h);
        int nv = 0;
        for (int r = 0; r < p->n_rings; r++) nv += p->counts[r];
        double *xy = malloc((size_t)(2 * nv) * sizeof *xy);
        if (!xy) {
            free(mask);
            return vp_error_set(VP_ERR_MEM, "polygons: out of memory");
        }
        for (int i = 0; i < nv; i++) {
            xy[2 * i] = (p->xy[2 * i] - cx + 0.5) / ds - 0.5;
            xy[2 * i + 1] = (p->xy[2 * i + 1] - cy + 0.5) / ds - 0.5;
        }
        vp_status st = vp_seg_fill_polygons(mask, w, h, xy, p->counts, p->n_rings);
        free(xy);
        if (st) {
            free(mask);
            return st;
        }
        for (size_t i = 0; i < (size_t)w * h; i++)
            if (mask[i]) lab[i] = p->id;
        (*n_painted)++;
    }
    free(mask);
    return VP_OK;
}
