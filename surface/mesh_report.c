/* The mesh report as text (the columns of the study's Table 4.1 plus the defect counts) and as
 * JSON for scripts. */
#include <cjson/cJSON.h>

#include "vp_surface.h"

static const char *const defect_names[] = {"boundary_edges",   "nonmanifold_edges",  "nonmanifold_vertices",
                                           "duplicate_faces",  "degenerate_faces",   "inconsistent_edges",
                                           "self_intersections", "inward_components"};

static void defect_values(const vp_mesh_report *r, double v[8])
{
    v[0] = (double)r->boundary_edges, v[1] = (double)r->nonmanifold_edges, v[2] = (double)r->nonmanifold_vertices;
    v[3] = (double)r->duplicate_faces, v[4] = (double)r->degenerate_faces, v[5] = (double)r->inconsistent_edges;
    v[6] = (double)r->self_intersections, v[7] = r->inward_components;
}

struct cJSON *vp_mesh_report_json(const vp_mesh_report *r, const char *name)
{
    cJSON *o = cJSON_CreateObject();
    if (!o) return NULL;
    cJSON_AddStringToObject(o, "name", name);
    cJSON_AddNumberToObject(o, "triangles", r->triangles);
    cJSON_AddNumberToObject(o, "nodes", r->nodes);
    double v[8];
    defect_values(r, v);
    for (int i = 0; i < 8; i++) cJSON_AddNumberToObject(o, defect_names[i], v[i]);
    cJSON_AddBoolToObject(o, "inward_normals", r->signed_volume_mm3 < 0 || r->inward_components > 0);
    cJSON_AddNumberToObject(o, "defects", (double)vp_mesh_report_defects(r));
    cJSON_AddNumberToObject(o, "components", r->components);
    cJSON_AddNumberToObject(o, "genus", (double)r->genus);
    cJSON_AddNumberToObject(o, "volume_mm3", r->signed_volume_mm3);
    cJSON_AddNumberToObject(o, "area_mm2", r->area_mm2);
    cJSON_AddNumberToObject(o, "mean_triangle_area_mm2", r->mean_area_mm2);
    cJSON_AddNumberToObject(o, "q_min", r->q_min);
    cJSON_AddNumberToObject(o, "q_mean", r->q_mean);
    cJSON *h = cJSON_AddArrayToObject(o, "q_histogram");
    for (int i = 0; i < VP_QHIST_BINS; i++) cJSON_AddItemToArray(h, cJSON_CreateNumber((double)r->q_hist[i]));
    return o;
}

void vp_mesh_report_print(FILE *fp, const vp_mesh_report *r, const char *name)
{
    int64_t d = vp_mesh_report_defects(r);
    fprintf(fp, "%s: %s\n", name, d ? "DEFECTS" : "ok (closed, outward, 2-manifold, no self-intersections)");
    fprintf(fp, "  triangles %d  nodes %d  components %d  genus %ld\n", r->triangles, r->nodes, r->components, r->genus);
    fprintf(fp, "  volume %.1f mm^3  area %.1f mm^2  mean triangle area %.3f mm^2\n", r->signed_volume_mm3, r->area_mm2,
            r->mean_area_mm2);
    fprintf(fp, "  quality q = 2 r_in/r_out: min %.3f  mean %.3f  histogram (0.1 bins)", r->q_min, r->q_mean);
    for (int i = 0; i < VP_QHIST_BINS; i++) fprintf(fp, " %lld", (long long)r->q_hist[i]);
    fprintf(fp, "\n");
    double v[8];
    defect_values(r, v);
    fprintf(fp, "  ");
    for (int i = 0; i < 8; i++) fprintf(fp, "%s %.0f%s", defect_names[i], v[i], i < 7 ? "  " : "\n");
    if (r->signed_volume_mm3 < 0) fprintf(fp, "  normals point inward (negative signed volume)\n");
}
