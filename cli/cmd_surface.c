/* `voxphantom surface LABELS --out DIR`: one closed, outward, 2-manifold surface per tissue (or
 * region), all taken from one multi-material surface that is smoothed and decimated as a whole (so
 * they share their interfaces and never cross), written as STL / NASTRAN / OBJ / PLY / OFF;
 * NASTRAN files are checked again after rounding to their precision. */
#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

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

typedef struct {
    uint16_t id;
    char name[VP_NAME_MAX];
    vp_mesh m;
    vp_surface_info info;
    vp_status st;
    char err[512];
} job;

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

/* Rounds a copy to the NASTRAN precision and checks it again; heals it when rounding broke it. */
static vp_status nastran_ready(const vp_mesh *m, int decimals, vp_mesh *out, int64_t *defects_left)
{
    vp_status s = vp_mesh_copy(out, m);
    if (s) return s;
    vp_mesh_round(out, decimals);
    vp_mesh_report r;
    if ((s = vp_mesh_check(out, &r))) return s;
    *defects_left = vp_mesh_report_defects(&r);
    if (*defects_left) {
        vp_log_warn("surface %s: %lld defect(s) after rounding to %d decimals; healing", m->name,
                    (long long)*defects_left, decimals);
        vp_heal_opts ho = vp_heal_defaults();
        ho.merge_tol_mm = 0.5 * pow(10.0, -decimals);
        ho.min_component_frac = 0;
        if ((s = vp_mesh_heal(out, &ho, NULL))) return s;
        vp_mesh_round(out, decimals);
        if ((s = vp_mesh_check(out, &r))) return s;
        *defects_left = vp_mesh_report_defects(&r);
    }
    return VP_OK;
}

static void remove_written(char **paths, int n)
{
    for (int i = 0; i < n; i++) unlink(paths[i]), free(paths[i]);
}

