/* The sweep's folder: a file per finished case (cases/NAME.json, written atomically, so that an
 * interrupted sweep resumes from what finished), the fields of the cases asked for
 * (fields/NAME/, as `solve` writes them), and at the end sweep.json and sweep.csv with one row
 * per case. Also the geometry of a resolution and a body scale. */
#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "sweep_internal.h"
#include "vp_atomic.h"
#include "vp_montage_json.h"
#include "vp_solve_json.h"

/* A case name as a file name: '/' becomes "__", anything but [A-Za-z0-9._+-] '_' */
static void safe_name(const char *name, char *out, size_t cap)
{
    size_t k = 0;
    for (const char *p = name; *p && k + 3 < cap; p++) {
        char c = *p;
        if (c == '/') out[k++] = '_', out[k++] = '_';
        else if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || strchr("._+-", c)) out[k++] = c;
        else out[k++] = '_';
    }
    out[k] = '\0';
}

static void case_path(const vp_sweep_log *log, const char *name, char *path, size_t cap)
{
    char safe[600];
    safe_name(name, safe, sizeof safe);
    /* A truncated path could name another case's file: callers size path for out + 600. */
    if (snprintf(path, cap, "%s/cases/%s.json", log->out, safe) >= (int)cap) path[0] = '\0';
}

static cJSON *read_json(const char *path)
{
    char *txt;
    if (vp_json_file_text(path, "case", &txt)) return NULL;
    cJSON *j = cJSON_Parse(txt);
    free(txt);
    return j;
}

static vp_status write_json(const char *path, cJSON *j)
{
    char *txt = cJSON_Print(j);
    if (!txt) return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    vp_atomic a;
    vp_status st = vp_atomic_fopen(&a, path);
    if (!st && (fputs(txt, a.fp) < 0 || fputc('\n', a.fp) < 0)) st = vp_error_set(VP_ERR_IO, "%s: cannot write", path);
    if (!st) st = vp_atomic_commit(&a);
    else vp_atomic_abort(&a);
    free(txt);
    return st;
}

vp_status sweep_log_open(vp_sweep_log *log, const vp_sweep_spec *spec, const vp_sweep_opts *o, const char *out_dir)
{
    memset(log, 0, sizeof *log);
    if (strlen(out_dir) > 3000) return vp_error_set(VP_ERR_ARG, "%s: path too long", out_dir);
    snprintf(log->out, sizeof log->out, "%s", out_dir);
    log->spec = spec, log->o = o;
    struct stat sb;
    char path[4400];
    if (stat(out_dir, &sb) == 0) {
        snprintf(path, sizeof path, "%s/cases", out_dir);
        struct stat cb;
        if (!S_ISDIR(sb.st_mode) || stat(path, &cb) != 0)
            return vp_error_set(VP_ERR_IO, "%s: exists and is not a sweep folder (choose another -o/--output)", out_dir);
        if (!o->resume)
            return vp_error_set(VP_ERR_IO, "%s: holds an earlier sweep (give --resume to finish it, or another -o/--output)", out_dir);
    } else {
        snprintf(path, sizeof path, "%s/cases", out_dir);
        if (mkdir(out_dir, 0777) != 0 || mkdir(path, 0777) != 0)
            return vp_error_set(VP_ERR_IO, "%s: cannot create: %s", out_dir, strerror(errno));
    }
    log->done = calloc(spec->n_cases ? spec->n_cases : 1, 1);
    if (!log->done) return vp_error_set(VP_ERR_MEM, "sweep: out of memory");
    size_t before = 0;
    for (size_t q = 0; q < spec->n_cases; q++) {
        int idx[VP_SWEEP_MAX_AXES];
        char name[256];
        vp_sweep_case(spec, q, idx, name);
        case_path(log, name, path, sizeof path);
        if (access(path, R_OK) != 0) continue;
        cJSON *j = read_json(path);
        const cJSON *nm = j ? cJSON_GetObjectItemCaseSensitive(j, "case") : NULL, *ok = j ? cJSON_GetObjectItemCaseSensitive(j, "ok") : NULL;
        /* a finished case of this spec (a failed one is tried again) */
        if (cJSON_IsString(nm) && strcmp(nm->valuestring, name) == 0 && cJSON_IsTrue(ok)) log->done[q] = 1, before++, log->n_ok++;
        cJSON_Delete(j);
    }
    if (before) vp_log_info("sweep: %zu of %zu cases finished already in %s", before, spec->n_cases, out_dir);
    log->n_done = before;
    if (o->progress) log->prog = vp_progress_start("sweep cases", spec->n_cases);
    return VP_OK;
}

