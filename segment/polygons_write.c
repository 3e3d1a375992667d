/* Polygon files (JSON through cJSON): the writer matching vp_polyset_read in polygons.c; always
 * pixel units, one polygon object per line-group, rings as nested [x, y] arrays. */
#include "vp_polygons_write.h"

#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_atomic.h"

static cJSON *polygon_json(const vp_polygon *p, const vp_tissue_table *t, const char *path, int k, vp_status *st)
{
    const char *name = "outside";
    if (p->id != 0) {
        const vp_tissue *row = vp_tissue_table_find_id(t, p->id);
        if (!row) {
            *st = vp_error_set(VP_ERR_ARG, "%s: polygon %d has tissue id %u, not in the tissue table", path, k, p->id);
            return NULL;
        }
        name = row->name;
    }
    cJSON *o = cJSON_CreateObject(), *rings = cJSON_CreateArray();
    if (!o || !rings) {
        cJSON_Delete(o), cJSON_Delete(rings);
        *st = vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
        return NULL;
    }
    cJSON_AddStringToObject(o, "tissue", name);
    cJSON_AddStringToObject(o, "slice", p->slice[0] ? p->slice : "*");
    cJSON_AddItemToObject(o, "rings", rings);
    const double *q = p->xy;
    for (int r = 0; r < p->n_rings; r++) {
        if (p->counts[r] < 3) {
            cJSON_Delete(o);
            *st = vp_error_set(VP_ERR_ARG, "%s: polygon %d ring %d has %d points (at least 3)", path, k, r, p->counts[r]);
            return NULL;
        }
        cJSON *ring = cJSON_CreateArray();
        cJSON_AddItemToArray(rings, ring);
        for (int i = 0; i < p->counts[r]; i++, q += 2) cJSON_AddItemToArray(ring, cJSON_CreateDoubleArray(q, 2));
    }
    return o;
}

vp_status vp_polyset_write(const char *path, const vp_polyset *ps, const vp_tissue_table *t, int w, int h)
{
    vp_status st = VP_OK;
    cJSON *root = cJSON_CreateObject(), *polys = cJSON_CreateArray();
    if (!root || !polys) {
        cJSON_Delete(root), cJSON_Delete(polys);
        return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    }
    cJSON_AddStringToObject(root, "units", "px");
    int size[2] = {w, h};
    cJSON_AddItemToObject(root, "image_size", cJSON_CreateIntArray(size, 2));
    cJSON_AddItemToObject(root, "polygons", polys);
    for (int k = 0; !st && k < ps->n; k++) {
        cJSON *o = polygon_json(&ps->items[k], t, path, k, &st);
        if (o) cJSON_AddItemToArray(polys, o);
    }
    char *text = st ? NULL : cJSON_Print(root);
    cJSON_Delete(root);
    if (st) return st;
    if (!text) return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    vp_atomic a;
    st = vp_atomic_fopen(&a, path);
    if (!st) {
        if (fputs(text, a.fp) == EOF || fputc('\n', a.fp) == EOF) {
            vp_atomic_abort(&a);
            st = vp_error_set(VP_ERR_IO, "%s: write failed", path);
        } else {
            st = vp_atomic_commit(&a);
        }
    }
    free(text);
    return st;
}
