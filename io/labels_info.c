/* Summary of a label volume as text or JSON (see vp_labels_info.h). The bounding box is that of
 * the non-zero voxels, given by their outer faces in RAS mm. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "vp_labels_info.h"

typedef struct {
    uint64_t *counts;  /* per label id */
    uint64_t *rcounts; /* per region id, or NULL */
    uint64_t nonzero;
    int lo[3], hi[3];  /* voxel index box of non-zero labels */
} stats;

static vp_status gather(const vp_labels *v, stats *st)
{
    memset(st, 0, sizeof *st);
    const vp_grid *g = &v->grid;
    size_t n = vp_grid_count(g);
    st->counts = malloc(sizeof(uint64_t) * 65536);
    st->rcounts = v->regions ? malloc(sizeof(uint64_t) * 65536) : NULL;
    if (!st->counts || (v->regions && !st->rcounts)) return vp_error_set(VP_ERR_MEM, "info: out of memory");
    vp_labels_histogram(v->labels, n, st->counts);
    if (v->regions) vp_labels_histogram(v->regions, n, st->rcounts);
    st->nonzero = n - st->counts[0];
    int lo[3] = {g->nx, g->ny, g->nz}, hi[3] = {-1, -1, -1};
    size_t q = 0;
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++) {
            const uint16_t *row = v->labels + q;
            q += (size_t)g->nx;
            int first = -1, last = -1;
            for (int i = 0; i < g->nx; i++)
                if (row[i]) {
                    if (first < 0) first = i;
                    last = i;
                }
            if (first < 0) continue;
            if (first < lo[0]) lo[0] = first;
            if (last > hi[0]) hi[0] = last;
            if (j < lo[1]) lo[1] = j;
            if (j > hi[1]) hi[1] = j;
            if (k < lo[2]) lo[2] = k;
            if (k > hi[2]) hi[2] = k;
        }
    memcpy(st->lo, lo, sizeof lo);
    memcpy(st->hi, hi, sizeof hi);
    return VP_OK;
}

static void bbox_mm(const vp_grid *g, const stats *st, double mn[3], double mx[3])
{
    for (int a = 0; a < 3; a++) {
        mn[a] = g->origin_mm[a] + (st->lo[a] - 0.5) * g->spacing_mm[a];
        mx[a] = g->origin_mm[a] + (st->hi[a] + 0.5) * g->spacing_mm[a];
    }
}

/* Ids to list: every table row, plus ids found in the volume but missing from the table. */
static int listed(const vp_tissue_table *t, const uint64_t *counts, unsigned id)
{
    return vp_tissue_table_find_id(t, (uint16_t)id) || counts[id];
}

static void print_json(FILE *fp, const vp_labels *v, const char *name, const stats *st)
{
    const vp_grid *g = &v->grid;
    double ml = vp_grid_voxel_mm3(g) / 1000.0, mn[3], mx[3];
    cJSON *j = cJSON_CreateObject();
    cJSON_AddStringToObject(j, "file", name);
    int dims[3] = {g->nx, g->ny, g->nz};
    cJSON_AddItemToObject(j, "dims", cJSON_CreateIntArray(dims, 3));
    cJSON_AddItemToObject(j, "spacing_mm", cJSON_CreateDoubleArray(g->spacing_mm, 3));
    cJSON_AddItemToObject(j, "origin_mm", cJSON_CreateDoubleArray(g->origin_mm, 3));
    cJSON_AddNumberToObject(j, "labelled_voxels", (double)st->nonzero);
    cJSON_AddNumberToObject(j, "labelled_volume_ml", (double)st->nonzero * ml);
    if (st->nonzero) {
        bbox_mm(g, st, mn, mx);
        cJSON *b = cJSON_AddObjectToObject(j, "bbox_mm");
        cJSON_AddItemToObject(b, "min", cJSON_CreateDoubleArray(mn, 3));
        cJSON_AddItemToObject(b, "max", cJSON_CreateDoubleArray(mx, 3));
    } else {
        cJSON_AddNullToObject(j, "bbox_mm");
    }
    for (int layer = 0; layer < 2; layer++) {
        const vp_tissue_table *t = layer ? &v->regions_table : &v->tissues;
        const uint64_t *c = layer ? st->rcounts : st->counts;
        cJSON *arr = cJSON_AddArrayToObject(j, layer ? "regions" : "tissues");
        if (!c) continue;
        for (unsigned id = 1; id < 65536; id++) {
            if (!listed(t, c, id)) continue;
            const vp_tissue *r = vp_tissue_table_find_id(t, (uint16_t)id);
            cJSON *o = cJSON_CreateObject();
            cJSON_AddNumberToObject(o, "id", id);
            cJSON_AddStringToObject(o, "name", r ? r->name : "(not in table)");
            cJSON_AddNumberToObject(o, "voxels", (double)c[id]);
            cJSON_AddNumberToObject(o, "volume_ml", (double)c[id] * ml);
            if (!layer && r) {
                if (isnan(r->sigma)) cJSON_AddNullToObject(o, "conductivity_S_per_m");
                else cJSON_AddNumberToObject(o, "conductivity_S_per_m", r->sigma);
                cJSON_AddStringToObject(o, "gabriel", r->gabriel);
            }
            cJSON_AddItemToArray(arr, o);
        }
    }
    cJSON *lm = cJSON_AddArrayToObject(j, "landmarks");
    for (int i = 0; i < v->n_landmarks; i++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "name", v->landmarks[i].name);
        cJSON_AddItemToObject(o, "xyz_mm", cJSON_CreateDoubleArray(v->landmarks[i].xyz_mm, 3));
        cJSON_AddItemToArray(lm, o);
    }
    const vp_geometry *geo = v->geometry;
    if (geo) {
        cJSON *ls = cJSON_AddObjectToObject(j, "level_sets");
        cJSON *names = cJSON_AddArrayToObject(ls, "fields");
        for (int f = 0; f < geo->n_field; f++) cJSON_AddItemToArray(names, cJSON_CreateString(geo->field[f].name));
        cJSON_AddNumberToObject(ls, "band_mm", geo->band_mm);
        cJSON_AddNumberToObject(ls, "rules", geo->n_rule);
    } else {
        cJSON_AddNullToObject(j, "level_sets");
    }
    if (v->provenance) cJSON_AddStringToObject(j, "provenance", v->provenance);
    char *s = cJSON_Print(j);
    fprintf(fp, "%s\n", s);
    free(s);
    cJSON_Delete(j);
}

