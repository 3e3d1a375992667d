/* `voxphantom leadfield-eval`: any montage on a leadfield's electrodes by superposition, with
 * solve's metrics (fd_solver/vp_leadfield.h). */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_atomic.h"
#include "vp_cli.h"
#include "vp_fields_io.h"
#include "vp_labels_io.h"
#include "vp_leadfield.h"
#include "vp_log.h"
#include "vp_outdir.h"
#include "vp_solve_json.h"

static const vp_opt_def opts[] = {
    {"montage", 0, "FILE", "montage JSON: electrodes at the leadfield's positions with currents summing to zero", NULL,
     VP_OPT_REQUIRED},
    {"output", 'o', "DIR", "output folder: results.json (the metrics as solve writes them) and magE.nii.gz (|E| on the "
                           "brain)"},
    {"labels", 0, "FILE", "the label volume the leadfield was computed on: its grid must be the leadfield's, and "
                          "magE.nii.gz is written on it (to overlay)"},
    VP_OPT_DEPRECATED("out", 0, "output"),
    VP_OPT_END};

/* The label volume at lpath must be the one the leadfield was computed on: the same grid
 * (dimensions, voxel size, origin), else the evaluation would be put on another head. */
static vp_status labels_match(const char *lpath, const char *lfpath, const vp_leadfield *lf, vp_labels *lab)
{
    vp_status st = vp_labels_read(lpath, NULL, lab);
    if (st) return st;
    const vp_grid *g = &lab->grid;
    const int dims[3] = {g->nx, g->ny, g->nz};
    for (int a = 0; a < 3; a++)
        if (dims[a] != lf->src_dims[a] || fabs(g->spacing_mm[a] - lf->src_spacing_mm[a]) > 1e-6 * lf->src_spacing_mm[a] ||
            fabs(g->origin_mm[a] - lf->src_origin_mm[a]) > 1e-3 * lf->src_spacing_mm[a])
            return vp_error_set(VP_ERR_ARG,
                                "%s: a %d x %d x %d grid of %g mm at (%g, %g, %g) mm, but %s was computed on a %d x %d x %d grid of "
                                "%g mm at (%g, %g, %g) mm (another volume or resolution)",
                                lpath, g->nx, g->ny, g->nz, g->spacing_mm[0], g->origin_mm[0], g->origin_mm[1], g->origin_mm[2],
                                lfpath, lf->src_dims[0], lf->src_dims[1], lf->src_dims[2], lf->src_spacing_mm[0],
                                lf->src_origin_mm[0], lf->src_origin_mm[1], lf->src_origin_mm[2]);
    return VP_OK;
}

/* |E| of the leadfield's box put on the label volume's grid (0 elsewhere) */
static vp_status magE_on_labels(const vp_leadfield *lf, const vp_labels *lab, float **magE)
{
    float *out = calloc(vp_grid_count(&lab->grid), sizeof *out);
    if (!out) return vp_error_set(VP_ERR_MEM, "leadfield-eval: out of memory for |E| on the labels' grid");
    int off[3];
    for (int a = 0; a < 3; a++) off[a] = (int)lround((lf->grid.origin_mm[a] - lab->grid.origin_mm[a]) / lab->grid.spacing_mm[a]);
    for (int k = 0; k < lf->grid.nz; k++)
        for (int j = 0; j < lf->grid.ny; j++)
            for (int i = 0; i < lf->grid.nx; i++) {
                const int p[3] = {i + off[0], j + off[1], k + off[2]};
                if (p[0] < 0 || p[1] < 0 || p[2] < 0 || p[0] >= lab->grid.nx || p[1] >= lab->grid.ny || p[2] >= lab->grid.nz)
                    continue; /* the pads' margin beyond the volume */
                out[vp_grid_index(&lab->grid, p[0], p[1], p[2])] = (*magE)[vp_grid_index(&lf->grid, i, j, k)];
            }
    free(*magE);
    *magE = out;
    return VP_OK;
}

