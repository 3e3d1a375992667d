/* `voxphantom sweep`: the cross product of a spec's axes (montages, conductivity variants, body
 * scaling, resolution) on one head, the work shared between cases (fd_solver/vp_sweep.h,
 * docs/sweep.md). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "vp_cli.h"
#include "vp_head_opts.h"
#include "vp_labels_io.h"
#include "vp_log.h"
#include "vp_memory.h"
#include "vp_phantom.h"
#include "vp_resample.h"
#include "vp_sweep.h"

static const vp_opt_def opts[] = {
    {"spec", 0, "FILE", "the sweep spec (JSON, docs/sweep.md)", NULL, VP_OPT_REQUIRED},
    {"output", 'o', "DIR", "output folder: sweep.csv, sweep.json, cases/, fields/", NULL, VP_OPT_REQUIRED},
    {"resume", 0, NULL, "finish an interrupted sweep in DIR: finished cases are kept, the others solved"},
    {"res", 'r', "MM", "voxel size of phantom:head when the spec has no resolution axis", "2"},
    {"tissues", 'T', "TSV", "tissue table for label formats without one (.nii, .hdr)"},
    VP_HEAD_OPT_DEFS,
    VP_OPT_DEPRECATED("out", 0, "output"),
    VP_OPT_END};

/* the volume at another resolution: the phantom made anew, or the file resampled (through its
 * sub-voxel geometry when it has one, as `voxphantom resample` does) */
typedef struct {
    int phantom;
    const vp_labels *v;
} source;

static vp_status labels_at(void *ctx, double res_mm, vp_labels *out)
{
    const source *s = ctx;
    if (s->phantom) return vp_phantom_head(res_mm, out);
    const double sp[3] = {res_mm, res_mm, res_mm};
    return s->v->geometry ? vp_labels_resample_geometry(s->v, sp, out) : vp_labels_resample(s->v, res_mm, out);
}

static int run(const vp_cmd *cmd, vp_opts *o)
{
    if (o->n_pos != 1) return vp_cli_usage_error(cmd, "expected one label volume (or phantom:head)");
    const char *spec_path = vp_opts_get(o, "spec"), *out = vp_opts_get(o, "output");
    double res = 2.0; /* --threads is a common option: vp_opts_parse checked it and set OpenMP's count */
    if (vp_opts_double(o, "res", &res)) return vp_cli_usage_error(cmd, "%s", vp_error_message());
    vp_tune_allocator();
    source src = {strcmp(o->pos[0], "phantom:head") == 0, NULL};
    vp_labels lab;
    vp_labels_init(&lab);
    vp_status st = src.phantom ? vp_phantom_head(res, &lab) : vp_labels_read(o->pos[0], vp_opts_get(o, "tissues"), &lab);
    if (!st) st = vp_cli_head_apply(o, &lab, o->pos[0]);
    src.v = &lab;
    vp_sweep_spec spec;
    memset(&spec, 0, sizeof spec);
    if (!st) st = vp_sweep_spec_read(spec_path, &lab.tissues, &spec);
    if (!st) {
        vp_sweep_opts so = {vp_opts_has(o, "resume"), isatty(2) && vp_log_get_level() < VP_LOG_DEBUG, o->pos[0], labels_at, &src};
        double t0 = vp_time_now();
        st = vp_sweep_run(&lab, &spec, &so, out);
        if (!st) printf("sweep: %zu cases in %.1f s -> %s/sweep.csv\n", spec.n_cases, vp_time_now() - t0, out);
    }
    vp_sweep_spec_free(&spec);
    vp_labels_free(&lab);
    return st ? vp_cli_fail(cmd) : 0;
}

const vp_cmd vp_cmd_sweep = {
    "sweep", "sweep LABELS --spec SPEC.json -o DIR [--resume] [options]",
    "tDCS sweeps: montages x conductivity variants x body scale x resolution, the work shared between cases",
    "LABELS is a label volume, or phantom:head for the built-in head phantom (made anew at each resolution).\n"
    "One row per case in DIR/sweep.csv and DIR/sweep.json (V0, impedance, per region and tissue Jz_avg,\n"
    "Jxy_avg, mean |E| and |J|, S, power, grey-matter percentiles and focality), DIR/cases/ a file per\n"
    "finished case (--resume keeps them), DIR/fields/CASE/ the fields of the cases the spec names.\n"
    "With current electrodes the montages share one set of pads and come from superposition of one solve\n"
    "per pad. See docs/sweep.md for the spec.",
    opts, run};