static void print_text(FILE *fp, const vp_labels *v, const char *name, const stats *st)
{
    const vp_grid *g = &v->grid;
    double ml = vp_grid_voxel_mm3(g) / 1000.0, mn[3], mx[3];
    fprintf(fp, "file:      %s\n", name);
    fprintf(fp, "dims:      %d x %d x %d voxels\n", g->nx, g->ny, g->nz);
    fprintf(fp, "spacing:   %g x %g x %g mm\n", g->spacing_mm[0], g->spacing_mm[1], g->spacing_mm[2]);
    fprintf(fp, "origin:    %g, %g, %g mm (RAS, centre of voxel 0)\n", g->origin_mm[0], g->origin_mm[1],
            g->origin_mm[2]);
    if (st->nonzero) {
        bbox_mm(g, st, mn, mx);
        fprintf(fp, "bbox:      x %g..%g, y %g..%g, z %g..%g mm (labelled voxels)\n", mn[0], mx[0], mn[1], mx[1], mn[2],
                mx[2]);
    } else {
        fprintf(fp, "bbox:      (no labelled voxels)\n");
    }
    fprintf(fp, "labelled:  %llu voxels, %.2f mL\n", (unsigned long long)st->nonzero, (double)st->nonzero * ml);
    /* whether solve, surface --level-sets and resample have the sub-voxel geometry to work with */
    if (v->geometry) {
        const vp_geometry *geo = v->geometry;
        fprintf(fp, "level sets: %d field%s (", geo->n_field, geo->n_field == 1 ? "" : "s");
        for (int f = 0; f < geo->n_field; f++) fprintf(fp, "%s%s", f ? ", " : "", geo->field[f].name);
        fprintf(fp, "), band %g mm, %d rule%s\n", geo->band_mm, geo->n_rule, geo->n_rule == 1 ? "" : "s");
    } else {
        fprintf(fp, "level sets: none (sub-voxel faces are derived from the labels)\n");
    }
    for (int layer = 0; layer < 2; layer++) {
        const vp_tissue_table *t = layer ? &v->regions_table : &v->tissues;
        const uint64_t *c = layer ? st->rcounts : st->counts;
        if (!c) continue;
        fprintf(fp, "\n%-6s %-24s %12s %12s%s\n", "id", layer ? "region" : "tissue", "voxels", "volume_mL",
                layer ? "" : "  sigma_S/m  gabriel");
        for (unsigned id = 1; id < 65536; id++) {
            if (!listed(t, c, id)) continue;
            const vp_tissue *r = vp_tissue_table_find_id(t, (uint16_t)id);
            fprintf(fp, "%-6u %-24s %12llu %12.3f", id, r ? r->name : "(not in table)", (unsigned long long)c[id],
                    (double)c[id] * ml);
            if (!layer && r) fprintf(fp, "  %9.4g  %s", r->sigma, r->gabriel[0] ? r->gabriel : "-");
            fputc('\n', fp);
        }
    }
    if (v->n_landmarks) {
        fprintf(fp, "\nlandmarks (RAS mm):\n");
        for (int i = 0; i < v->n_landmarks; i++)
            fprintf(fp, "  %-20s %9.3f %9.3f %9.3f\n", v->landmarks[i].name, v->landmarks[i].xyz_mm[0],
                    v->landmarks[i].xyz_mm[1], v->landmarks[i].xyz_mm[2]);
    }
    if (v->provenance) fprintf(fp, "\nprovenance: %s\n", v->provenance);
}

vp_status vp_labels_info_print(FILE *fp, const vp_labels *v, const char *name, int json)
{
    stats st;
    vp_status s = gather(v, &st);
    if (!s) {
        if (json) print_json(fp, v, name, &st);
        else print_text(fp, v, name, &st);
    }
    free(st.counts);
    free(st.rcounts);
    return s;
}
