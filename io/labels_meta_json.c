/* JSON (cJSON) encoding of a label volume's tissue and region tables, landmarks, provenance and
 * exact geometry, carried inside NIfTI header extensions and OpenVDB metadata. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "vp_labels_meta.h"

static cJSON *table_json(const vp_tissue_table *t, int full)
{
    cJSON *arr = cJSON_CreateArray();
    if (!arr) return NULL;
    for (int i = 0; i < t->n; i++) {
        const vp_tissue *r = &t->rows[i];
        cJSON *o = cJSON_CreateObject();
        if (!o) goto fail;
        cJSON_AddItemToArray(arr, o);
        int rgb[3] = {r->rgb[0], r->rgb[1], r->rgb[2]};
        if (!cJSON_AddNumberToObject(o, "id", r->id) || !cJSON_AddStringToObject(o, "name", r->name))
            goto fail;
        cJSON *c = cJSON_CreateIntArray(rgb, 3);
        if (!c) goto fail;
        cJSON_AddItemToObject(o, "rgb", c);
        if (!full) continue;
        if (!(isnan(r->sigma) ? cJSON_AddNullToObject(o, "conductivity")
                              : cJSON_AddNumberToObject(o, "conductivity", r->sigma)) ||
            !cJSON_AddStringToObject(o, "gabriel", r->gabriel) ||
            !cJSON_AddNumberToObject(o, "priority", r->priority))
            goto fail;
    }
    return arr;
fail:
    cJSON_Delete(arr);
    return NULL;
}

static cJSON *landmarks_json(const vp_labels *v)
{
    cJSON *arr = cJSON_CreateArray();
    if (!arr) return NULL;
    for (int i = 0; i < v->n_landmarks; i++) {
        cJSON *o = cJSON_CreateObject();
        cJSON *p = cJSON_CreateDoubleArray(v->landmarks[i].xyz_mm, 3);
        if (!o || !p) {
            cJSON_Delete(o), cJSON_Delete(p), cJSON_Delete(arr);
            return NULL;
        }
        cJSON_AddItemToArray(arr, o);
        cJSON_AddStringToObject(o, "name", v->landmarks[i].name);
        cJSON_AddItemToObject(o, "xyz_mm", p);
    }
    return arr;
}

static char *print_and_delete(cJSON *j)
{
    if (!j) return NULL;
    char *s = cJSON_PrintUnformatted(j);
    cJSON_Delete(j);
    return s;
}

char *vp_table_to_json(const vp_tissue_table *t, int full) { return print_and_delete(table_json(t, full)); }

char *vp_landmarks_to_json(const vp_labels *v) { return print_and_delete(landmarks_json(v)); }

static int get_number(const cJSON *o, const char *key, double *out)
{
    const cJSON *x = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!cJSON_IsNumber(x)) return 0;
    *out = x->valuedouble;
    return 1;
}

static int get_doubles(const cJSON *o, const char *key, double *out, int n)
{
    const cJSON *a = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!cJSON_IsArray(a) || cJSON_GetArraySize(a) != n) return 0;
    for (int i = 0; i < n; i++) {
        const cJSON *x = cJSON_GetArrayItem(a, i);
        if (!cJSON_IsNumber(x)) return 0;
        out[i] = x->valuedouble;
    }
    return 1;
}

static vp_status table_parse(const cJSON *arr, const char *what, vp_tissue_table *t)
{
    vp_tissue_table_free(t);
    if (!cJSON_IsArray(arr)) return vp_error_set(VP_ERR_FORMAT, "%s: tissue table metadata is not a JSON array", what);
    const cJSON *o;
    cJSON_ArrayForEach(o, arr)
    {
        vp_tissue r;
        memset(&r, 0, sizeof r);
        double id, rgb[3] = {128, 128, 128}, pr = 0;
        const cJSON *name = cJSON_GetObjectItemCaseSensitive(o, "name");
        if (!get_number(o, "id", &id) || id < 1 || id > 65535 || id != floor(id) || !cJSON_IsString(name) ||
            strlen(name->valuestring) >= VP_NAME_MAX) {
            vp_tissue_table_free(t);
            return vp_error_set(VP_ERR_FORMAT, "%s: bad row in tissue table metadata (needs id 1..65535 and name)",
                                what);
        }
        r.id = (uint16_t)id;
        strcpy(r.name, name->valuestring);
        get_doubles(o, "rgb", rgb, 3);
        /* NaN passes no comparison: it must not reach the integer casts */
        for (int c = 0; c < 3; c++) r.rgb[c] = (uint8_t)(rgb[c] >= 0 ? (rgb[c] <= 255 ? rgb[c] : 255) : 0);
        if (!get_number(o, "conductivity", &r.sigma)) r.sigma = NAN;
        const cJSON *g = cJSON_GetObjectItemCaseSensitive(o, "gabriel");
        if (cJSON_IsString(g) && strlen(g->valuestring) < VP_NAME_MAX) strcpy(r.gabriel, g->valuestring);
        get_number(o, "priority", &pr);
        if ((!isnan(r.sigma) && !(r.sigma >= 0 && isfinite(r.sigma))) || !(fabs(pr) <= 1e6 && pr == floor(pr))) {
            vp_tissue_table_free(t);
            return vp_error_set(VP_ERR_FORMAT, "%s: tissue %d in the metadata has conductivity %g S/m and priority %g "
                                "(needs a number >= 0 or null, and a whole number within +-1e6)", what, (int)id, r.sigma, pr);
        }
        r.priority = (int)pr;
        vp_status s = vp_tissue_table_add(t, &r);
        if (s) {
            char why[512];
            snprintf(why, sizeof why, "%s", vp_error_message());
            vp_tissue_table_free(t);
            return vp_error_set(VP_ERR_FORMAT, "%s: %s", what, why);
        }
    }
    return VP_OK;
}

