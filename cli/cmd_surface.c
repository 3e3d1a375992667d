/* `voxphantom surface LABELS -o DIR`: one closed, outward, 2-manifold surface per tissue (or
 * region), all taken from one multi-material surface that is smoothed and decimated as a whole (so
 * they share their interfaces and never cross), written as STL / NASTRAN / OBJ / PLY / OFF, all
 * files or none (vp_surfaces_write: NASTRAN files are checked again after rounding to their
 * precision). A thin layer: the options, then the library's steps. */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include "vp_cli.h"
#include "vp_labels_io.h"
#include "vp_log.h"
#include "vp_memory.h"
#include "vp_mesh_io.h"
#include "vp_surface.h"

static const vp_opt_def opts[] = {
    {"output", 'o', "DIR", "output folder (created if missing)", NULL, VP_OPT_REQUIRED},
    {"only", 0, "LIST", "tissue names or ids to mesh, comma-separated (default: every tissue present)"},
    {"regions", 0, NULL, "surfaces of the atlas regions instead of the tissues"},
    {"format", 0, "LIST", "stl,nas,obj,ply,off", "stl"},
    {"target-triangles", 'n', "N", "decimate each tissue's surface to N triangles"},
    {"reduction", 0, "R", "decimate each surface to the fraction R of its triangles (0 < R < 1)"},
    {"smooth", 0, "METHOD:N", "hc:N (alpha 0.1, beta 0.6), taubin:N or laplace:N iterations (default none)"},
    {"nas-field", 0, "FIELD", "NASTRAN field format: small, large or free", "small"},
    {"precision", 0, "D", "NASTRAN decimals of the coordinates, 3 as in the study", "3"},
    {"stl-ascii", 0, NULL, "ASCII STL instead of binary"},
    {"combined", 0, NULL, "also write all surfaces into one file per format (tissues.EXT)"},
    {"tissues", 'T', "TSV", "tissue table for a label file that carries none"},
    {"json", 0, NULL, "print the per-surface report as JSON"},
    {"level-sets", 0, NULL, "fit the nodes onto the level sets the volume carries (.vdb from phantom or voxelize)"},
    VP_OPT_DEPRECATED("out", 0, "output"),
    VP_OPT_DEPRECATED("tissue-table", 0, "tissues"),
    VP_OPT_DEPRECATED(NULL, 't', "only"),
    VP_OPT_DEPRECATED(NULL, 'f', "format"),
    VP_OPT_END};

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
    a->dir = vp_opts_get(o, "output");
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
    const char *field = vp_opts_value(o, "nas-field");
    if (field) {
        if (!strcasecmp(field, "small")) w->write.nas_field = VP_NAS_SMALL;
        else if (!strcasecmp(field, "large")) w->write.nas_field = VP_NAS_LARGE;
        else if (!strcasecmp(field, "free")) w->write.nas_field = VP_NAS_FREE;
        else return vp_cli_usage_error(cmd, "--nas-field: '%s' is not small, large or free", field);
    }
    char buf[256];
    snprintf(buf, sizeof buf, "%s", vp_opts_value(o, "format"));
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

/* --only as ids of tab into *only (malloc'd, at most 1024), *n; no --only: *only NULL (every tissue
 * present). A name or id that tab lacks is a usage error. */
static int only_ids(const vp_cmd *cmd, const vp_tissue_table *tab, const char *list, uint16_t **only, int *n)
{
    *only = NULL, *n = 0;
    if (!list) return 0;
    uint16_t *chosen = malloc(sizeof(uint16_t) * 1024);
    if (!chosen) return vp_cli_fail(cmd);
    int nc = 0;
    char buf[4096];
    snprintf(buf, sizeof buf, "%s", list);
    for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
        const vp_tissue *t = vp_tissue_table_find_name(tab, tok);
        char *e;
        long v = strtol(tok, &e, 10);
        if (!t && !*e && v > 0 && v < 65536) t = vp_tissue_table_find_id(tab, (uint16_t)v);
        if (!t) {
            free(chosen);
            return vp_cli_usage_error(cmd, "--only: '%s' is not in the table of %s", tok, "the label volume");
        }
        if (nc < 1024) chosen[nc++] = t->id;
    }
    *only = chosen, *n = nc;
    return 0;
}

