/* `voxphantom landmarks`: the landmarks of a head label volume (fd_solver/vp_positions.h):
 *   detect LABELS     find nasion, inion, preauricular points and vertex on the skin
 *   set LABELS FILE   store a landmark file in the label file's metadata (-o OUT)
 *   positions LABELS  the 10-10 positions (or a cap's) on the head, as a SimNIBS cap CSV */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "vp_atomic.h"
#include "vp_cli.h"
#include "vp_head.h"
#include "vp_labels_io.h"
#include "vp_log.h"

static const vp_opt_def opts[] = {
    {"out", 'o', "OUT", "detect, set: write the label volume with the landmarks stored to OUT (any writable format); "
                        "positions: write the CSV to OUT instead of printing it"},
    {"method", 0, "M", "detect: geometry (default; the skin profile and the head's proportions) or mni (published MNI "
                       "coordinates projected onto the skin, for volumes in MNI space)"},
    {"landmarks", 0, "FILE", "the user's landmarks (JSON or CSV, RAS mm): detect reports the distance to each; "
                             "positions uses them ('auto', 'mni': found on the skin)"},
    {"positions", 0, "CAP", "positions: a cap file to place instead of the 10-10 system (e.g. caps/EEG10-10.csv)"},
    {"json", 0, NULL, "detect: print JSON (a landmark file --landmarks reads) instead of text"},
    {"tissues", 't', "TSV", "tissue table for a label file that carries none (or a shipped name: colin27, charm, roast)"},
    VP_OPT_END};

static vp_status read_volume(const vp_opts *o, const char *path, vp_labels *v)
{
    return vp_labels_read(path, vp_opts_get(o, "tissues"), v);
}

/* The user's landmarks for comparison: --landmarks, else those stored in the volume. */
static vp_status user_landmarks(const vp_opts *o, const vp_labels *v, vp_landmark **l, int *n)
{
    const char *f = vp_opts_get(o, "landmarks");
    if (f) return vp_landmarks_read(f, l, n);
    *n = v->n_landmarks;
    *l = NULL;
    if (!*n) return VP_OK;
    *l = malloc(sizeof **l * (size_t)*n);
    if (!*l) return vp_error_set(VP_ERR_MEM, "landmarks: out of memory");
    memcpy(*l, v->landmarks, sizeof **l * (size_t)*n);
    return VP_OK;
}

static const vp_landmark *find(const vp_landmark *l, int n, const char *name)
{
    for (int i = 0; i < n; i++)
        if (strcmp(l[i].name, name) == 0) return &l[i];
    return NULL;
}

