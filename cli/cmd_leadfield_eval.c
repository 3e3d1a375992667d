/* `voxphantom leadfield-eval`: any montage on a leadfield's electrodes by superposition, with
 * solve's metrics (fd_solver/vp_leadfield.h). */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_atomic.h"
#include "vp_cli.h"
#include "vp_fields_io.h"
#include "vp_leadfield.h"
#include "vp_log.h"
#include "vp_outdir.h"
#include "vp_solve_json.h"

static const vp_opt_def opts[] = {
    {"montage", 0, "FILE", "montage JSON: electrodes at the leadfield's positions with currents summing to zero", NULL,
     VP_OPT_REQUIRED},
    {"output", 'o', "DIR", "output folder: results.json (the metrics as solve writes them) and magE.nii.gz (|E| on the "
                           "brain)"},
    VP_OPT_DEPRECATED("out", 0, "output"),
    VP_OPT_END};

static int run(const vp_cmd *cmd, vp_opts *o)
{
    if (o->n_pos != 1) return vp_cli_usage_error(cmd, "expected one leadfield file");
    const char *mpath = vp_opts_get(o, "montage"), *out = vp_opts_get(o, "output");
    double t0 = vp_time_now();
    vp_leadfield lf;
    vp_status st = vp_leadfield_read(o->pos[0], &lf);
    double t_read = vp_time_now() - t0;
    vp_solve_config m;
    vp_solve_config_default(&m);
    vp_electrode_spec d;
    vp_electrode_spec_default(&d);
    if (!st) st = vp_montage_read(mpath, &d.pad, &m);
    if (!st && m.bc_given && m.bc != VP_BC_CURRENT)
        st = vp_error_set(VP_ERR_ARG, "%s: a leadfield holds current-electrode solves; the montage asks for \"bc\": \"voltage\"", mpath);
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
    double t_eval = vp_time_now() - t1;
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
            if (!st) st = vp_nifti_write_scalar(path, &lf.grid, magE, "|E| (V/m) by superposition of a leadfield");
            if (!st) st = vp_outdir_commit(&od);
            else vp_outdir_abort(&od);
        }
    }
    if (!st)
        printf("V0 = %.6g V, impedance %.6g ohm, power %.6g W (read %.3f s, superposition %.3f s)%s%s\n", sol.V0, sol.impedance,
               sol.power_W, t_read, t_eval, out ? " -> " : "", out ? out : "");
    free(magE);
    vp_solution_free(&sol);
    vp_solve_config_free(&m);
    vp_leadfield_free(&lf);
    return st ? vp_cli_fail(cmd) : 0;
}

const vp_cmd vp_cmd_leadfield_eval = {
    "leadfield-eval", "leadfield-eval LF.h5 --montage M.json [-o DIR]",
    "any montage on a leadfield's electrodes by superposition: voltages, V0, brain metrics, |E|",
    "The montage names the leadfield's positions (\"position\": \"C3\"); its currents must sum to zero.\n"
    "The result equals a direct current-electrode solve with every pad of the leadfield on the head.\n"
    "Metrics are solve's (Eq. 5.1 averages, mean |E| and |J|, grey-matter percentiles and focality) for\n"
    "the brain tissues and regions; per-tissue power and S need the whole body (use solve).",
    opts, run};
