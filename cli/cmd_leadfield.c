/* `voxphantom leadfield`: one current-electrode solve per electrode of a cap against a
 * reference, into an HDF5 leadfield (fd_solver/vp_leadfield.h, docs/sweep.md). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include "vp_cli.h"
#include "vp_head_opts.h"
#include "vp_labels_io.h"
#include "vp_leadfield.h"
#include "vp_log.h"
#include "vp_memory.h"
#include "vp_positions.h"
#include "vp_solver_opts.h"

static const vp_opt_def opts[] = {
    {"output", 'o', "FILE", "the leadfield file (.h5)", NULL, VP_OPT_REQUIRED},
    {"electrodes", 0, "SET", "10-20 (the 21 positions Fp1 .. O2, Fpz, Oz), 10-10, a list (C3,C4,Cz) or a cap file of "
                             "named positions", "10-20"},
    {"reference", 0, "POS", "the reference electrode: every basis solve returns its current there", "Cz"},
    {"pad-shape", 0, "SHAPE", "disc or rect", "disc"},
    {"pad-size", 0, "SIZE", "diameter in mm for disc (default 12), WxH in mm for rect"},
    {"pad-thickness", 0, "MM", "saline pad thickness in mm", "3"},
    VP_PAD_SIGMA_OPT_DEF,
    {"sigma", 0, "T=S,..", "conductivity overrides in S/m, e.g. skin=0.25"},
    {"tissues", 'T', "TSV", "tissue table for label formats without one (.nii, .hdr)"},
    {"faces", 0, "SCHEME", "subvoxel or harmonic", VP_FACES_DEFAULT_NAME},
    {"tol", 0, "X", "relative residual of each solve", "1e-8"},
    {"max-iter", 0, "N", "iteration limit per solve", "200"},
    {"float16", 0, NULL, "store E in half precision (half the file; about 3 significant digits)"},
    VP_HEAD_OPT_DEFS,
    VP_OPT_DEPRECATED("out", 0, "output"),
    VP_OPT_END};

/* the electrode positions of --electrodes into *pos (malloc'd), *n */
static vp_status electrode_set(const char *set, vp_labels *v, char (**pos)[128], int *n)
{
    *pos = NULL, *n = 0;
    const char *const *names = NULL;
    vp_cap cap;
    memset(&cap, 0, sizeof cap);
    int from_cap = 0, cap_n = 0;
    if (strcasecmp(set, "10-20") == 0) names = vp_1020_names;
    else if (strcasecmp(set, "10-10") == 0) names = vp_1010_names;
    else if (access(set, R_OK) == 0 || strchr(set, '/') || strstr(set, ".csv")) {
        vp_status st = vp_cap_read(set, &cap);
        if (!st) st = vp_cap_apply(v, &cap, set, NULL);
        if (st) {
            vp_cap_free(&cap);
            return st;
        }
        from_cap = 1, cap_n = cap.n;
    }
    /* a list of names, or the names of one of the sets (Nz and Iz are landmarks, not electrodes; the
     * old names T3-T6 are aliases) */
    size_t cap_pos = 64 + (size_t)cap_n + strlen(set);
    char(*p)[128] = calloc(cap_pos, sizeof *p);
    if (!p) {
        vp_cap_free(&cap);
        return vp_error_set(VP_ERR_MEM, "--electrodes: out of memory");
    }
    int k = 0;
    if (names) {
        for (int i = 0; names[i] && k < (int)cap_pos; i++) {
            const char *s = names[i];
            if (!strcasecmp(s, "Nz") || !strcasecmp(s, "Iz") || !strcasecmp(s, "T3") || !strcasecmp(s, "T4") ||
                !strcasecmp(s, "T5") || !strcasecmp(s, "T6"))
                continue;
            snprintf(p[k++], 128, "%s", s);
        }
    } else if (from_cap) {
        for (int i = 0; i < cap.n; i++)
            if (!cap.fiducial[i]) snprintf(p[k++], 128, "%s", cap.name[i]);
    } else {
        const char *s = set;
        while (*s) {
            const char *e = strchr(s, ',');
            size_t len = e ? (size_t)(e - s) : strlen(s);
            if (len == 0 || len >= 128) {
                free(p);
                return vp_error_set(VP_ERR_ARG, "--electrodes: '%s' is not 10-20, 10-10, a cap file or a list of names", set);
            }
            memcpy(p[k], s, len), p[k][len] = '\0';
            k++;
            s += len + (e ? 1 : 0);
        }
    }
    vp_cap_free(&cap);
    *pos = p, *n = k;
    return VP_OK;
}

static int run(const vp_cmd *cmd, vp_opts *o)
{
    if (o->n_pos != 1) return vp_cli_usage_error(cmd, "expected one label volume");
    const char *out = vp_opts_get(o, "output"), *v;
    vp_leadfield_opts lo;
    memset(&lo, 0, sizeof lo);
    vp_solve_config_default(&lo.base);
    vp_electrode_spec d;
    vp_electrode_spec_default(&d);
    lo.pad = d.pad;
    lo.pad.shape = VP_PAD_DISC, lo.pad.size_mm[0] = lo.pad.size_mm[1] = 12;
    lo.reference = vp_opts_value(o, "reference");
    lo.half = vp_opts_has(o, "float16");
    /* --threads is a common option: vp_opts_parse checked its range and set OpenMP's count */
    if (vp_cli_solver_apply(o, &lo.pad, &lo.base)) return vp_cli_usage_error(cmd, "%s", vp_error_message());
    lo.progress = isatty(2) && vp_log_get_level() < VP_LOG_DEBUG;
    vp_tune_allocator();

    vp_labels lab;
    vp_labels_init(&lab);
    vp_status st = vp_labels_read(o->pos[0], vp_opts_get(o, "tissues"), &lab);
    if (!st) st = vp_cli_head_apply(o, &lab, o->pos[0]);
    if (!st && (v = vp_opts_get(o, "sigma"))) st = vp_sigma_overrides_apply(&lab.tissues, v);
    if (!st) st = electrode_set(vp_opts_value(o, "electrodes"), &lab, &lo.pos, &lo.n);
    vp_leadfield lf;
    vp_leadfield_init(&lf);
    double t0 = vp_time_now();
    if (!st) st = vp_leadfield_compute(&lab, o->pos[0], &lo, &lf);
    if (!st) st = vp_leadfield_write(out, &lf);
    if (!st)
        printf("leadfield: %d electrodes against %s, %zu brain voxels, %.1f s -> %s\n", lf.n_el - 1, lf.name[lf.n_el - 1], lf.nv,
               vp_time_now() - t0, out);
    vp_leadfield_free(&lf);
    free(lo.pos);
    vp_labels_free(&lab);
    return st ? vp_cli_fail(cmd) : 0;
}

const vp_cmd vp_cmd_leadfield = {
    "leadfield", "leadfield LABELS [--electrodes 10-20|10-10|LIST|CAP] [--reference Cz] -o LF.h5 [options]",
    "a leadfield: one current-electrode solve per electrode against a reference, E on the brain, in HDF5",
    "Every pad is on the head in every solve, so any montage on these electrodes is the exact sum of\n"
    "the basis solves (voxphantom leadfield-eval). The file holds the electrode names, positions and\n"
    "voltages, the brain voxels (ijk, tissue, region), the conductivities, each basis's region metrics\n"
    "and E (V/m) of each basis on the brain voxels as float32 (--float16: half). Layout: docs/sweep.md.",
    opts, run};