static int run(const vp_cmd *cmd, vp_opts *o)
{
    if (o->n_pos != 1) return vp_cli_usage_error(cmd, "expected one leadfield file");
    const char *mpath = vp_opts_get(o, "montage"), *out = vp_opts_get(o, "output"), *lpath = vp_opts_get(o, "labels");
    vp_solve_config m;
    vp_solve_config_default(&m);
    vp_electrode_spec d;
    vp_electrode_spec_default(&d);
    vp_leadfield lf;
    vp_leadfield_init(&lf);
    vp_status st = vp_montage_read(mpath, &d.pad, &m);
    if (!st && m.bc_given && m.bc != VP_BC_CURRENT)
        st = vp_error_set(VP_ERR_ARG, "%s: a leadfield holds current-electrode solves; the montage asks for \"bc\": \"voltage\"", mpath);
    /* only the bases of the montage's electrodes are read from the file */
    const char **only = st ? NULL : calloc((size_t)m.n_el + 1, sizeof *only);
    if (!st && !only) st = vp_error_set(VP_ERR_MEM, "leadfield-eval: out of memory");
    for (int e = 0; !st && e < m.n_el; e++) only[e] = m.el[e].position;
    double t0 = vp_time_now();
    if (!st) st = vp_leadfield_read_bases(o->pos[0], only, m.n_el, &lf);
    free(only);
    double t_read = vp_time_now() - t0;
    vp_labels lab;
    vp_labels_init(&lab);
    if (!st && lpath) st = labels_match(lpath, o->pos[0], &lf, &lab);
    vp_solution sol;
    memset(&sol, 0, sizeof sol);
    float *magE = NULL;
    double t1 = vp_time_now();
    if (!st) {
        st = vp_leadfield_eval(&lf, &m, &sol, out ? &magE : NULL);
        if (st) {
            char msg[1024];
            snprintf(msg, sizeof msg, "%s", vp_error_message());
            st = vp_error_set(st, "%s: %s", mpath, msg);
        }
    }
    double t_eval = vp_time_now() - t1, t2 = vp_time_now();
    if (!st && out) {
        vp_outdir od;
        st = vp_outdir_begin(&od, out, VP_OUTDIR_REPLACE, "results.json");
        if (!st) {
            char path[4200];
            cJSON *root = cJSON_CreateObject();
            cJSON_AddStringToObject(root, "leadfield", o->pos[0]);
            cJSON_AddStringToObject(root, "montage", mpath);
            cJSON *els = cJSON_AddArrayToObject(root, "electrodes");
            for (int e = 0; e < sol.n_el; e++) {
                if (sol.el[e].spec.current_A == 0) continue; /* a pad of the cap the montage does not use */
                cJSON *x = cJSON_CreateObject();
                cJSON_AddStringToObject(x, "position", sol.el[e].spec.position);
                cJSON_AddNumberToObject(x, "current_A", sol.el[e].spec.current_A);
                cJSON_AddNumberToObject(x, "voltage_V", sol.el[e].voltage_V);
                cJSON_AddItemToArray(els, x);
            }
            vp_solution_results_json(&sol, root);
            cJSON *tm = cJSON_AddObjectToObject(root, "time_s");
            cJSON_AddNumberToObject(tm, "read", t_read);
            cJSON_AddNumberToObject(tm, "evaluate", t_eval);
            char *txt = cJSON_Print(root);
            cJSON_Delete(root);
            snprintf(path, sizeof path, "%s/results.json", od.tmp);
            FILE *fp = txt ? fopen(path, "w") : NULL;
            if (!fp || fputs(txt, fp) < 0 || fclose(fp) != 0) st = vp_error_set(VP_ERR_IO, "%s/results.json: cannot write", out);
            free(txt);
            snprintf(path, sizeof path, "%s/magE.nii.gz", od.tmp);
            if (!st && lpath) st = magE_on_labels(&lf, &lab, &magE);
            if (!st)
                st = vp_nifti_write_scalar(path, lpath ? &lab.grid : &lf.grid, magE, "|E| (V/m) by superposition of a leadfield");
            if (!st) st = vp_outdir_commit(&od);
            else vp_outdir_abort(&od);
        }
    }
    if (!st)
        printf("V0 = %.6g V, impedance %.6g ohm, power %.6g W (read %.3f s, superposition %.3f s, output %.3f s)%s%s\n", sol.V0,
               sol.impedance, sol.power_W, t_read, t_eval, vp_time_now() - t2, out ? " -> " : "", out ? out : "");
    free(magE);
    vp_labels_free(&lab);
    vp_solution_free(&sol);
    vp_solve_config_free(&m);
    vp_leadfield_free(&lf);
    return st ? vp_cli_fail(cmd) : 0;
}

const vp_cmd vp_cmd_leadfield_eval = {
    "leadfield-eval", "leadfield-eval LF.h5 --montage M.json [-o DIR] [--labels LABELS]",
    "any montage on a leadfield's electrodes by superposition: voltages, V0, brain metrics, |E|",
    "The montage names the leadfield's positions (\"position\": \"C3\"); its currents must sum to zero.\n"
    "The result equals a direct current-electrode solve with every pad of the leadfield on the head.\n"
    "Metrics are solve's (Eq. 5.1 averages, mean |E| and |J|, grey-matter percentiles and focality) for\n"
    "the brain tissues and regions; per-tissue power and S need the whole body (use solve).",
    opts, run};