static vp_status landmarks_parse(const cJSON *arr, const char *what, vp_labels *v)
{
    if (!cJSON_IsArray(arr)) return vp_error_set(VP_ERR_FORMAT, "%s: landmark metadata is not a JSON array", what);
    const cJSON *o;
    cJSON_ArrayForEach(o, arr)
    {
        const cJSON *name = cJSON_GetObjectItemCaseSensitive(o, "name");
        double p[3];
        if (!cJSON_IsString(name) || strlen(name->valuestring) >= VP_NAME_MAX || !get_doubles(o, "xyz_mm", p, 3))
            return vp_error_set(VP_ERR_FORMAT, "%s: bad landmark in metadata (needs name and xyz_mm)", what);
        vp_status s = vp_labels_set_landmark(v, name->valuestring, p);
        if (s) return s;
    }
    return VP_OK;
}

vp_status vp_table_from_json(const char *text, const char *what, vp_tissue_table *t)
{
    cJSON *j = cJSON_Parse(text);
    if (!j) return vp_error_set(VP_ERR_FORMAT, "%s: tissue table metadata is not valid JSON", what);
    vp_status s = table_parse(j, what, t);
    cJSON_Delete(j);
    return s;
}

vp_status vp_landmarks_from_json(const char *text, const char *what, vp_labels *v)
{
    cJSON *j = cJSON_Parse(text);
    if (!j) return vp_error_set(VP_ERR_FORMAT, "%s: landmark metadata is not valid JSON", what);
    vp_status s = landmarks_parse(j, what, v);
    cJSON_Delete(j);
    return s;
}

char *vp_meta_to_json(const vp_labels *v, int n_extra, const char *const *extra_keys,
                      const char *const *extra_vals)
{
    cJSON *j = cJSON_CreateObject();
    if (!j) return NULL;
    cJSON_AddNumberToObject(j, "voxphantom", VP_META_VERSION);
    cJSON *g = cJSON_AddObjectToObject(j, "grid");
    int dims[3] = {v->grid.nx, v->grid.ny, v->grid.nz};
    if (g) {
        cJSON_AddItemToObject(g, "dims", cJSON_CreateIntArray(dims, 3));
        cJSON_AddItemToObject(g, "spacing_mm", cJSON_CreateDoubleArray(v->grid.spacing_mm, 3));
        cJSON_AddItemToObject(g, "origin_mm", cJSON_CreateDoubleArray(v->grid.origin_mm, 3));
    }
    cJSON_AddItemToObject(j, "tissues", table_json(&v->tissues, 1));
    cJSON_AddItemToObject(j, "regions", table_json(&v->regions_table, 0));
    cJSON_AddItemToObject(j, "landmarks", landmarks_json(v));
    if (v->provenance) cJSON_AddStringToObject(j, "provenance", v->provenance);
    for (int i = 0; i < n_extra; i++) cJSON_AddStringToObject(j, extra_keys[i], extra_vals[i]);
    return print_and_delete(j);
}

vp_status vp_meta_from_json(const char *text, const char *what, vp_labels *v, vp_meta_info *info)
{
    memset(info, 0, sizeof *info);
    cJSON *j = cJSON_Parse(text);
    if (!j || !cJSON_IsObject(j) || !cJSON_GetObjectItemCaseSensitive(j, "voxphantom")) {
        cJSON_Delete(j);
        return VP_OK; /* not ours: info->ours stays 0 */
    }
    info->ours = 1;
    vp_status s = VP_OK;
    const cJSON *g = cJSON_GetObjectItemCaseSensitive(j, "grid");
    double d[3];
    if (g && get_doubles(g, "dims", d, 3) && get_doubles(g, "spacing_mm", info->grid.spacing_mm, 3) &&
        get_doubles(g, "origin_mm", info->grid.origin_mm, 3)) {
        for (int a = 0; a < 3 && !s; a++)
            if (!(d[a] >= 1 && d[a] <= 2147483647.0 && d[a] == floor(d[a])))
                s = vp_error_set(VP_ERR_FORMAT, "%s: metadata grid dims %g x %g x %g are not positive whole numbers", what,
                                 d[0], d[1], d[2]);
        if (!s) {
            info->grid.nx = (int)d[0], info->grid.ny = (int)d[1], info->grid.nz = (int)d[2];
            info->has_grid = 1;
        }
    }
    const cJSON *t = cJSON_GetObjectItemCaseSensitive(j, "tissues");
    if (t) {
        info->has_tissues = 1;
        if (!s) s = table_parse(t, what, &v->tissues);
    }
    const cJSON *r = cJSON_GetObjectItemCaseSensitive(j, "regions");
    if (!s && r) s = table_parse(r, what, &v->regions_table);
    const cJSON *l = cJSON_GetObjectItemCaseSensitive(j, "landmarks");
    if (!s && l) s = landmarks_parse(l, what, v);
    const cJSON *p = cJSON_GetObjectItemCaseSensitive(j, "provenance");
    if (!s && cJSON_IsString(p)) s = vp_labels_set_provenance(v, p->valuestring);
    const cJSON *role = cJSON_GetObjectItemCaseSensitive(j, "role");
    if (cJSON_IsString(role)) snprintf(info->role, sizeof info->role, "%s", role->valuestring);
    const cJSON *rf = cJSON_GetObjectItemCaseSensitive(j, "regions_file");
    if (cJSON_IsString(rf)) snprintf(info->regions_file, sizeof info->regions_file, "%s", rf->valuestring);
    cJSON_Delete(j);
    return s;
}