static void add_axes(cJSON *j, const vp_sweep_spec *spec, size_t q)
{
    int idx[VP_SWEEP_MAX_AXES];
    char name[256];
    vp_sweep_case(spec, q, idx, name);
    cJSON *ax = cJSON_AddObjectToObject(j, "axes");
    for (int a = 0; a < spec->n_axis; a++) {
        const vp_sweep_axis *x = &spec->axis[a];
        if (x->kind == VP_AXIS_MONTAGE) cJSON_AddStringToObject(ax, x->name, x->montage[idx[a]].name);
        else if (x->kind == VP_AXIS_SIGMA) cJSON_AddStringToObject(ax, x->name, x->sigma[idx[a]].name);
        else cJSON_AddNumberToObject(ax, x->name, x->num[idx[a]]);
    }
}

static int wants_fields(vp_sweep_log *log, const vp_sweep_spec *spec, const char *name)
{
    for (int f = 0; f < spec->n_fields; f++)
        if (strcmp(spec->fields[f], name) == 0) return 1;
    return spec->fields_max > 0 && log->fields_written < spec->fields_max;
}

void sweep_record(vp_sweep_log *log, const char *out_dir, const vp_sweep_spec *spec, const vp_labels *v, size_t q,
                  const char *name, const vp_solution *sol, const sweep_case_stats *cst, const char *error,
                  const vp_sweep_opts *o)
{
    char path[4400], msg[512] = "";
    if (error) snprintf(msg, sizeof msg, "%s", error);
    double t0 = vp_time_now();
    /* the fields first: their failure is the case's */
    if (sol && wants_fields(log, spec, name)) {
        char safe[600], dir[4400];
        safe_name(name, safe, sizeof safe);
        snprintf(dir, sizeof dir, "%s/fields", out_dir);
        mkdir(dir, 0777);
        snprintf(dir, sizeof dir, "%s/fields/%s", out_dir, safe);
        vp_solve_output_opts oo;
        vp_solve_output_opts_default(&oo);
        oo.png = spec->png, oo.fields = spec->field_bits, oo.input_path = o->labels_path, oo.command_line = spec->path;
        vp_solve_config c = spec->base;
        c.bc = sol->bc;
        if (vp_solve_write(sol, v, &c, &oo, dir)) snprintf(msg, sizeof msg, "fields: %s", vp_error_message()), sol = NULL;
        else log->fields_written++;
    }
    cJSON *j = cJSON_CreateObject();
    cJSON_AddStringToObject(j, "case", name);
    cJSON_AddNumberToObject(j, "index", (double)q);
    add_axes(j, spec, q);
    cJSON_AddBoolToObject(j, "ok", sol != NULL);
    if (!sol) cJSON_AddStringToObject(j, "error", msg);
    if (sol) {
        cJSON *els = cJSON_AddArrayToObject(j, "electrodes");
        for (int e = 0; e < sol->n_el; e++) {
            if (sol->el[e].spec.current_A == 0) continue; /* a pad of another montage */
            cJSON *x = cJSON_CreateObject();
            cJSON_AddStringToObject(x, "name", sol->el[e].spec.name);
            cJSON_AddStringToObject(x, "position", sol->el[e].spec.position);
            cJSON_AddItemToObject(x, "position_mm", cJSON_CreateDoubleArray(sol->el[e].position_mm, 3));
            cJSON_AddNumberToObject(x, "current_A", sol->el[e].spec.current_A);
            cJSON_AddNumberToObject(x, "voltage_V", sol->el[e].voltage_V);
            cJSON_AddNumberToObject(x, "area_cm2", sol->el[e].pad.area_m2 * 1e4);
            cJSON_AddNumberToObject(x, "contact_area_cm2", sol->el[e].pad.contact_area_m2 * 1e4);
            cJSON_AddItemToArray(els, x);
        }
        vp_solution_results_json(sol, j);
        cJSON *sv = cJSON_AddObjectToObject(j, "solver");
        cJSON_AddNumberToObject(sv, "iterations", cst->iterations);
        if (cst->iterations_cold >= 0) cJSON_AddNumberToObject(sv, "iterations_cold", cst->iterations_cold);
        cJSON_AddNumberToObject(sv, "solves", cst->solves);
        cJSON_AddNumberToObject(sv, "active_voxels", (double)sol->stats.n_active);
        cJSON *tm = cJSON_AddObjectToObject(sv, "time_s");
        cJSON_AddNumberToObject(tm, "prepare", cst->t_prepare);
        cJSON_AddNumberToObject(tm, "assembly", cst->t_assembly);
        cJSON_AddNumberToObject(tm, "setup", cst->t_setup);
        cJSON_AddNumberToObject(tm, "solve", cst->t_solve);
        cJSON_AddNumberToObject(tm, "metrics", cst->t_metrics);
        cJSON_AddNumberToObject(tm, "output", vp_time_now() - t0);
    }
    case_path(log, name, path, sizeof path);
    if (write_json(path, j)) vp_log_warn("sweep: %s", vp_error_message());
    cJSON_Delete(j);
    if (sol) {
        log->n_ok++;
        log->done[q] = 1;
    } else {
        if (!log->n_failed) snprintf(log->first_error, sizeof log->first_error, "%s: %s", name, msg);
        log->n_failed++;
        vp_log_warn("sweep: case %s failed: %s", name, msg);
    }
    log->n_done++;
    vp_progress_note(&log->prog, name);
    vp_progress_step(&log->prog, log->n_done);
}

