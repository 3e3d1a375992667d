/* `voxphantom export`: a label volume, optionally resampled, written as a voxel phantom for an
 * FDTD tool (openEMS, gprMax, MEEP, raw Virtual Population / NICT style, NIfTI, MHA, VTI) with the
 * Gabriel 1996 tissue properties at a chosen frequency. */
#include <stdio.h>

#include "vp_cli.h"
#include "vp_export.h"
#include "vp_labels_io.h"
#include "vp_log.h"
#include "vp_resample.h"

static const vp_opt_def opts[] = {
    {"to", 0, "FORMAT", "openems, gprmax, meep, vpop, nict, nifti, mha or vti", NULL, VP_OPT_REQUIRED},
    {"output", 'o', "OUT", "output file (its extension is added when missing); sidecars go beside it", NULL,
     VP_OPT_REQUIRED},
    {"res", 'r', "MM", "resample to isotropic voxels of MM mm (0.05 to 50) before exporting, as `resample` does"},
    {"labels-only", 0, NULL, "with --res: majority vote / nearest voxel of the labels even when the volume has a "
                            "sub-voxel geometry"},
    {"freq", 'f', "F", "frequency of the tissue properties, e.g. 900MHz (needed by openems, gprmax, meep)"},
    {"tissues", 'T', "TSV", "tissue table for label files that do not carry one"},
    {"boxes", 0, NULL, "openems: only the XML with the tissues as Material boxes (no DiscMaterial HDF5)"},
    VP_OPT_DEPRECATED(NULL, 't', "to"),
    VP_OPT_END};

static int run(const vp_cmd *cmd, vp_opts *o)
{
    if (o->n_pos != 1) return vp_cli_usage_error(cmd, "give exactly one label volume");
    const char *to = vp_opts_get(o, "to"), *out = vp_opts_get(o, "output");
    vp_export_format f;
    if (vp_export_format_parse(to, &f)) return vp_cli_fail(cmd);
    vp_export_options eo = {0};
    const char *fs = vp_opts_get(o, "freq");
    if (fs && (vp_parse_quantity(fs, "Hz", "--freq", &eo.freq_hz) || vp_dielectric_check_freq(eo.freq_hz)))
        return vp_cli_fail(cmd);
    double res = 0;
    if (vp_opts_double(o, "res", &res)) return vp_cli_fail(cmd);
    if (vp_opts_has(o, "res") && !(res > 0)) return vp_cli_usage_error(cmd, "--res must be positive (mm)");
    eo.openems_boxes = vp_opts_has(o, "boxes");
    if (eo.openems_boxes && f != VP_EXPORT_OPENEMS) return vp_cli_usage_error(cmd, "--boxes is for --to openems");

    vp_labels v;
    vp_labels_init(&v);
    if (vp_opts_has(o, "labels-only") && !(res > 0)) return vp_cli_usage_error(cmd, "--labels-only needs --res");
    if (vp_labels_read(o->pos[0], vp_opts_get(o, "tissues"), &v)) return vp_cli_fail(cmd);
    if (res > 0) {
        /* through the level sets where the volume has them (the new centres' tissues, thin shells
         * closed), as `resample` does: the majority vote of the old voxels moves every interface
         * by up to half an old voxel */
        vp_labels r;
        const double sp[3] = {res, res, res};
        const int by_geometry = v.geometry && !vp_opts_has(o, "labels-only");
        vp_status s = (by_geometry ? vp_labels_resample_geometry : vp_labels_resample_spacing)(&v, sp, &r);
        vp_labels_free(&v);
        if (s) return vp_cli_fail(cmd);
        vp_log_info("export: resampled to %g mm, %s", res,
                    by_geometry ? "labels from the sub-voxel geometry" : "majority vote of the labels");
        v = r;
    }
    vp_status s = vp_export_write(&v, f, &eo, out);
    if (!s)
        vp_log_info("export: %s written (%s, %d x %d x %d voxels of %g x %g x %g mm, %d tissues)", out,
                    vp_export_format_name(f), v.grid.nx, v.grid.ny, v.grid.nz, v.grid.spacing_mm[0],
                    v.grid.spacing_mm[1], v.grid.spacing_mm[2], v.tissues.n);
    vp_labels_free(&v);
    return s ? vp_cli_fail(cmd) : 0;
}

const vp_cmd vp_cmd_export = {
    "export", "export LABELS --to FORMAT [--res MM] [--freq F] -o OUT",
    "voxel phantom for FDTD tools (openEMS, gprMax, MEEP, raw, NIfTI/MHA/VTI) with tissue properties",
    "Files written per format (docs/formats.md, section Exports, gives axis order, units, origin, cells):\n"
    "  openems  OUT.xml + OUT.h5 (DiscMaterial) and OUT_boxes.xml (Material boxes: Debian 12's openEMS\n"
    "           cannot read DiscMaterial files), or OUT.xml alone (boxes) with --boxes\n"
    "  gprmax   OUT.h5 + OUT_materials.txt        meep  OUT.h5 (eps_r, sigma, labels)\n"
    "  vpop     OUT.raw + OUT.txt                 nict  OUT.raw + OUT.txt\n"
    "  nifti/mha/vti  the label map (+ OUT_eps_r and OUT_sigma maps with --freq)\n"
    "With --freq every tissue that has voxels needs a Gabriel mapping (gabriel column of the tissue table);\n"
    "uint8 formats (openems, vpop, nict) take at most 255 tissues. Nothing is written on error.\n"
    "--res goes through the volume's sub-voxel geometry when it has one (a .vdb from `phantom` or\n"
    "`voxelize --mesh`), as `resample` does; else, or with --labels-only, by majority vote.\n"
    "  voxphantom export head.vdb --to openems --res 2 --freq 900MHz -o head",
    opts, run};
