/* JSON (cJSON) encoding of a sub-voxel geometry's rules, carried as OpenVDB metadata beside the
 * fields' float grids (docs/formats.md, "Sub-voxel geometry"). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "vp_labels_meta.h"

char *vp_geometry_rules_to_json(const vp_geometry *g)
{
    cJSON *root = cJSON_CreateObject(), *fields = cJSON_CreateArray(), *rules = cJSON_CreateArray();
    if (!root || !fields || !rules) {
        cJSON_Delete(root), cJSON_Delete(fields), cJSON_Delete(rules);
        return NULL;
    }
    cJSON_AddNumberToObject(root, "band_mm", g->band_mm);
    cJSON_AddItemToObject(root, "fields", fields);
    cJSON_AddItemToObject(root, "rules", rules);
    for (int f = 0; f < g->n_field; f++) cJSON_AddItemToArray(fields, cJSON_CreateString(g->field[f].name));
    for (int r = 0; r < g->n_rule; r++) {
        const vp_geom_rule *q = &g->rule[r];
        cJSON *o = cJSON_CreateObject(), *when = cJSON_CreateArray();
        cJSON_AddItemToArray(rules, o);
        cJSON_AddNumberToObject(o, "tissue", q->tissue);
        cJSON_AddItemToObject(o, "when", when);
        for (int c = 0; c < q->ncond; c++) {
            cJSON *cj = cJSON_CreateObject();
            cJSON_AddItemToArray(when, cj);
            cJSON_AddStringToObject(cj, "field", g->field[q->cond[c].field].name);
            cJSON_AddStringToObject(cj, "op", q->cond[c].above ? ">" : "<");
            cJSON_AddNumberToObject(cj, "level_mm", q->cond[c].level_mm);
        }
    }
    if (g->n_shell) { /* absent when none, as in the files written before shells were kept */
        cJSON *shells = cJSON_CreateArray();
        cJSON_AddItemToObject(root, "shells", shells);
        for (int q = 0; q < g->n_shell; q++) {
            cJSON *o = cJSON_CreateObject(), *inside = cJSON_CreateArray();
            cJSON_AddItemToArray(shells, o);
            cJSON_AddNumberToObject(o, "tissue", g->shell[q].tissue);
            cJSON_AddItemToObject(o, "inside", inside);
            for (int t = 0; t < g->shell[q].n_inside; t++) cJSON_AddItemToArray(inside, cJSON_CreateNumber(g->shell[q].inside[t]));
        }
    }
    char *txt = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    return txt;
}

static int is_id(const cJSON *x)
{
    return cJSON_IsNumber(x) && x->valuedouble >= 1 && x->valuedouble <= 65535 && x->valuedouble == floor(x->valuedouble);
}

/* The shells the labels close ("shells": [{"tissue": id, "inside": [ids]}], outermost first;
 * absent: none). */
static vp_status shells_from_json(const cJSON *shells, const char *what, vp_geometry *g)
{
    if (!shells) return VP_OK;
    if (!cJSON_IsArray(shells)) return vp_error_set(VP_ERR_FORMAT, "%s: the geometry's shells are not a list", what);
    int q = 0;
    const cJSON *it;
    cJSON_ArrayForEach(it, shells)
    {
        q++;
        const cJSON *tissue = cJSON_GetObjectItemCaseSensitive(it, "tissue");
        const cJSON *inside = cJSON_GetObjectItemCaseSensitive(it, "inside");
        uint16_t ids[VP_GEOM_MAX_INSIDE];
        int n = 0, ok = is_id(tissue) && cJSON_IsArray(inside) && cJSON_GetArraySize(inside) <= VP_GEOM_MAX_INSIDE;
        const cJSON *c;
        if (ok) cJSON_ArrayForEach(c, inside)
        {
            ok &= is_id(c);
            if (ok) ids[n++] = (uint16_t)c->valuedouble;
        }
        if (!ok || vp_geometry_add_shell(g, (uint16_t)tissue->valuedouble, n, ids))
            return vp_error_set(VP_ERR_FORMAT,
                                "%s: geometry shell %d needs a tissue id and a list of at most %d inside ids (at most "
                                "%d shells)",
                                what, q, VP_GEOM_MAX_INSIDE, VP_GEOM_MAX_SHELLS);
    }
    return VP_OK;
}