static void report_json(const vp_surface_set *S, int64_t nas_left)
{
    const vp_surface_info *inf = S->info;
    const int64_t *cross = S->crossings;
    const int nj = S->n;
    cJSON *root = cJSON_CreateObject(), *arr = cJSON_AddArrayToObject(root, "surfaces");
    for (int i = 0; i < nj; i++) {
        cJSON *r = vp_mesh_report_json(&inf[i].report, S->meshes[i].name);
        cJSON_AddNumberToObject(r, "id", S->id[i]);
        cJSON_AddNumberToObject(r, "triangles_extracted", inf[i].nt_extracted);
        cJSON_AddNumberToObject(r, "q_min_extracted", inf[i].q_min_extracted);
        cJSON_AddNumberToObject(r, "voxel_volume_mm3", inf[i].volume_voxels_mm3);
        cJSON_AddItemToArray(arr, r);
    }
    cJSON *cr = cJSON_AddArrayToObject(root, "crossings");
    for (int p = 0; p < nj * nj; p++)
        if (cross[p]) {
            cJSON *c = cJSON_CreateObject();
            cJSON_AddStringToObject(c, "a", S->meshes[p / nj].name);
            cJSON_AddStringToObject(c, "b", S->meshes[p % nj].name);
            cJSON_AddNumberToObject(c, "crossing_face_pairs", (double)cross[p]);
            cJSON_AddItemToArray(cr, c);
        }
    cJSON_AddNumberToObject(root, "defects", (double)S->defects);
    cJSON_AddNumberToObject(root, "nastran_defects_after_rounding", (double)nas_left);
    cJSON_AddNumberToObject(root, "seconds", S->seconds);
    char *txt = cJSON_Print(root);
    if (txt) puts(txt);
    free(txt);
    cJSON_Delete(root);
}

static void report_text(const vp_surface_set *S, const char *dir)
{
    printf("%-16s %5s %10s %9s %7s %7s %12s %12s %7s\n", "surface", "id", "extracted", "triangles", "q_min0", "q_min",
           "volume_mm3", "voxels_mm3", "defects");
    for (int i = 0; i < S->n; i++) {
        const vp_surface_info *I = &S->info[i];
        printf("%-16s %5u %10d %9d %7.3f %7.3f %12.1f %12.1f %7lld\n", S->meshes[i].name, S->id[i], I->nt_extracted,
               I->report.triangles, I->q_min_extracted, I->q_min_final, I->report.signed_volume_mm3, I->volume_voxels_mm3,
               (long long)vp_mesh_report_defects(&I->report));
    }
    printf("%d surfaces in %.1f s -> %s; %lld defect(s)\n", S->n, S->seconds, dir, (long long)S->defects);
}

/* --tissues names a tissue table, as in every command. Until the next release a value that is no
 * file and looks like no path is the old `--tissues A,B` (now --only), with a note on stderr. */
static void old_tissues_list(const vp_opts *o, const char **table, const char **only)
{
    *table = vp_opts_get(o, "tissues"), *only = vp_opts_get(o, "only");
    const char *t = *table;
    size_t n = t ? strlen(t) : 0;
    if (!t || *only || access(t, F_OK) == 0 || strchr(t, '/') || (n > 4 && strcasecmp(t + n - 4, ".tsv") == 0)) return;
    fprintf(stderr, "voxphantom surface: --tissues LIST is deprecated and goes in the next release; use --only LIST "
                    "(-T/--tissues names a tissue table)\n");
    *only = t, *table = NULL;
}

/* The steps: options, labels and the tissues asked for, the surfaces and their crossings
 * (vp_surface_set_make), the files (all or none), the report. Exit status 1 when a surface written
 * keeps a defect. */
