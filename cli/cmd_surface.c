/* `voxphantom surface LABELS --out DIR`: one closed, outward, 2-manifold surface per tissue (or
 * region), all taken from one multi-material surface that is smoothed and decimated as a whole (so
 * they share their interfaces and never cross), written as STL / NASTRAN / OBJ / PLY / OFF, all
 * files or none (vp_surfaces_write: NASTRAN files are checked again after rounding to their
 * precision). A thin layer: the options, then the library's steps. */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "vp_cli.h"
#include "vp_labels_io.h"
#include "vp_log.h"
#include "vp_memory.h"
#include "vp_mesh_io.h"
#include "vp_surface.h"

static const vp_opt_def opts[] = {
    {"out", 'o', "DIR", "output folder (created if missing) (required)"},
    {"tissues", 't', "LIST", "tissue names or ids, comma-separated (default: every tissue present)"},
    {"regions", 0, NULL, "surfaces of the atlas regions instead of the tissues"},
    {"format", 'f', "LIST", "stl,nas,obj,ply,off (default stl)"},
    {"target-triangles", 'n', "N", "decimate each tissue's surface to N triangles"},
    {"reduction", 0, "R", "decimate each surface to the fraction R of its triangles (0 < R < 1)"},
    {"smooth", 0, "METHOD:N", "hc:N (alpha 0.1, beta 0.6), taubin:N or laplace:N iterations (default none)"},
    {"nas-field", 0, "FIELD", "NASTRAN field format: small, large or free (default small)"},
    {"precision", 0, "D", "NASTRAN decimals of the coordinates (default 3, as in the study)"},
    {"stl-ascii", 0, NULL, "ASCII STL instead of binary"},
    {"combined", 0, NULL, "also write all surfaces into one file per format (tissues.EXT)"},
    {"tissue-table", 0, "TSV", "tissue table for a label file that carries none"},
    {"json", 0, NULL, "print the per-surface report as JSON"},
    VP_OPT_END};

/* A surface to make: the tissue (or region) id and the name its files take. */
typedef struct {
    uint16_t id;
    char name[VP_NAME_MAX];
} job;

/* What the options ask for. */
typedef struct {
    const char *dir;
    vp_surface_opts make;
    vp_surfaces_write_opts write;
    int regions, json;
} surface_args;

static int parse_args(const vp_cmd *cmd, vp_opts *o, surface_args *a)
{
    if (o->n_pos != 1) return vp_cli_usage_error(cmd, "expected one label volume");
    a->dir = vp_opts_get(o, "out");
    if (!a->dir) return vp_cli_usage_error(cmd, "--out DIR is required");
    vp_surface_opts *so = &a->make;
    *so = vp_surface_defaults();
    if (vp_opts_int(o, "target-triangles", &so->target_triangles) || vp_opts_double(o, "reduction", &so->reduction))
        return vp_cli_fail(cmd);
    if (vp_opts_has(o, "target-triangles") && vp_opts_has(o, "reduction"))
        return vp_cli_usage_error(cmd, "give --target-triangles or --reduction, not both");
    if (vp_opts_has(o, "target-triangles") && so->target_triangles < 4)
        return vp_cli_usage_error(cmd, "--target-triangles must be at least 4");
    if (vp_opts_has(o, "reduction") && !(so->reduction > 0 && so->reduction < 1))
        return vp_cli_usage_error(cmd, "--reduction must lie between 0 and 1");
    if (vp_opts_has(o, "smooth") && vp_smooth_parse(vp_opts_get(o, "smooth"), &so->smooth, &so->smooth_iters))
        return vp_cli_fail(cmd);
    vp_surfaces_write_opts *w = &a->write;
    *w = vp_surfaces_write_defaults();
    w->write.stl_ascii = vp_opts_has(o, "stl-ascii");
    if (vp_opts_int(o, "precision", &w->write.nas_decimals)) return vp_cli_fail(cmd);
    if (w->write.nas_decimals < 0 || w->write.nas_decimals > 12) return vp_cli_usage_error(cmd, "--precision must be 0..12");
    const char *field = vp_opts_get(o, "nas-field");
    if (field) {
        if (!strcasecmp(field, "small")) w->write.nas_field = VP_NAS_SMALL;
        else if (!strcasecmp(field, "large")) w->write.nas_field = VP_NAS_LARGE;
        else if (!strcasecmp(field, "free")) w->write.nas_field = VP_NAS_FREE;
        else return vp_cli_usage_error(cmd, "--nas-field: '%s' is not small, large or free", field);
    }
    char buf[256];
    snprintf(buf, sizeof buf, "%s", vp_opts_get(o, "format") ? vp_opts_get(o, "format") : "stl");
    w->n_formats = 0;
    for (char *tok = strtok(buf, ","); tok && w->n_formats < 8; tok = strtok(NULL, ",")) {
        vp_mesh_format f = vp_mesh_format_from_name(tok);
        if (f == VP_MESH_FMT_UNKNOWN || f == VP_MESH_FMT_ASC)
            return vp_cli_usage_error(cmd, "--format: '%s' is not stl, nas, obj, ply or off", tok);
        w->formats[w->n_formats++] = f;
    }
    w->combined = vp_opts_has(o, "combined");
    a->regions = vp_opts_has(o, "regions");
    a->json = vp_opts_has(o, "json");
    return 0;
}

