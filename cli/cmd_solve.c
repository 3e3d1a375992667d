/* `voxphantom solve`: tDCS current flow on a label volume (fd_solver/vp_solve.h): electrodes
 * or a montage, boundary conditions, the multigrid solve, fields, metrics and figures into an
 * output folder. */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "vp_cli.h"
#include "vp_dielectric.h"
#include "vp_head_opts.h"
#include "vp_labels_io.h"
#include "vp_labels_scan.h"
#include "vp_log.h"
#include "vp_memory.h"
#include "vp_petsc.h"
#include "vp_solve.h"
#include "vp_solver_opts.h"

static const vp_opt_def opts[] = {
    {"output", 'o', "DIR", "output folder (results.json, regions.csv, phi/E/J.nii.gz, fields.vdb, PNGs)", NULL,
     VP_OPT_REQUIRED},
    {"anode", 0, "POS", "anode position: 10-20 name (C3), landmark (shoulder_left) or x,y,z in RAS mm"},
    {"cathode", 0, "POS", "cathode position (same forms as --anode)"},
    {"montage", 0, "FILE", "montage JSON with several electrodes (currents sum to zero), instead of --anode/--cathode"},
    {"current", 0, "I", "current through the anode", "2mA"},
    {"bc", 0, "KIND", "voltage (default: fixed voltage on the pads' outer faces, scaled to the current) or current "
                      "(uniform normal current density, Neumann)"},
    {"faces", 0, "SCHEME", "face conductances: harmonic (harmonic mean of the two voxels) or subvoxel (interfaces from "
                           "smoothed tissue level sets, cut-cell apertures at the skin)", VP_FACES_DEFAULT_NAME},
    {"pad-shape", 0, "SHAPE", "rect or disc", "rect"},
    {"pad-size", 0, "SIZE", "WxH in mm for rect (default 50x50), diameter in mm for disc"},
    {"pad-thickness", 0, "MM", "saline pad thickness in mm; 0: no pad voxels", "3"},
    VP_PAD_SIGMA_OPT_DEF,
    {"pad-angle", 0, "DEG", "rotation of the pads about the skin normal in degrees", "0"},
    {"sigma", 0, "T=S,..", "conductivity overrides in S/m, e.g. skin=0.25,csf=1.79"},
    {"sigma-from", 0, "MODEL", "conductivities from the Gabriel 1996 model at a frequency: gabriel:1kHz"},
    {"tissues", 'T', "TSV", "tissue table for label formats without one (.nii, .hdr)"},
    VP_HEAD_OPT_DEFS,
    {"tol", 0, "X", "relative residual to reach", "1e-8"},
    {"max-iter", 0, "N", "iteration limit; not converging is an error", "200"},
    {"backend", 0, "NAME", "native (multigrid CG) or petsc (PETSc's KSP, run under mpirun -n N; "
                           "default -ksp_type cg -pc_type hypre: BoomerAMG, 3-D settings)", "native"},
    {"petsc-options", 0, "STR", "PETSc options for --backend petsc, e.g. \"-pc_type hypre\" (PETSC_OPTIONS works too)"},
    {"check-sensitivity", 0, NULL, "also re-solve with each conductivity +20% (Table 5.3) besides the exact responses"},
    {"no-png", 0, NULL, "skip the PNG figures"},
    {"fields", 0, "LIST", "fields to write: phi,E,J,magE or none (metrics only)", "magE,phi"},
    {"fields-format", 0, "LIST", "nifti (.nii.gz), nii (uncompressed), vdb (fields.vdb, active voxels) and/or hdf5 "
                                 "(fields.h5, every rank writing its part; --backend petsc)", "nifti"},
    {"crop", 0, "BOX", "box of the field files: body (the conducting body and pads) or head", "body"},
    VP_OPT_DEPRECATED("out", 0, "output"),
    VP_OPT_END};

static int fail_usage(const vp_cmd *cmd) { return vp_cli_usage_error(cmd, "%s", vp_error_message()); }

