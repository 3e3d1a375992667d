/* Segmentation scores: per-tissue Dice coefficient (Dice 1945) and volume difference between a
 * segmentation and a reference label volume on the same grid, for tissues and named groups. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_segment.h"

static vp_status score_of(const vp_labels *seg, const vp_labels *ref, const uint8_t *member, vp_seg_score *s)
{
    size_t n = vp_grid_count(&seg->grid);
    int64_t a = 0, b = 0, both = 0;
    for (size_t i = 0; i < n; i++) {
        int x = member[seg->labels[i]], y = member[ref->labels[i]];
        a += x, b += y, both += x & y;
    }
    double ml = vp_grid_voxel_mm3(&seg->grid) / 1000.0;
    s->n_seg = a, s->n_ref = b, s->n_both = both;
    s->dice = a + b ? 2.0 * (double)both / (double)(a + b) : 1.0;
    s->vol_seg_ml = a * ml, s->vol_ref_ml = b * ml;
    s->vol_diff_pct = b ? 100.0 * (double)(a - b) / (double)b : 0.0;
    return VP_OK;
}

vp_status vp_seg_evaluate(const vp_labels *seg, const vp_labels *ref, const char *const *groups, int n_groups,
                          vp_seg_score **scores, int *n)
{
    *scores = NULL, *n = 0;
    if (seg->grid.nx != ref->grid.nx || seg->grid.ny != ref->grid.ny || seg->grid.nz != ref->grid.nz)
        return vp_error_set(VP_ERR_ARG, "evaluate: grids differ: %d x %d x %d vs %d x %d x %d", seg->grid.nx,
                            seg->grid.ny, seg->grid.nz, ref->grid.nx, ref->grid.ny, ref->grid.nz);
    uint64_t *ha = calloc(65536, sizeof *ha), *hb = calloc(65536, sizeof *hb);
    uint8_t *member = calloc(65536, 1);
    if (!ha || !hb || !member) {
        free(ha), free(hb), free(member);
        return vp_error_set(VP_ERR_MEM, "evaluate: out of memory");
    }
    size_t nv = vp_grid_count(&seg->grid);
    vp_labels_histogram(seg->labels, nv, ha);
    vp_labels_histogram(ref->labels, nv, hb);
    int cap = n_groups;
    for (int id = 1; id < 65536; id++) cap += (ha[id] || hb[id]);
    vp_seg_score *out = calloc(cap ? (size_t)cap : 1u, sizeof *out);
    vp_status st = out ? VP_OK : vp_error_set(VP_ERR_MEM, "evaluate: out of memory");
    for (int id = 1; !st && id < 65536; id++) {
        if (!ha[id] && !hb[id]) continue;
        vp_seg_score *s = &out[(*n)++];
        s->id = (uint16_t)id;
        const vp_tissue *t = vp_tissue_table_find_id(&ref->tissues, (uint16_t)id);
        if (!t) t = vp_tissue_table_find_id(&seg->tissues, (uint16_t)id);
        if (t) snprintf(s->name, sizeof s->name, "%s", t->name);
        else snprintf(s->name, sizeof s->name, "id%d", id);
        member[id] = 1;
        score_of(seg, ref, member, s);
        member[id] = 0;
    }
    for (int g = 0; !st && g < n_groups; g++) {
        const char *eq = strchr(groups[g], '=');
        if (!eq || eq == groups[g]) {
            st = vp_error_set(VP_ERR_ARG, "evaluate: group '%s' is not NAME=a+b+c", groups[g]);
            break;
        }
        memset(member, 0, 65536);
        char buf[1024];
        snprintf(buf, sizeof buf, "%s", eq + 1);
        for (char *save = NULL, *tok = strtok_r(buf, "+", &save); tok; tok = strtok_r(NULL, "+", &save)) {
            const vp_tissue *t = vp_tissue_table_find_name(&ref->tissues, tok);
            if (!t) t = vp_tissue_table_find_name(&seg->tissues, tok);
            if (!t) {
                st = vp_error_set(VP_ERR_ARG, "evaluate: group '%s': unknown tissue '%s'", groups[g], tok);
                break;
            }
            member[t->id] = 1;
        }
        if (st) break;
        vp_seg_score *s = &out[(*n)++];
        s->id = 0;
        snprintf(s->name, sizeof s->name, "%.*s", (int)(eq - groups[g] < VP_NAME_MAX - 1 ? eq - groups[g] : VP_NAME_MAX - 1),
                 groups[g]);
        score_of(seg, ref, member, s);
    }
    free(ha), free(hb), free(member);
    if (st) {
        free(out);
        *n = 0;
        return st;
    }
    *scores = out;
    return VP_OK;
}