static int select_ids(const vp_cmd *cmd, const vp_labels *L, const vp_tissue_table *tab, const uint16_t *ids,
                      const char *list, job **jobs, int *n)
{
    uint8_t *present = calloc(65536, 1);
    if (!present) return vp_cli_fail(cmd);
    size_t nv = vp_grid_count(&L->grid);
    for (size_t i = 0; i < nv; i++) present[ids[i]] = 1;
    present[0] = 0;
    job *J = NULL;
    int cap = 0, k = 0;
    uint16_t chosen[1024];
    int nc = 0;
    if (list) {
        char buf[4096];
        snprintf(buf, sizeof buf, "%s", list);
        for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
            const vp_tissue *t = vp_tissue_table_find_name(tab, tok);
            char *e;
            long v = strtol(tok, &e, 10);
            if (!t && !*e && v > 0 && v < 65536) t = vp_tissue_table_find_id(tab, (uint16_t)v);
            if (!t) {
                free(present);
                return vp_cli_usage_error(cmd, "--tissues: '%s' is not in the table of %s", tok, "the label volume");
            }
            if (nc < 1024) chosen[nc++] = t->id;
        }
    } else
        for (unsigned id = 1; id < 65536 && nc < 1024; id++)
            if (present[id]) chosen[nc++] = (uint16_t)id;
    for (int i = 0; i < nc; i++) {
        if (!present[chosen[i]]) {
            const vp_tissue *t = vp_tissue_table_find_id(tab, chosen[i]);
            vp_log_warn("surface: %s has no voxels; skipped", t ? t->name : "?");
            continue;
        }
        if (k == cap) {
            cap = cap ? 2 * cap : 32;
            job *nj = realloc(J, sizeof(job) * (size_t)cap);
            if (!nj) break;
            J = nj;
        }
        memset(&J[k], 0, sizeof(job));
        J[k].id = chosen[i];
        const vp_tissue *t = vp_tissue_table_find_id(tab, chosen[i]);
        if (t) snprintf(J[k].name, sizeof J[k].name, "%s", t->name);
        else snprintf(J[k].name, sizeof J[k].name, "id%u", chosen[i]);
        k++;
    }
    free(present);
    *jobs = J, *n = k;
    return 0;
}

/* The jobs' surfaces, all from one multi-material surface (vp_surfaces_make), named after them;
 * ms and inf: nj entries each. */
static vp_status make_surfaces(const uint16_t *ids, const vp_grid *g, const vp_surface_opts *so, const job *J, int nj,
                               vp_mesh *ms, vp_surface_info *inf)
{
    uint16_t *sel = malloc(sizeof(uint16_t) * (size_t)nj);
    if (!sel) return vp_error_set(VP_ERR_MEM, "surface: out of memory");
    for (int i = 0; i < nj; i++) sel[i] = J[i].id;
    vp_tune_allocator(); /* the chain's passes allocate and free arrays of hundreds of MB */
    vp_status st = vp_surfaces_make(ids, g, sel, nj, so, ms, inf);
    for (int i = 0; !st && i < nj; i++) snprintf(ms[i].name, sizeof ms[i].name, "%s", J[i].name);
    free(sel);
    return st;
}