/* --fields, --fields-format and --crop into the output options */
static vp_status output_options(const vp_opts *o, vp_solve_output_opts *oo)
{
    const char *v;
    vp_status st;
    if ((v = vp_opts_value(o, "fields")) && (st = vp_solve_fields_parse(v, &oo->fields))) return st;
    if ((v = vp_opts_value(o, "fields-format"))) {
        oo->nifti = 0, oo->vdb = 0, oo->hdf5 = 0;
        char buf[128];
        snprintf(buf, sizeof buf, "%s", v);
        for (char *save = NULL, *t = strtok_r(buf, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
            if (strcmp(t, "nifti") == 0) oo->nifti = 1;
            else if (strcmp(t, "nii") == 0) oo->nifti = 2;
            else if (strcmp(t, "vdb") == 0) oo->vdb = 1;
            else if (strcmp(t, "hdf5") == 0) oo->hdf5 = 1;
            else return vp_error_set(VP_ERR_ARG, "--fields-format: '%s' is not nifti, nii, vdb or hdf5", t);
        }
    }
    if ((v = vp_opts_value(o, "crop"))) {
        if (strcmp(v, "body") == 0) oo->crop = VP_CROP_BODY;
        else if (strcmp(v, "head") == 0) oo->crop = VP_CROP_HEAD;
        else return vp_error_set(VP_ERR_ARG, "--crop: '%s' is neither body nor head", v);
    }
    return VP_OK;
}

/* --sigma-from gabriel:FREQ: every row of the table but the pads' saline from the Gabriel 1996
 * model at FREQ */
static vp_status sigma_from(const char *v, vp_tissue_table *tissues)
{
    double f;
    if (strncasecmp(v, "gabriel:", 8) != 0)
        return vp_error_set(VP_ERR_ARG, "--sigma-from: '%s' should be gabriel:FREQ (e.g. gabriel:1kHz)", v);
    vp_status st = vp_parse_quantity(v + 8, "Hz", "--sigma-from", &f);
    if (st) return st;
    /* the pads stay saline (no Gabriel tissue): the model sets every other row */
    vp_tissue_table t;
    vp_tissue_table_init(&t);
    for (int i = 0; i < tissues->n && !st; i++)
        if (strcasecmp(tissues->rows[i].name, "saline") != 0) st = vp_tissue_table_add(&t, &tissues->rows[i]);
    if (!st) st = vp_dielectric_set_sigma(&t, f);
    for (int i = 0; i < t.n && !st; i++) vp_tissue_table_find_id_mut(tissues, t.rows[i].id)->sigma = t.rows[i].sigma;
    vp_tissue_table_free(&t);
    return st;
}

/* The command as given (options in the parser's order), for results.json. */
static void command_line(const vp_opts *o, char *buf, size_t size)
{
    size_t len = (size_t)snprintf(buf, size, "voxphantom solve %s", o->pos[0]);
    for (int i = 0; i < o->n_hits && len < size; i++)
        len += (size_t)snprintf(buf + len, size - len, " --%s%s%s", o->hits[i].def->name, o->hits[i].value ? " " : "",
                                o->hits[i].value ? o->hits[i].value : "");
}

/* The label file read box by box (vp_labels_source) for the PETSc ranks. */
typedef struct {
    const char *path, *tissues;
} box_reader;

static vp_status read_box(void *ctx, const int lo[3], const int hi[3], vp_labels *out)
{
    const box_reader *r = ctx;
    return vp_labels_read_box(r->path, r->tissues, lo, hi, out);
}

static vp_status scan_labels(void *ctx, struct vp_labels_scan *out)
{
    const box_reader *r = ctx;
    /* the body's box and mask are what the placement takes: the coarse view at its smallest */
    return vp_labels_scan_vdb(r->path, NULL, 64, out);
}

/* --backend petsc on several ranks reads a .vdb by box: every rank only the tables here and its
 * own boxes of the file during the solve (vp_solve_config.source); rank 0 places the electrodes
 * from a streamed pass over the file and boxes of it. The options that edit the whole volume
 * (--landmarks, --positions, --regions) and the other formats keep the whole read on every rank. */
static int read_by_box(const vp_opts *o, vp_solve_backend backend)
{
    const char *path = o->pos[0];
    const size_t n = strlen(path);
    return backend == VP_BACKEND_PETSC && vp_petsc_size() > 1 && n > 4 && strcmp(path + n - 4, ".vdb") == 0 &&
           !vp_opts_has(o, "landmarks") && !vp_opts_has(o, "positions") && !vp_opts_has(o, "regions");
}

static int run_solve(const vp_cmd *cmd, vp_opts *o, vp_solve_backend backend)
{
    if (o->n_pos != 1) return vp_cli_usage_error(cmd, "expected one label volume");
    const char *out = vp_opts_get(o, "output");
    const char *montage = vp_opts_get(o, "montage");
    const char *anode = vp_opts_get(o, "anode"), *cathode = vp_opts_get(o, "cathode");
    if (montage && (anode || cathode)) return vp_cli_usage_error(cmd, "give either --montage or --anode/--cathode");
    if (!montage && (!anode || !cathode)) return vp_cli_usage_error(cmd, "missing --anode and --cathode (or --montage)");

    vp_solve_config c;
    vp_solve_config_default(&c);
    c.backend = backend;
    vp_electrode_spec base;
    vp_electrode_spec_default(&base);
    const char *v;
    if ((v = vp_opts_get(o, "bc"))) {
        if (strcmp(v, "voltage") == 0) c.bc = VP_BC_VOLTAGE;
        else if (strcmp(v, "current") == 0) c.bc = VP_BC_CURRENT;
        else return vp_cli_usage_error(cmd, "--bc: '%s' is neither voltage nor current", v);
        c.bc_given = 1;
    }
    if (vp_cli_solver_apply(o, &base.pad, &c) || vp_opts_double(o, "pad-angle", &base.pad.angle_deg) ||
        vp_opts_int(o, "threads", &c.solve.n_threads))
        return fail_usage(cmd);
    /* --threads is a common option: vp_opts_parse checked its range and set OpenMP's count */
    vp_tune_allocator(); /* freed arrays stay in the heap for the next stage (core/vp_memory.h) */
    c.solve.verbose = vp_log_get_level() >= VP_LOG_DEBUG;
    c.check_sensitivity = vp_opts_has(o, "check-sensitivity");

    if (montage) {
        if (vp_opts_has(o, "current")) return vp_cli_usage_error(cmd, "--current does not apply to a --montage (give currents in it)");
        if (vp_montage_read(montage, &base.pad, &c)) {
            vp_solve_config_free(&c);
            return vp_cli_fail(cmd);
        }
    } else {
        double I;
        if (vp_parse_quantity((v = vp_opts_value(o, "current")), "A", "--current", &I)) return fail_usage(cmd);
        if (!(I > 0)) return vp_cli_usage_error(cmd, "--current must be > 0 (got %s): nothing to solve", v);
        c.el = calloc(2, sizeof *c.el);
        if (!c.el) return vp_cli_fail(cmd);
        c.n_el = 2;
        c.el[0] = base, c.el[1] = base;
        snprintf(c.el[0].name, sizeof c.el[0].name, "anode");
        snprintf(c.el[1].name, sizeof c.el[1].name, "cathode");
        snprintf(c.el[0].position, sizeof c.el[0].position, "%s", anode);
        snprintf(c.el[1].position, sizeof c.el[1].position, "%s", cathode);
        c.el[0].current_A = I, c.el[1].current_A = -I;
    }
    if (vp_montage_check(&c)) {
        vp_solve_config_free(&c);
        return vp_cli_fail(cmd);
    }

    /* the output options before the solve: a bad one costs no solve */
    vp_solve_output_opts oo;
    vp_solve_output_opts_default(&oo);
    oo.png = !vp_opts_has(o, "no-png");
    if (output_options(o, &oo)) {
        vp_solve_config_free(&c);
        return fail_usage(cmd);
    }
    if (oo.hdf5 && oo.fields && backend != VP_BACKEND_PETSC) {
        vp_solve_config_free(&c);
        return vp_cli_usage_error(cmd, "--fields-format hdf5 is written by the PETSc backend (--backend petsc under mpirun); "
                                       "the native solve writes nifti, nii or vdb");
    }
    vp_labels lab;
    vp_labels_init(&lab);
    box_reader br = {o->pos[0], vp_opts_get(o, "tissues")};
    const vp_labels_source src = {read_box, scan_labels, &br};
    const int zero[3] = {0, 0, 0};
    vp_status st;
    const int boxed = read_by_box(o, backend);
    if (boxed) {
        c.source = &src;
        st = read_box(&br, zero, zero, &lab);
    } else
        st = vp_labels_read(o->pos[0], vp_opts_get(o, "tissues"), &lab);
    if (!st) st = vp_cli_head_apply(o, &lab, o->pos[0]);
    if (!st && (v = vp_opts_get(o, "sigma-from"))) st = sigma_from(v, &lab.tissues);
    if (!st && (v = vp_opts_get(o, "sigma"))) st = vp_sigma_overrides_apply(&lab.tissues, v);
    if (backend == VP_BACKEND_PETSC) st = vp_petsc_agree(st); /* a read that failed on one rank stops all */
    vp_solution sol;
    memset(&sol, 0, sizeof sol);
    /* natively, and by box (every rank then reads its boxes of the file), nothing after the
     * domain reads the input's voxels: it takes them (below) */
    const int taking = backend != VP_BACKEND_PETSC || boxed;
    if (!st) st = taking ? vp_solve_prepare_taking(&lab, &c, &sol) : vp_solve_prepare(&lab, &c, &sol);
    /* what the writer would refuse, before the solve, and what the metrics pass keeps for it */
    if (!st && (st = vp_solve_output_prepare(&sol, &c, &oo))) vp_solution_free(&sol);
    /* the domain holds its cells (the input's own, cropped in place, or a cropped copy where its
     * margin reaches beyond the volume) and nothing after it reads the input's voxels: what is
     * left of them goes back to the heap for the face cache, the system and the solver. Read by
     * box the geometry goes too (each box read carries its own: fd_solver/solve_part.c) */
    if (!st && taking) vp_labels_free_voxels(&lab);
    if (!st && boxed) vp_labels_set_geometry(&lab, NULL);
    /* nothing after the face cache reads the geometry: its values go to the system and the solver */
    if (!st && backend == VP_BACKEND_NATIVE && !c.check_sensitivity && sol.geo == lab.geometry)
        sol.release_geometry = lab.geometry;
    if (!st) st = vp_solve_run_prepared(&lab, &c, &sol);
    if (!st) {
        char cmdline[4096];
        command_line(o, cmdline, sizeof cmdline);
        oo.input_path = o->pos[0], oo.command_line = cmdline;
        st = vp_solve_write(&sol, &lab, &c, &oo, out); /* MPI: collective, rank 0 makes the folder */
        if (!st)
            printf("V0 = %.6g V, impedance %.6g ohm, power %.6g W, %d iterations (%d solves) -> %s\n", sol.V0, sol.impedance,
                   sol.power_W, sol.stats.iterations, sol.n_solves, out);
        vp_solution_free(&sol);
    }
    vp_labels_free(&lab);
    vp_solve_config_free(&c);
    return st ? vp_cli_fail(cmd) : 0;
}

/* --backend petsc: MPI and PETSc around the whole command, so that ranks other than 0 stay
 * silent from the first message on */
static int run(const vp_cmd *cmd, vp_opts *o)
{
    const char *b = vp_opts_get(o, "backend");
    if (b && strcmp(b, "native") != 0 && strcmp(b, "petsc") != 0)
        return vp_cli_usage_error(cmd, "--backend: '%s' is neither native nor petsc", b);
    if (!b || strcmp(b, "native") == 0) {
        if (vp_opts_has(o, "petsc-options")) return vp_cli_usage_error(cmd, "--petsc-options needs --backend petsc");
        return run_solve(cmd, o, VP_BACKEND_NATIVE);
    }
    if (vp_petsc_init(vp_opts_get(o, "petsc-options"))) {
        vp_petsc_finalize();
        return vp_cli_fail(cmd);
    }
    int r = run_solve(cmd, o, VP_BACKEND_PETSC);
    vp_petsc_finalize();
    return r;
}

const vp_cmd vp_cmd_solve = {
    "solve", "solve LABELS (--anode POS --cathode POS | --montage M.json) [options] -o DIR",
    "tDCS current flow: multigrid finite differences, fields, region metrics, voltage responses",
    "Positions: 10-20 names (Nz Fpz Fp1 Fp2 Fz F3 F4 F7 F8 Cz C3 C4 T7 T8 P7 P8 Pz P3 P4 O1 O2 Oz Iz)\n"
    "  from the landmarks nasion, inion, preauricular_left/right and vertex; a landmark name; or\n"
    "  x,y,z in RAS mm. Every position is projected onto the skin.\n"
    "Pads are grown outward from the skin under their footprint (conformal, no gap).\n"
    "Outputs in SI units at voxel centres: phi (V), E (V/m), J (A/m^2); results.json has V0, the\n"
    "impedance, the power, per tissue and region averages (Eq. 5.1) and the voltage response S of\n"
    "every tissue (Eq. 5.2), computed exactly from the same solve. See docs/solver.md.",
    opts, run};