static double dist3(const double *a, const double *b)
{
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

static int run_detect(const vp_cmd *cmd, vp_opts *o)
{
    if (o->n_pos != 2) return vp_cli_usage_error(cmd, "detect: expected one label volume");
    const char *path = o->pos[1], *m = vp_opts_get(o, "method"), *out = vp_opts_get(o, "out");
    vp_detect_method method = VP_DETECT_GEOMETRY;
    if (m && strcmp(m, "mni") == 0) method = VP_DETECT_MNI;
    else if (m && strcmp(m, "geometry") != 0) return vp_cli_usage_error(cmd, "--method: '%s' is neither geometry nor mni", m);
    if (out && vp_format_from_path(out) == VP_FMT_UNKNOWN)
        return vp_cli_usage_error(cmd, "%s: unknown label format (use .vdb .nii .nii.gz .mha .vti)", out);
    vp_labels v;
    if (read_volume(o, path, &v)) return vp_cli_fail(cmd);
    vp_landmark *user = NULL;
    int n_user = 0;
    vp_detect_result r;
    vp_status st = user_landmarks(o, &v, &user, &n_user);
    if (!st) st = vp_landmarks_detect(&v, method, &r);
    if (!st && vp_opts_has(o, "json")) {
        cJSON *j = cJSON_CreateObject(), *arr;
        cJSON_AddStringToObject(j, "file", path);
        cJSON_AddStringToObject(j, "method", method == VP_DETECT_MNI ? "mni" : "geometry");
        if (method == VP_DETECT_GEOMETRY) cJSON_AddItemToObject(j, "midsagittal_plane", cJSON_CreateDoubleArray(r.plane, 4));
        arr = cJSON_AddArrayToObject(j, "landmarks");
        for (int k = 0; k < VP_DETECT_N; k++) {
            cJSON *e = cJSON_CreateObject();
            cJSON_AddStringToObject(e, "name", vp_detect_names[k]);
            cJSON_AddItemToObject(e, "xyz_mm", cJSON_CreateDoubleArray(r.xyz_mm[k], 3));
            if (method == VP_DETECT_MNI) cJSON_AddNumberToObject(e, "projected_mm", r.moved_mm[k]);
            const vp_landmark *u = find(user, n_user, vp_detect_names[k]);
            if (u) {
                cJSON_AddItemToObject(e, "user_xyz_mm", cJSON_CreateDoubleArray(u->xyz_mm, 3));
                cJSON_AddNumberToObject(e, "distance_to_user_mm", dist3(u->xyz_mm, r.xyz_mm[k]));
            }
            cJSON_AddItemToArray(arr, e);
        }
        char *txt = cJSON_Print(j);
        if (txt) printf("%s\n", txt);
        free(txt);
        cJSON_Delete(j);
    } else if (!st) {
        printf("landmarks of %s (%s)\n", path,
               method == VP_DETECT_MNI ? "published MNI coordinates projected onto the skin"
                                       : "skin profile in the midsagittal plane");
        if (method == VP_DETECT_GEOMETRY)
            printf("midsagittal plane: %.4f x %+.4f y %+.4f z = %.2f mm\n", r.plane[0], r.plane[1], r.plane[2], r.plane[3]);
        printf("%-20s %9s %9s %9s  %s\n", "landmark", "x_mm", "y_mm", "z_mm", n_user ? "to_user_mm" : "");
        for (int k = 0; k < VP_DETECT_N; k++) {
            const vp_landmark *u = find(user, n_user, vp_detect_names[k]);
            printf("%-20s %9.2f %9.2f %9.2f", vp_detect_names[k], r.xyz_mm[k][0], r.xyz_mm[k][1], r.xyz_mm[k][2]);
            if (u) printf("  %9.2f", dist3(u->xyz_mm, r.xyz_mm[k]));
            printf("\n");
        }
    }
    for (int k = 0; k < VP_DETECT_N && !st && out; k++) st = vp_labels_set_landmark(&v, vp_detect_names[k], r.xyz_mm[k]);
    if (!st && out) {
        st = vp_labels_write(out, &v);
        if (!st) vp_log_info("%s: landmarks stored -> %s", path, out);
    }
    free(user);
    vp_labels_free(&v);
    return st ? vp_cli_fail(cmd) : 0;
}

static int run_set(const vp_cmd *cmd, vp_opts *o)
{
    if (o->n_pos != 3) return vp_cli_usage_error(cmd, "set: expected LABELS and a landmark FILE");
    const char *path = o->pos[1], *file = o->pos[2], *out = vp_opts_get(o, "out");
    if (!out) return vp_cli_usage_error(cmd, "set: missing -o OUT");
    if (vp_format_from_path(out) == VP_FMT_UNKNOWN || vp_format_from_path(out) == VP_FMT_ANALYZE)
        return vp_cli_usage_error(cmd, "%s: cannot write this format (use .vdb .nii .nii.gz .mha .vti)", out);
    vp_landmark *l = NULL;
    int n = 0;
    if (vp_landmarks_read(file, &l, &n)) return vp_cli_fail(cmd);
    vp_labels v;
    if (read_volume(o, path, &v)) {
        free(l);
        return vp_cli_fail(cmd);
    }
    vp_skin skin;
    double *d = malloc(sizeof(double) * (size_t)n);
    vp_status st = d ? vp_skin_build(&v, &skin) : vp_error_set(VP_ERR_MEM, "out of memory");
    if (!st) {
        st = vp_landmarks_check_skin(&skin, l, n, file, d);
        vp_skin_free(&skin);
    }
    for (int i = 0; i < n && !st; i++) {
        const vp_landmark *old = vp_labels_find_landmark(&v, l[i].name);
        printf("%-20s %9.2f %9.2f %9.2f  %5.1f mm from the skin", l[i].name, l[i].xyz_mm[0], l[i].xyz_mm[1],
               l[i].xyz_mm[2], d[i]);
        if (old) printf(", %5.1f mm from the stored one", dist3(old->xyz_mm, l[i].xyz_mm));
        printf("\n");
        st = vp_labels_set_landmark(&v, l[i].name, l[i].xyz_mm);
    }
    if (!st) st = vp_labels_write(out, &v);
    free(d), free(l);
    vp_labels_free(&v);
    return st ? vp_cli_fail(cmd) : 0;
}

static int run_positions(const vp_cmd *cmd, vp_opts *o)
{
    if (o->n_pos != 2) return vp_cli_usage_error(cmd, "positions: expected one label volume");
    const char *path = o->pos[1], *out = vp_opts_get(o, "out"), *capf = vp_opts_get(o, "positions");
    vp_labels v;
    if (read_volume(o, path, &v)) return vp_cli_fail(cmd);
    vp_head_opts h = {vp_opts_get(o, "landmarks"), NULL, NULL, NULL};
    vp_status st = vp_head_apply(&v, path, &h);
    double(*pos)[3] = NULL;
    vp_cap cap = {0};
    if (!st && capf) {
        if (!(st = vp_cap_read(capf, &cap))) st = vp_cap_apply(&v, &cap, capf, NULL);
    } else if (!st) {
        pos = malloc(sizeof(double[VP_1010_COUNT][3]));
        st = pos ? vp_1010_positions(&v, pos) : vp_error_set(VP_ERR_MEM, "out of memory");
    }
    vp_atomic a = {0};
    FILE *fp = stdout;
    if (!st && out && !(st = vp_atomic_fopen(&a, out))) fp = a.fp;
    if (!st) {
        fprintf(fp, "# positions on %s (RAS mm)%s%s\n", path, capf ? ", cap " : ", 10-10 system", capf ? capf : "");
        static const char *const fid[4][2] = {
            {"nasion", "Nz"}, {"inion", "Iz"}, {"preauricular_left", "LPA"}, {"preauricular_right", "RPA"}};
        for (int k = 0; k < 4; k++) {
            const vp_landmark *l = vp_labels_find_landmark(&v, fid[k][0]);
            if (l) fprintf(fp, "Fiducial,%.3f,%.3f,%.3f,%s\n", l->xyz_mm[0], l->xyz_mm[1], l->xyz_mm[2], fid[k][1]);
        }
        if (capf) {
            for (int i = 0; i < cap.n; i++) {
                const vp_landmark *l = cap.fiducial[i] ? NULL : vp_labels_find_landmark(&v, cap.name[i]);
                if (l) fprintf(fp, "Electrode,%.3f,%.3f,%.3f,%s\n", l->xyz_mm[0], l->xyz_mm[1], l->xyz_mm[2], cap.name[i]);
            }
        } else {
            for (int i = 0; i < VP_1010_COUNT; i++)
                fprintf(fp, "Electrode,%.3f,%.3f,%.3f,%s\n", pos[i][0], pos[i][1], pos[i][2], vp_1010_names[i]);
        }
        if (out) st = vp_atomic_commit(&a);
    } else if (out) {
        vp_atomic_abort(&a);
    }
    free(pos);
    vp_cap_free(&cap);
    vp_labels_free(&v);
    return st ? vp_cli_fail(cmd) : 0;
}

static int run(const vp_cmd *cmd, vp_opts *o)
{
    if (o->n_pos < 1) return vp_cli_usage_error(cmd, "expected detect, set or positions");
    const char *sub = o->pos[0];
    if (strcmp(sub, "detect") == 0) return run_detect(cmd, o);
    if (strcmp(sub, "set") == 0) return run_set(cmd, o);
    if (strcmp(sub, "positions") == 0) return run_positions(cmd, o);
    return vp_cli_usage_error(cmd, "'%s' is not a landmarks subcommand (detect, set, positions)", sub);
}

const vp_cmd vp_cmd_landmarks = {
    "landmarks",
    "landmarks detect LABELS [--method geometry|mni] [--landmarks FILE] [--json] [-o OUT]\n"
    "       voxphantom landmarks set LABELS FILE -o OUT\n"
    "       voxphantom landmarks positions LABELS [--landmarks FILE|auto|mni] [--positions CAP] [-o OUT.csv]",
    "head landmarks: find them on the skin, store a landmark file, list 10-10 or cap positions",
    "detect: nasion, inion, preauricular_left/right and vertex on the skin (RAS mm): from the skin\n"
    "  profile in the midsagittal plane and the head's proportions (--method geometry, any head in RAS\n"
    "  orientation, superior up), or from published MNI coordinates of the fiducials (FieldTrip's\n"
    "  standard_1020, Oostenveld & Praamstra 2001) projected onto the skin (--method mni, MNI-space\n"
    "  volumes). With --landmarks, or landmarks stored in LABELS, each one's distance is reported.\n"
    "set: the landmarks of FILE (JSON or CSV of name and RAS mm; names: nasion, inion,\n"
    "  preauricular_left, preauricular_right, vertex, shoulder_left, shoulder_right, their aliases NAS,\n"
    "  Nz, Iz, LPA, RPA, 10-10 names, custom*) into LABELS' metadata, written to OUT; `info` shows them.\n"
    "  A landmark more than 20 mm from the skin is refused.\n"
    "positions: the 77 positions of the 10-10 system from the landmarks by proportional arcs over\n"
    "  the scalp (or the cap's positions fitted to the head), as SimNIBS cap CSV. See docs/positions.md.",
    opts,
    run};