/* ---- sweep.json and sweep.csv ------------------------------------------------------------- */

static void csv_str(FILE *fp, const char *s)
{
    int quote = strpbrk(s, ",\"\n") != NULL;
    if (!quote) {
        fputs(s, fp);
        return;
    }
    fputc('"', fp);
    for (; *s; s++) {
        if (*s == '"') fputc('"', fp);
        fputc(*s, fp);
    }
    fputc('"', fp);
}

static void csv_num(FILE *fp, const cJSON *n)
{
    if (cJSON_IsNumber(n)) fprintf(fp, "%.9g", n->valuedouble);
}

/* the per-row metrics each case's CSV row carries, in this order */
static const char *const k_row_cols[] = {"Jz_avg_per_J_in", "Jxy_avg_per_J_in", "Jz_avg_A_per_m2", "Jxy_avg_A_per_m2",
                                         "E_mean_V_per_m", "J_mean_A_per_m2", NULL};
static const char *const k_tissue_cols[] = {"S", "power_W", NULL};
/* a case's time_s entries (sweep_record), as columns time_NAME_s */
static const char *const k_time_cols[] = {"prepare", "assembly", "setup", "solve", "metrics", "output", NULL};
static const char *const k_gm_cols[] = {"E_p95_V_per_m", "E_p99_V_per_m", "E_p99_9_V_per_m", "focality_50pct_mL",
                                        "focality_75pct_mL", NULL};

