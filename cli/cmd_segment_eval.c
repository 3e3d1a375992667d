/* `voxphantom segment-eval`: per-tissue Dice coefficient and volume difference of a segmentation
 * against a reference label volume on the same grid, as a table or JSON. */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>

#include "vp_cli.h"
#include "vp_labels_io.h"
#include "vp_segment.h"

static const vp_opt_def opts[] = {
    {"group", 'g', "NAME=a+b", "also score the union of tissues a, b, ... as NAME; repeatable"},
    {"json", 0, NULL, "print JSON"},
    VP_OPT_END};

static int run(const vp_cmd *cmd, vp_opts *o)
{
    if (o->n_pos != 2) return vp_cli_usage_error(cmd, "expects SEGMENTATION and REFERENCE label volumes");
    vp_labels a, b;
    if (vp_labels_read(o->pos[0], NULL, &a)) return vp_cli_fail(cmd);
    if (vp_labels_read(o->pos[1], NULL, &b)) {
        vp_labels_free(&a);
        return vp_cli_fail(cmd);
    }
    const char *groups[64];
    int ng = vp_opts_all(o, "group", groups, 64);
    vp_seg_score *s = NULL;
    int n = 0, rc = 0;
    if (!vp_grid_equal(&a.grid, &b.grid, 1e-3)) {
        vp_error_set(VP_ERR_ARG, "%s and %s: grids differ (dims, spacing or origin)", o->pos[0], o->pos[1]);
        rc = vp_cli_fail(cmd);
    } else if (vp_seg_evaluate(&a, &b, groups, ng, &s, &n)) {
        rc = vp_cli_fail(cmd);
    } else if (vp_opts_has(o, "json")) {
        cJSON *root = cJSON_CreateObject(), *arr = cJSON_AddArrayToObject(root, "tissues");
        for (int i = 0; i < n; i++) {
            cJSON *t = cJSON_CreateObject();
            if (s[i].id) cJSON_AddNumberToObject(t, "id", s[i].id);
            else cJSON_AddBoolToObject(t, "group", 1);
            cJSON_AddStringToObject(t, "name", s[i].name);
            cJSON_AddNumberToObject(t, "dice", s[i].dice);
            cJSON_AddNumberToObject(t, "volume_ml", s[i].vol_seg_ml);
            cJSON_AddNumberToObject(t, "reference_volume_ml", s[i].vol_ref_ml);
            cJSON_AddNumberToObject(t, "volume_difference_pct", s[i].vol_diff_pct);
            cJSON_AddItemToArray(arr, t);
        }
        char *txt = cJSON_Print(root);
        puts(txt);
        free(txt);
        cJSON_Delete(root);
    } else {
        printf("%-6s %-20s %8s %12s %12s %9s\n", "id", "tissue", "dice", "volume_ml", "ref_ml", "diff_%");
        for (int i = 0; i < n; i++) {
            char id[16];
            snprintf(id, sizeof id, s[i].id ? "%u" : "group", s[i].id);
            printf("%-6s %-20s %8.4f %12.3f %12.3f %9.2f\n", id, s[i].name, s[i].dice, s[i].vol_seg_ml, s[i].vol_ref_ml,
                   s[i].vol_diff_pct);
        }
    }
    free(s);
    vp_labels_free(&a);
    vp_labels_free(&b);
    return rc;
}

const vp_cmd vp_cmd_segment_eval = {
    "segment-eval", "segment-eval SEGMENTATION REFERENCE [--group NAME=a+b] [--json]",
    "per-tissue Dice and volume difference of a segmentation against a reference", NULL, opts, run};