static int run(const vp_cmd *cmd, vp_opts *o)
{
    if (o->n_pos != 1) return vp_cli_usage_error(cmd, "expected one label volume");
    const char *dir = vp_opts_get(o, "out");
    if (!dir) return vp_cli_usage_error(cmd, "--out DIR is required");
    vp_surface_opts so = vp_surface_defaults();
    if (vp_opts_int(o, "target-triangles", &so.target_triangles) || vp_opts_double(o, "reduction", &so.reduction))
        return vp_cli_fail(cmd);
    if (vp_opts_has(o, "target-triangles") && vp_opts_has(o, "reduction"))
        return vp_cli_usage_error(cmd, "give --target-triangles or --reduction, not both");
    if (vp_opts_has(o, "target-triangles") && so.target_triangles < 4)
        return vp_cli_usage_error(cmd, "--target-triangles must be at least 4");
    if (vp_opts_has(o, "reduction") && !(so.reduction > 0 && so.reduction < 1))
        return vp_cli_usage_error(cmd, "--reduction must lie between 0 and 1");
    if (vp_opts_has(o, "smooth") && vp_smooth_parse(vp_opts_get(o, "smooth"), &so.smooth, &so.smooth_iters))
        return vp_cli_fail(cmd);
    vp_mesh_write_opts wo = vp_mesh_write_defaults();
    wo.stl_ascii = vp_opts_has(o, "stl-ascii");
    if (vp_opts_int(o, "precision", &wo.nas_decimals)) return vp_cli_fail(cmd);
    if (wo.nas_decimals < 0 || wo.nas_decimals > 12) return vp_cli_usage_error(cmd, "--precision must be 0..12");
    const char *field = vp_opts_get(o, "nas-field");
    if (field) {
        if (!strcasecmp(field, "small")) wo.nas_field = VP_NAS_SMALL;
        else if (!strcasecmp(field, "large")) wo.nas_field = VP_NAS_LARGE;
        else if (!strcasecmp(field, "free")) wo.nas_field = VP_NAS_FREE;
        else return vp_cli_usage_error(cmd, "--nas-field: '%s' is not small, large or free", field);
    }
    vp_mesh_format fmts[8];
    int nf = 0;
    {
        char buf[256];
        snprintf(buf, sizeof buf, "%s", vp_opts_get(o, "format") ? vp_opts_get(o, "format") : "stl");
        for (char *tok = strtok(buf, ","); tok && nf < 8; tok = strtok(NULL, ",")) {
            vp_mesh_format f = vp_mesh_format_from_name(tok);
            if (f == VP_MESH_FMT_UNKNOWN || f == VP_MESH_FMT_ASC)
                return vp_cli_usage_error(cmd, "--format: '%s' is not stl, nas, obj, ply or off", tok);
            fmts[nf++] = f;
        }
    }

    vp_labels L;
    if (vp_labels_read(o->pos[0], vp_opts_get(o, "tissue-table"), &L)) return vp_cli_fail(cmd);
    int regions = vp_opts_has(o, "regions");
    if (regions && !L.regions) {
        vp_labels_free(&L);
        vp_error_set(VP_ERR_ARG, "%s: --regions given but the volume has no region layer", o->pos[0]);
        return vp_cli_fail(cmd);
    }
    const uint16_t *ids = regions ? L.regions : L.labels;
    job *J = NULL;
    int nj = 0;
    int rc = select_ids(cmd, &L, regions ? &L.regions_table : &L.tissues, ids, vp_opts_get(o, "tissues"), &J, &nj);
    if (rc) {
        vp_labels_free(&L);
        return rc;
    }
    if (nj == 0) {
        vp_labels_free(&L);
        free(J);
        vp_error_set(VP_ERR_ARG, "%s: no tissue to mesh", o->pos[0]);
        return vp_cli_fail(cmd);
    }
    double t0 = vp_time_now();
    {
        uint16_t *sel = malloc(sizeof(uint16_t) * (size_t)nj);
        vp_mesh *ms = calloc((size_t)nj, sizeof(vp_mesh));
        vp_surface_info *inf = calloc((size_t)nj, sizeof(vp_surface_info));
        vp_status st = sel && ms && inf ? VP_OK : vp_error_set(VP_ERR_MEM, "surface: out of memory");
        for (int i = 0; !st && i < nj; i++) sel[i] = J[i].id;
        vp_tune_allocator(); /* the chain's passes allocate and free arrays of hundreds of MB */
        if (!st) st = vp_surfaces_make(ids, &L.grid, sel, nj, &so, ms, inf);
        for (int i = 0; !st && i < nj; i++) {
            J[i].m = ms[i], J[i].info = inf[i];
            snprintf(J[i].m.name, sizeof J[i].m.name, "%s", J[i].name);
        }
        if (st) {
            J[0].st = st;
            snprintf(J[0].err, sizeof J[0].err, "%s", vp_error_message());
        }
        free(sel), free(ms), free(inf);
    }
    double t_make = vp_time_now() - t0;
    int failed = -1;
    for (int i = 0; i < nj && failed < 0; i++)
        if (J[i].st) failed = i;
    char **written = calloc((size_t)(nj * nf + nf + 1), sizeof(char *));
    int nw = 0;
    int64_t defects = 0;
    if (failed >= 0) {
        vp_error_set(J[failed].st, "%s: %s", o->pos[0], J[failed].err);
        rc = vp_cli_fail(cmd);
        goto out;
    }
    if (mkdir(dir, 0777) != 0 && errno != EEXIST) {
        vp_error_set(VP_ERR_IO, "%s: cannot create folder: %s", dir, strerror(errno));
        rc = vp_cli_fail(cmd);
        goto out;
    }
    /* crossings between the tissue surfaces */
    int64_t *cross = calloc((size_t)nj * (size_t)nj, sizeof(int64_t));
    for (int i = 0; i < nj; i++) defects += vp_mesh_report_defects(&J[i].info.report);
    {
        const vp_mesh **ms = malloc(sizeof(vp_mesh *) * (size_t)nj);
        for (int i = 0; ms && i < nj; i++) ms[i] = &J[i].m;
        if (!ms || !cross || vp_mesh_crossings(ms, nj, cross)) {
            free(ms);
            rc = vp_cli_fail(cmd);
            free(cross);
            goto out;
        }
        free(ms);
        for (int i = 0; i < nj; i++) cross[i * nj + i] = 0; /* self-intersections are in the reports */
    }
    for (int p = 0; cross && p < nj * nj; p++)
        if (cross[p]) {
            vp_log_warn("surface: %s and %s cross in %lld face pairs", J[p / nj].name, J[p % nj].name,
                        (long long)cross[p]);
            defects += cross[p];
        }
    vp_mesh *all = malloc(sizeof(vp_mesh) * (size_t)nj);
    int64_t nas_left = 0;
    for (int i = 0; i < nj && !rc; i++) {
        for (int k = 0; k < nf && !rc; k++) {
            char path[4096];
            snprintf(path, sizeof path, "%s/%s.%s", dir, J[i].name, vp_mesh_format_ext(fmts[k]));
            vp_status s;
            if (fmts[k] == VP_MESH_FMT_NASTRAN) {
                vp_mesh r;
                int64_t left = 0;
                s = nastran_ready(&J[i].m, wo.nas_decimals, &r, &left);
                if (!s) s = vp_mesh_write(path, &r, &wo);
                nas_left += left;
                if (left) vp_log_warn("surface: %s keeps %lld defect(s) at %d decimals", path, (long long)left, wo.nas_decimals);
                vp_mesh_free(&r);
            } else s = vp_mesh_write(path, &J[i].m, &wo);
            if (s) rc = vp_cli_fail(cmd);
            else written[nw++] = strdup(path);
        }
        all[i] = J[i].m;
    }
    if (!rc && vp_opts_has(o, "combined"))
        for (int k = 0; k < nf && !rc; k++) {
            char path[4096];
            snprintf(path, sizeof path, "%s/tissues.%s", dir, vp_mesh_format_ext(fmts[k]));
            vp_status s;
            if (fmts[k] == VP_MESH_FMT_NASTRAN) {
                vp_mesh *r = calloc((size_t)nj, sizeof(vp_mesh));
                int64_t left = 0;
                s = r ? VP_OK : vp_error_set(VP_ERR_MEM, "out of memory");
                for (int i = 0; i < nj && !s; i++) s = nastran_ready(&J[i].m, wo.nas_decimals, &r[i], &left);
                if (!s) s = vp_mesh_write_many(path, r, nj, &wo);
                for (int i = 0; r && i < nj; i++) vp_mesh_free(&r[i]);
                free(r);
            } else s = vp_mesh_write_many(path, all, nj, &wo);
            if (s) rc = vp_cli_fail(cmd);
            else written[nw++] = strdup(path);
        }
    free(all);
    if (rc) {
        remove_written(written, nw);
        nw = 0;
        free(cross);
        goto out;
    }
    if (vp_opts_has(o, "json")) {
        cJSON *root = cJSON_CreateObject(), *arr = cJSON_AddArrayToObject(root, "surfaces");
        for (int i = 0; i < nj; i++) {
            cJSON *r = vp_mesh_report_json(&J[i].info.report, J[i].name);
            cJSON_AddNumberToObject(r, "id", J[i].id);
            cJSON_AddNumberToObject(r, "triangles_extracted", J[i].info.nt_extracted);
            cJSON_AddNumberToObject(r, "q_min_extracted", J[i].info.q_min_extracted);
            cJSON_AddNumberToObject(r, "voxel_volume_mm3", J[i].info.volume_voxels_mm3);
            cJSON_AddItemToArray(arr, r);
        }
        cJSON *cr = cJSON_AddArrayToObject(root, "crossings");
        for (int p = 0; cross && p < nj * nj; p++)
            if (cross[p]) {
                cJSON *c = cJSON_CreateObject();
                cJSON_AddStringToObject(c, "a", J[p / nj].name);
                cJSON_AddStringToObject(c, "b", J[p % nj].name);
                cJSON_AddNumberToObject(c, "crossing_face_pairs", (double)cross[p]);
                cJSON_AddItemToArray(cr, c);
            }
        cJSON_AddNumberToObject(root, "defects", (double)defects);
        cJSON_AddNumberToObject(root, "nastran_defects_after_rounding", (double)nas_left);
        cJSON_AddNumberToObject(root, "seconds", t_make);
        char *txt = cJSON_Print(root);
        if (txt) puts(txt);
        free(txt);
        cJSON_Delete(root);
    } else {
        printf("%-16s %5s %10s %9s %7s %7s %12s %12s %7s\n", "surface", "id", "extracted", "triangles", "q_min0",
               "q_min", "volume_mm3", "voxels_mm3", "defects");
        for (int i = 0; i < nj; i++) {
            const vp_surface_info *I = &J[i].info;
            printf("%-16s %5u %10d %9d %7.3f %7.3f %12.1f %12.1f %7lld\n", J[i].name, J[i].id, I->nt_extracted,
                   I->report.triangles, I->q_min_extracted, I->q_min_final, I->report.signed_volume_mm3,
                   I->volume_voxels_mm3, (long long)vp_mesh_report_defects(&I->report));
        }
        printf("%d surfaces in %.1f s -> %s; %lld defect(s)\n", nj, t_make, dir, (long long)defects);
    }
    free(cross);
    rc = defects || nas_left ? 1 : 0;
    if (rc) fprintf(stderr, "voxphantom surface: %lld defect(s) in the surfaces written (see the report)\n",
                    (long long)(defects + nas_left));
out:
    for (int i = 0; i < nw; i++) free(written[i]);
    free(written);
    for (int i = 0; i < nj; i++) vp_mesh_free(&J[i].m);
    free(J);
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