static vp_status write_csv(const char *path, cJSON *const *cases, size_t n, const vp_sweep_spec *spec)
{
    const cJSON *proto = NULL; /* the first finished case names the columns */
    for (size_t q = 0; q < n && !proto; q++)
        if (cases[q] && cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(cases[q], "ok"))) proto = cases[q];
    vp_atomic a;
    vp_status st = vp_atomic_fopen(&a, path);
    if (st) return st;
    FILE *fp = a.fp;
    fputs("case", fp);
    for (int x = 0; x < spec->n_axis; x++) fputc(',', fp), csv_str(fp, spec->axis[x].name);
    fputs(",ok,error,V0_V,impedance_ohm,power_W,J_in_A_per_m2,iterations,iterations_cold", fp);
    for (int c = 0; k_time_cols[c]; c++) fprintf(fp, ",time_%s_s", k_time_cols[c]);
    const cJSON *regs = proto ? cJSON_GetObjectItemCaseSensitive(proto, "regions") : NULL;
    const cJSON *tis = proto ? cJSON_GetObjectItemCaseSensitive(proto, "tissues") : NULL, *r;
    cJSON_ArrayForEach(r, regs) for (int c = 0; k_row_cols[c]; c++) fprintf(fp, ",region_%s_%s",
                                                                         cJSON_GetObjectItemCaseSensitive(r, "name")->valuestring, k_row_cols[c]);
    cJSON_ArrayForEach(r, tis)
    {
        const char *tn = cJSON_GetObjectItemCaseSensitive(r, "name")->valuestring;
        for (int c = 0; k_tissue_cols[c]; c++) fprintf(fp, ",tissue_%s_%s", tn, k_tissue_cols[c]);
        for (int c = 0; k_row_cols[c]; c++) fprintf(fp, ",tissue_%s_%s", tn, k_row_cols[c]);
    }
    for (int c = 0; k_gm_cols[c]; c++) fprintf(fp, ",grey_matter_%s", k_gm_cols[c]);
    fputc('\n', fp);
    for (size_t q = 0; q < n; q++) {
        const cJSON *j = cases[q];
        if (!j) continue;
        csv_str(fp, cJSON_GetObjectItemCaseSensitive(j, "case")->valuestring);
        const cJSON *ax = cJSON_GetObjectItemCaseSensitive(j, "axes");
        for (int x = 0; x < spec->n_axis; x++) {
            const cJSON *v = cJSON_GetObjectItemCaseSensitive(ax, spec->axis[x].name);
            fputc(',', fp);
            if (cJSON_IsString(v)) csv_str(fp, v->valuestring);
            else csv_num(fp, v);
        }
        int ok = cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(j, "ok"));
        fprintf(fp, ",%d,", ok);
        const cJSON *err = cJSON_GetObjectItemCaseSensitive(j, "error");
        if (cJSON_IsString(err)) csv_str(fp, err->valuestring);
        const char *top[] = {"V0_V", "impedance_ohm", "power_W", "J_in_A_per_m2"};
        for (int c = 0; c < 4; c++) fputc(',', fp), csv_num(fp, cJSON_GetObjectItemCaseSensitive(j, top[c]));
        const cJSON *sv = cJSON_GetObjectItemCaseSensitive(j, "solver");
        fputc(',', fp), csv_num(fp, cJSON_GetObjectItemCaseSensitive(sv, "iterations"));
        fputc(',', fp), csv_num(fp, cJSON_GetObjectItemCaseSensitive(sv, "iterations_cold"));
        const cJSON *tm = cJSON_GetObjectItemCaseSensitive(sv, "time_s");
        for (int c = 0; k_time_cols[c]; c++) fputc(',', fp), csv_num(fp, cJSON_GetObjectItemCaseSensitive(tm, k_time_cols[c]));
        /* the prototype's rows by name, so that a column always means one thing */
        const cJSON *mine = cJSON_GetObjectItemCaseSensitive(j, "regions");
        cJSON_ArrayForEach(r, regs)
        {
            const char *rn = cJSON_GetObjectItemCaseSensitive(r, "name")->valuestring;
            const cJSON *m = NULL, *it;
            cJSON_ArrayForEach(it, mine) if (strcmp(cJSON_GetObjectItemCaseSensitive(it, "name")->valuestring, rn) == 0) m = it;
            for (int c = 0; k_row_cols[c]; c++) fputc(',', fp), csv_num(fp, m ? cJSON_GetObjectItemCaseSensitive(m, k_row_cols[c]) : NULL);
        }
        mine = cJSON_GetObjectItemCaseSensitive(j, "tissues");
        cJSON_ArrayForEach(r, tis)
        {
            const char *tn = cJSON_GetObjectItemCaseSensitive(r, "name")->valuestring;
            const cJSON *m = NULL, *it;
            cJSON_ArrayForEach(it, mine) if (strcmp(cJSON_GetObjectItemCaseSensitive(it, "name")->valuestring, tn) == 0) m = it;
            for (int c = 0; k_tissue_cols[c]; c++) fputc(',', fp), csv_num(fp, m ? cJSON_GetObjectItemCaseSensitive(m, k_tissue_cols[c]) : NULL);
            for (int c = 0; k_row_cols[c]; c++) fputc(',', fp), csv_num(fp, m ? cJSON_GetObjectItemCaseSensitive(m, k_row_cols[c]) : NULL);
        }
        const cJSON *gm = cJSON_GetObjectItemCaseSensitive(j, "grey_matter");
        for (int c = 0; k_gm_cols[c]; c++) fputc(',', fp), csv_num(fp, gm ? cJSON_GetObjectItemCaseSensitive(gm, k_gm_cols[c]) : NULL);
        fputc('\n', fp);
    }
    return vp_atomic_commit(&a);
}

