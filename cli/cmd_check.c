/* `voxphantom check FILE...`: the manifold, orientation, intersection and quality report of each
 * mesh (each tissue of a multi-tissue file) and the crossings between them; exit 1 on a defect. */
#include <cjson/cJSON.h>
#include <stdlib.h>

#include "vp_cli.h"
#include "vp_mesh_io.h"
#include "vp_surface.h"

static const vp_opt_def opts[] = {{"json", 0, NULL, "print JSON instead of text"},
                                  {"no-cross", 0, NULL, "skip the intersection test between the meshes"},
                                  VP_OPT_END};

typedef struct {
    vp_mesh m;
    char label[600];
} item;

static int run(const vp_cmd *cmd, vp_opts *o)
{
    if (o->n_pos < 1) return vp_cli_usage_error(cmd, "expected one or more mesh files");
    item *it = NULL;
    int n = 0, rc = 0;
    for (int i = 0; i < o->n_pos; i++) {
        vp_mesh m;
        if (vp_mesh_read(o->pos[i], &m)) {
            rc = vp_cli_fail(cmd);
            goto out;
        }
        vp_mesh *parts;
        int np;
        vp_status s = vp_mesh_split_tissues(&m, &parts, &np);
        vp_mesh_free(&m);
        if (s) {
            rc = vp_cli_fail(cmd);
            goto out;
        }
        item *ni = realloc(it, sizeof(item) * (size_t)(n + np));
        if (!ni) {
            free(parts);
            rc = vp_cli_fail(cmd);
            goto out;
        }
        it = ni;
        for (int k = 0; k < np; k++) {
            it[n].m = parts[k];
            if (np > 1) snprintf(it[n].label, sizeof it[n].label, "%s (tissue %u)", o->pos[i], parts[k].tissue[0]);
            else snprintf(it[n].label, sizeof it[n].label, "%s", o->pos[i]);
            n++;
        }
        free(parts);
    }
    int json = vp_opts_has(o, "json");
    cJSON *root = json ? cJSON_CreateObject() : NULL, *arr = json ? cJSON_AddArrayToObject(root, "meshes") : NULL;
    int64_t defects = 0;
    for (int i = 0; i < n; i++) {
        vp_mesh_report r;
        if (vp_mesh_check(&it[i].m, &r)) {
            rc = vp_cli_fail(cmd);
            cJSON_Delete(root);
            goto out;
        }
        defects += vp_mesh_report_defects(&r);
        if (json) cJSON_AddItemToArray(arr, vp_mesh_report_json(&r, it[i].label));
        else vp_mesh_report_print(stdout, &r, it[i].label);
    }
    cJSON *cr = json ? cJSON_AddArrayToObject(root, "crossings") : NULL;
    if (n > 1 && !vp_opts_has(o, "no-cross")) {
        const vp_mesh **ms = malloc(sizeof(vp_mesh *) * (size_t)n);
        int64_t *cross = calloc((size_t)n * (size_t)n, sizeof(int64_t));
        for (int i = 0; ms && i < n; i++) ms[i] = &it[i].m;
        if (!ms || !cross || vp_mesh_crossings(ms, n, cross)) {
            free(ms), free(cross);
            rc = vp_cli_fail(cmd);
            cJSON_Delete(root);
            goto out;
        }
        for (int i = 0; i < n; i++)
            for (int j = i + 1; j < n; j++) {
                int64_t x = cross[i * n + j];
                defects += x;
                if (json) {
                    cJSON *c = cJSON_CreateObject();
                    cJSON_AddStringToObject(c, "a", it[i].label);
                    cJSON_AddStringToObject(c, "b", it[j].label);
                    cJSON_AddNumberToObject(c, "crossing_face_pairs", (double)x);
                    cJSON_AddItemToArray(cr, c);
                } else if (x || n <= 8)
                    printf("%s x %s: %lld crossing face pairs\n", it[i].label, it[j].label, (long long)x);
            }
        free(ms), free(cross);
    }
    if (json) {
        cJSON_AddNumberToObject(root, "defects", (double)defects);
        char *txt = cJSON_Print(root);
        if (txt) puts(txt);
        free(txt);
        cJSON_Delete(root);
    } else printf("%s: %lld defect(s)\n", defects ? "FAILED" : "passed", (long long)defects);
    rc = defects ? 1 : 0;
out:
    for (int i = 0; i < n; i++) vp_mesh_free(&it[i].m);
    free(it);
    return rc;
}

const vp_cmd vp_cmd_check = {
    "check", "check FILE... [--json]", "mesh checks: manifold, orientation, intersections, quality",
    "Each FILE (.stl .nas .bdf .obj .ply .off .asc) is one mesh, or one per tissue when it carries several\n"
    "(NASTRAN PIDs, STL solids). Counts boundary edges (holes), non-manifold edges and vertices, duplicate\n"
    "and degenerate faces, inconsistently oriented edges, inward normals (signed volume and ray parity),\n"
    "self-intersections, and face pairs crossing between the meshes given (shared coincident faces do not\n"
    "count). Reports triangles, nodes, min/mean quality q = 2 r_in/r_out with a histogram, mean triangle\n"
    "area, volume, area and genus. Exit status 1 when any defect is found.",
    opts, run};