/* Crossing face pairs between every two surfaces into cross (nj x nj, the diagonal 0: each
 * surface's self-intersections are in its report), each pair that crosses warned about; *sum: all. */
static vp_status count_crossings(const job *J, const vp_mesh *ms, int nj, int64_t *cross, int64_t *sum)
{
    const vp_mesh **mp = malloc(sizeof(vp_mesh *) * (size_t)nj);
    if (!mp) return vp_error_set(VP_ERR_MEM, "surface: out of memory");
    for (int i = 0; i < nj; i++) mp[i] = &ms[i];
    vp_status s = vp_mesh_crossings(mp, nj, cross);
    free(mp);
    if (s) return s;
    *sum = 0;
    for (int i = 0; i < nj; i++) cross[i * nj + i] = 0;
    for (int p = 0; p < nj * nj; p++)
        if (cross[p]) {
            vp_log_warn("surface: %s and %s cross in %lld face pairs", J[p / nj].name, J[p % nj].name, (long long)cross[p]);
            *sum += cross[p];
        }
    return VP_OK;
}

static void report_json(const job *J, const vp_surface_info *inf, int nj, const int64_t *cross, int64_t defects,
                        int64_t nas_left, double seconds)
{
    cJSON *root = cJSON_CreateObject(), *arr = cJSON_AddArrayToObject(root, "surfaces");
    for (int i = 0; i < nj; i++) {
        cJSON *r = vp_mesh_report_json(&inf[i].report, J[i].name);
        cJSON_AddNumberToObject(r, "id", J[i].id);
        cJSON_AddNumberToObject(r, "triangles_extracted", inf[i].nt_extracted);
        cJSON_AddNumberToObject(r, "q_min_extracted", inf[i].q_min_extracted);
        cJSON_AddNumberToObject(r, "voxel_volume_mm3", inf[i].volume_voxels_mm3);
        cJSON_AddItemToArray(arr, r);
    }
    cJSON *cr = cJSON_AddArrayToObject(root, "crossings");
    for (int p = 0; p < nj * nj; p++)
        if (cross[p]) {
            cJSON *c = cJSON_CreateObject();
            cJSON_AddStringToObject(c, "a", J[p / nj].name);
            cJSON_AddStringToObject(c, "b", J[p % nj].name);
            cJSON_AddNumberToObject(c, "crossing_face_pairs", (double)cross[p]);
            cJSON_AddItemToArray(cr, c);
        }
    cJSON_AddNumberToObject(root, "defects", (double)defects);
    cJSON_AddNumberToObject(root, "nastran_defects_after_rounding", (double)nas_left);
    cJSON_AddNumberToObject(root, "seconds", seconds);
    char *txt = cJSON_Print(root);
    if (txt) puts(txt);
    free(txt);
    cJSON_Delete(root);
}

static void report_text(const job *J, const vp_surface_info *inf, int nj, const char *dir, int64_t defects,
                        double seconds)
{
    printf("%-16s %5s %10s %9s %7s %7s %12s %12s %7s\n", "surface", "id", "extracted", "triangles", "q_min0", "q_min",
           "volume_mm3", "voxels_mm3", "defects");
    for (int i = 0; i < nj; i++) {
        const vp_surface_info *I = &inf[i];
        printf("%-16s %5u %10d %9d %7.3f %7.3f %12.1f %12.1f %7lld\n", J[i].name, J[i].id, I->nt_extracted,
               I->report.triangles, I->q_min_extracted, I->q_min_final, I->report.signed_volume_mm3, I->volume_voxels_mm3,
               (long long)vp_mesh_report_defects(&I->report));
    }
    printf("%d surfaces in %.1f s -> %s; %lld defect(s)\n", nj, seconds, dir, (long long)defects);
}

/* The steps: options, labels and the tissues to mesh, the surfaces, their crossings, the files
 * (all or none), the report. Exit status 1 when a surface written keeps a defect. */