vp_status sweep_log_close(vp_sweep_log *log)
{
    vp_progress_end(&log->prog);
    const vp_sweep_spec *spec = log->spec;
    cJSON **cases = calloc(spec->n_cases ? spec->n_cases : 1, sizeof *cases);
    vp_status st = cases ? VP_OK : vp_error_set(VP_ERR_MEM, "sweep: out of memory");
    char path[4400];
    for (size_t q = 0; q < spec->n_cases && !st; q++) {
        int idx[VP_SWEEP_MAX_AXES];
        char name[256];
        vp_sweep_case(spec, q, idx, name);
        case_path(log, name, path, sizeof path);
        cases[q] = read_json(path);
    }
    if (!st) {
        cJSON *root = cJSON_CreateObject(), *arr = cJSON_CreateArray();
        cJSON_AddStringToObject(root, "spec", spec->path);
        cJSON_AddNumberToObject(root, "cases_total", (double)spec->n_cases);
        size_t ok = 0, failed = 0;
        for (size_t q = 0; q < spec->n_cases; q++) {
            if (!cases[q]) continue;
            if (cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(cases[q], "ok"))) ok++;
            else failed++;
            cJSON_AddItemReferenceToArray(arr, cases[q]);
        }
        cJSON_AddNumberToObject(root, "cases_ok", (double)ok);
        cJSON_AddNumberToObject(root, "cases_failed", (double)failed);
        cJSON_AddItemToObject(root, "cases", arr);
        snprintf(path, sizeof path, "%s/sweep.json", log->out);
        st = write_json(path, root);
        cJSON_Delete(root);
        snprintf(path, sizeof path, "%s/sweep.csv", log->out);
        if (!st) st = write_csv(path, cases, spec->n_cases, spec);
    }
    for (size_t q = 0; cases && q < spec->n_cases; q++) cJSON_Delete(cases[q]);
    free(cases);
    free(log->done);
    log->done = NULL;
    return st;
}

/* ---- the geometry of a case ------------------------------------------------------------------ */

vp_status sweep_geometry(const vp_labels *v, const vp_sweep_opts *o, double res_mm, double scale, vp_labels *g)
{
    *g = *v; /* shares v's arrays until a change asks for a copy */
    int same_res = res_mm <= 0 || (fabs(v->grid.spacing_mm[0] - res_mm) < 1e-9 && fabs(v->grid.spacing_mm[1] - res_mm) < 1e-9 &&
                                   fabs(v->grid.spacing_mm[2] - res_mm) < 1e-9);
    if (same_res && scale == 1) return VP_OK;
    vp_labels tmp;
    vp_status st;
    if (!same_res) {
        if (!o->labels_at) return vp_error_set(VP_ERR_ARG, "sweep: no way to make the volume at %g mm", res_mm);
        st = o->labels_at(o->labels_ctx, res_mm, &tmp);
    } else {
        st = vp_labels_copy(&tmp, v);
    }
    if (st) return st;
    if (scale != 1) {
        /* the body scaled about the origin: voxels, origin, landmarks and the distances of its
         * sub-voxel geometry (which lives on the voxel grid, in mm) */
        for (int a = 0; a < 3; a++) tmp.grid.spacing_mm[a] *= scale, tmp.grid.origin_mm[a] *= scale;
        for (int l = 0; l < tmp.n_landmarks; l++)
            for (int a = 0; a < 3; a++) tmp.landmarks[l].xyz_mm[a] *= scale;
        if (tmp.geometry) vp_geometry_scale(tmp.geometry, scale);
    }
    *g = tmp;
    return VP_OK;
}