vp_status vp_geometry_rules_from_json(const char *text, const char *what, double *band_mm,
                                      char names[][VP_NAME_MAX], int *n_names, vp_geometry *g)
{
    cJSON *root = cJSON_Parse(text);
    vp_status st = VP_OK;
    if (!root) return vp_error_set(VP_ERR_FORMAT, "%s: the geometry metadata is not valid JSON", what);
    const cJSON *band = cJSON_GetObjectItemCaseSensitive(root, "band_mm");
    const cJSON *fields = cJSON_GetObjectItemCaseSensitive(root, "fields");
    const cJSON *rules = cJSON_GetObjectItemCaseSensitive(root, "rules");
    if (!cJSON_IsNumber(band) || !(band->valuedouble > 0) || !cJSON_IsArray(fields) || !cJSON_IsArray(rules)) {
        st = vp_error_set(VP_ERR_FORMAT, "%s: the geometry metadata lacks band_mm, fields or rules", what);
        goto done;
    }
    *band_mm = band->valuedouble;
    int nf = 0;
    const cJSON *it;
    cJSON_ArrayForEach(it, fields)
    {
        if (!cJSON_IsString(it) || !it->valuestring[0] || strlen(it->valuestring) >= VP_NAME_MAX ||
            nf >= VP_GEOM_MAX_FIELDS) {
            st = vp_error_set(VP_ERR_FORMAT, "%s: geometry field %d has no usable name (or more than %d fields)", what,
                              nf + 1, VP_GEOM_MAX_FIELDS);
            goto done;
        }
        snprintf(names[nf++], VP_NAME_MAX, "%s", it->valuestring);
    }
    *n_names = nf;
    if (!g) goto done;
    int r = 0;
    cJSON_ArrayForEach(it, rules)
    {
        r++;
        const cJSON *tissue = cJSON_GetObjectItemCaseSensitive(it, "tissue");
        const cJSON *when = cJSON_GetObjectItemCaseSensitive(it, "when");
        if (!cJSON_IsNumber(tissue) || tissue->valuedouble < 0 || tissue->valuedouble > 65535 ||
            tissue->valuedouble != floor(tissue->valuedouble) || !cJSON_IsArray(when) ||
            cJSON_GetArraySize(when) > VP_GEOM_MAX_COND) {
            st = vp_error_set(VP_ERR_FORMAT, "%s: geometry rule %d needs a tissue id and at most %d conditions", what, r,
                              VP_GEOM_MAX_COND);
            goto done;
        }
        vp_geom_cond cond[VP_GEOM_MAX_COND];
        int nc = 0;
        const cJSON *c;
        cJSON_ArrayForEach(c, when)
        {
            const cJSON *fn = cJSON_GetObjectItemCaseSensitive(c, "field");
            const cJSON *op = cJSON_GetObjectItemCaseSensitive(c, "op");
            const cJSON *lv = cJSON_GetObjectItemCaseSensitive(c, "level_mm");
            int f = cJSON_IsString(fn) ? vp_geometry_find_field(g, fn->valuestring) : -1;
            if (f < 0 || !cJSON_IsString(op) || (strcmp(op->valuestring, "<") && strcmp(op->valuestring, ">")) ||
                !cJSON_IsNumber(lv) || !isfinite(lv->valuedouble)) {
                st = vp_error_set(VP_ERR_FORMAT, "%s: geometry rule %d has a condition without a known field, "
                                  "an op '<' or '>' and a level", what, r);
                goto done;
            }
            cond[nc++] = (vp_geom_cond){(uint8_t)f, op->valuestring[0] == '>', (float)lv->valuedouble};
        }
        if ((st = vp_geometry_add_rule(g, (uint16_t)tissue->valuedouble, nc, cond))) goto done;
    }
    st = shells_from_json(cJSON_GetObjectItemCaseSensitive(root, "shells"), what, g);
done:
    cJSON_Delete(root);
    return st;
}
