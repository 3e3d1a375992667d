/* `voxphantom resample`: a label volume to another voxel size, through its sub-voxel geometry when
 * it has one (level sets interpolated, labels from their rules), else by majority vote (never
 * blends ids); regions, tissue table and landmarks carried along. */
#include <stdio.h>

#include "vp_cli.h"
#include "vp_labels_io.h"
#include "vp_log.h"
#include "vp_resample.h"

static const vp_opt_def opts[] = {
    {"res", 'r', "MM", "new voxel size in mm, 0.05 to 50: one number (isotropic) or x,y,z", NULL, VP_OPT_REQUIRED},
    {"output", 'o', "FILE", "output label volume (.vdb .nii .nii.gz .mha .vti)", NULL, VP_OPT_REQUIRED},
    {"tissues", 'T', "TSV", "tissue table for inputs that do not carry one (default: the sidecar)"},
    {"labels-only", 0, NULL, "majority vote / nearest voxel of the labels even when the input has a sub-voxel geometry "
                            "(which is then dropped)"},
    VP_OPT_DEPRECATED(NULL, 't', "tissues"),
    VP_OPT_END};

static int run(const vp_cmd *cmd, vp_opts *o)
{
    if (o->n_pos != 1) return vp_cli_usage_error(cmd, "expected one input label volume");
    const char *outp = vp_opts_get(o, "output");
    double s[3];
    int n = 0;
    if (vp_opts_doubles(o, "res", s, 3, &n)) return vp_cli_fail(cmd);
    if (n == 1) s[1] = s[2] = s[0];
    else if (n != 3) return vp_cli_usage_error(cmd, "--res takes one number or three (x,y,z)");

    vp_labels in, out;
    if (vp_labels_read(o->pos[0], vp_opts_get(o, "tissues"), &in)) return vp_cli_fail(cmd);
    const int by_geometry = in.geometry && !vp_opts_has(o, "labels-only");
    const int keeps = vp_format_from_path(outp) == VP_FMT_VDB; /* the one format with level sets */
    if ((by_geometry ? vp_labels_resample_geometry : vp_labels_resample_spacing)(&in, s, &out)) {
        vp_labels_free(&in);
        return vp_cli_fail(cmd);
    }
    vp_log_info("resample: %d x %d x %d -> %d x %d x %d voxels, %s", in.grid.nx, in.grid.ny, in.grid.nz, out.grid.nx,
                out.grid.ny, out.grid.nz,
                by_geometry ? (keeps ? "labels from the sub-voxel geometry, its level sets interpolated and written"
                                     : "labels from the sub-voxel geometry (this format keeps no level sets)")
                : in.geometry ? "majority vote of the labels (--labels-only: the sub-voxel geometry dropped)"
                              : "majority vote of the labels (the input has no sub-voxel geometry)");
    vp_labels_free(&in);
    int rc = vp_labels_write(outp, &out) ? vp_cli_fail(cmd) : 0;
    vp_labels_free(&out);
    return rc;
}

const vp_cmd vp_cmd_resample = {
    "resample", "resample LABELS --res MM -o OUT [--labels-only]",
    "resample a label volume (through its sub-voxel geometry, or by majority vote)",
    "The new grid covers the same box, centred on it. An input with a sub-voxel geometry (a .vdb from\n"
    "`phantom` or `voxelize --mesh`) is resampled through it: every level set interpolated trilinearly at the new\n"
    "voxel centres and written with the output (a .vdb keeps it, so `solve` on it uses sub-voxel faces),\n"
    "the labels the geometry's tissues at the new centres with its thin shells closed, each region voxel\n"
    "the majority region of the old voxels of its tissue. Otherwise, or with --labels-only: coarsening\n"
    "takes the majority id of the covered fine voxels (ties: higher tissue priority, then lower id),\n"
    "refining the nearest voxel, and no geometry is written. The log line (-v) says which ran.",
    opts, run};