static int run(const vp_cmd *cmd, vp_opts *o)
{
    surface_args a;
    int rc = parse_args(cmd, o, &a);
    if (rc) return rc;
    const char *table, *list;
    old_tissues_list(o, &table, &list);
    vp_labels L;
    if (vp_labels_read(o->pos[0], table, &L)) return vp_cli_fail(cmd);
    if (a.regions && !L.regions) {
        vp_labels_free(&L);
        vp_error_set(VP_ERR_ARG, "%s: --regions given but the volume has no region layer", o->pos[0]);
        return vp_cli_fail(cmd);
    }
    const uint16_t *ids = a.regions ? L.regions : L.labels;
    if (vp_opts_has(o, "level-sets")) {
        /* region ids are not the geometry's tissues */
        const char *why = a.regions      ? "--regions surfaces have no tissue level sets"
                          : !L.geometry ? "the volume carries no level sets"
                                        : NULL;
        if (why) {
            vp_labels_free(&L);
            vp_error_set(VP_ERR_ARG, "%s: --level-sets given but %s", o->pos[0], why);
            return vp_cli_fail(cmd);
        }
        a.make.geometry = L.geometry;
    }
    const vp_tissue_table *tab = a.regions ? &L.regions_table : &L.tissues;
    uint16_t *only = NULL;
    int n_only = 0;
    rc = only_ids(cmd, tab, list, &only, &n_only);
    vp_surface_set S;
    vp_surface_set_init(&S);
    vp_tune_allocator(); /* the chain's passes allocate and free arrays of hundreds of MB */
    vp_status st = rc ? VP_OK : vp_surface_set_make(ids, &L.grid, tab, only, n_only, &a.make, &S);
    if (st) {
        char msg[512];
        snprintf(msg, sizeof msg, "%s", vp_error_message());
        vp_error_set(st, "%s: %s", o->pos[0], msg);
        rc = vp_cli_fail(cmd);
    }
    int64_t nas_left = 0;
    if (!rc && vp_surfaces_write(S.meshes, S.n, a.dir, &a.write, &nas_left)) rc = vp_cli_fail(cmd);
    if (!rc && a.json) report_json(&S, nas_left);
    else if (!rc) report_text(&S, a.dir);
    if (!rc && (S.defects || nas_left)) {
        rc = 1;
        fprintf(stderr, "voxphantom surface: %lld defect(s) in the surfaces written (see the report)\n",
                (long long)(S.defects + nas_left));
    }
    vp_surface_set_free(&S);
    free(only);
    vp_labels_free(&L);
    return rc;
}

const vp_cmd vp_cmd_surface = {
    "surface", "surface LABELS -o DIR [--only A,B] [--format stl,nas,obj] [--target-triangles N | --reduction R] [--smooth hc:2]",
    "closed tissue surfaces (STL, NASTRAN, OBJ, PLY, OFF) from a label volume",
    "Every interface of the label volume is extracted once (multi-material marching tetrahedra,\n"
    "docs/surface.md) with the tissue on each side; components under 1 % of a tissue's largest are first\n"
    "given to their neighbour. Optional smoothing (HC alpha 0.1 beta 0.6) and quadric decimation (targets per\n"
    "tissue) act on that shared surface, junction curves where three tissues meet move only along\n"
    "themselves; then each tissue's closed, outward, 2-manifold surface is taken from it, so touching\n"
    "tissues share nodes and faces and never cross. Each is checked, and the crossings between all of them\n"
    "counted. NASTRAN files (GRID/CTRIA3, PID = tissue id) are rounded to --precision decimals and checked\n"
    "again. Exit status 1 when a written surface still has a defect or two surfaces cross.\n"
    "With --level-sets (a .vdb from `phantom` or `voxelize --mesh` carries them), each node between two\n"
    "voxel centres moves along their edge to where the level sets put the interface (at most a quarter of\n"
    "the edge from its midpoint) before smoothing, and the exact flat stage of the decimation is skipped.\n"
    "Until the next release --tissues A,B (no file: the old spelling of --only) is read as --only A,B.",
    opts, run};