static int run(const vp_cmd *cmd, vp_opts *o)
{
    surface_args a;
    int rc = parse_args(cmd, o, &a);
    if (rc) return rc;
    vp_labels L;
    if (vp_labels_read(o->pos[0], vp_opts_get(o, "tissue-table"), &L)) return vp_cli_fail(cmd);
    if (a.regions && !L.regions) {
        vp_labels_free(&L);
        vp_error_set(VP_ERR_ARG, "%s: --regions given but the volume has no region layer", o->pos[0]);
        return vp_cli_fail(cmd);
    }
    const uint16_t *ids = a.regions ? L.regions : L.labels;
    job *J = NULL;
    int nj = 0;
    rc = select_ids(cmd, &L, a.regions ? &L.regions_table : &L.tissues, ids, vp_opts_get(o, "tissues"), &J, &nj);
    if (!rc && nj == 0) {
        vp_error_set(VP_ERR_ARG, "%s: no tissue to mesh", o->pos[0]);
        rc = vp_cli_fail(cmd);
    }
    vp_mesh *ms = rc ? NULL : calloc((size_t)nj, sizeof(vp_mesh));
    vp_surface_info *inf = rc ? NULL : calloc((size_t)nj, sizeof(vp_surface_info));
    int64_t *cross = rc ? NULL : calloc((size_t)nj * (size_t)nj, sizeof(int64_t));
    if (!rc && (!ms || !inf || !cross)) {
        vp_error_set(VP_ERR_MEM, "surface: out of memory");
        rc = vp_cli_fail(cmd);
    }
    double t0 = vp_time_now();
    vp_status st = rc ? VP_OK : make_surfaces(ids, &L.grid, &a.make, J, nj, ms, inf);
    double t_make = vp_time_now() - t0;
    if (st) {
        char msg[512];
        snprintf(msg, sizeof msg, "%s", vp_error_message());
        vp_error_set(st, "%s: %s", o->pos[0], msg);
        rc = vp_cli_fail(cmd);
    }
    int64_t defects = 0, crossings = 0, nas_left = 0;
    if (!rc && count_crossings(J, ms, nj, cross, &crossings)) rc = vp_cli_fail(cmd);
    for (int i = 0; !rc && i < nj; i++) defects += vp_mesh_report_defects(&inf[i].report);
    defects += crossings;
    if (!rc && vp_surfaces_write(ms, nj, a.dir, &a.write, &nas_left)) rc = vp_cli_fail(cmd);
    if (!rc && a.json) report_json(J, inf, nj, cross, defects, nas_left, t_make);
    else if (!rc) report_text(J, inf, nj, a.dir, defects, t_make);
    if (!rc && (defects || nas_left)) {
        rc = 1;
        fprintf(stderr, "voxphantom surface: %lld defect(s) in the surfaces written (see the report)\n",
                (long long)(defects + nas_left));
    }
    for (int i = 0; ms && i < nj; i++) vp_mesh_free(&ms[i]);
    free(ms), free(inf), free(cross), free(J);
    vp_labels_free(&L);
    return rc;
}

const vp_cmd vp_cmd_surface = {
    "surface", "surface LABELS --out DIR [--tissues A,B] [--format stl,nas,obj] [--target-triangles N | --reduction R] [--smooth hc:2]",
    "closed tissue surfaces (STL, NASTRAN, OBJ, PLY, OFF) from a label volume",
    "Every interface of the label volume is extracted once (multi-material marching tetrahedra,\n"
    "docs/surface.md) with the tissue on each side; components under 1 % of a tissue's largest are first\n"
    "given to their neighbour. Optional smoothing (HC alpha 0.1 beta 0.6) and quadric decimation (targets per\n"
    "tissue) act on that shared surface, junction curves where three tissues meet move only along\n"
    "themselves; then each tissue's closed, outward, 2-manifold surface is taken from it, so touching\n"
    "tissues share nodes and faces and never cross. Each is checked, and the crossings between all of them\n"
    "counted. NASTRAN files (GRID/CTRIA3, PID = tissue id) are rounded to --precision decimals and checked\n"
    "again. Exit status 1 when a written surface still has a defect or two surfaces cross.",
    opts, run};
