/* `voxphantom info FILE`: what a label volume holds (geometry, bounding box, tissues and regions
 * with voxel counts and volumes, landmarks), as text or JSON. */
#include <stdio.h>

#include "vp_cli.h"
#include "vp_labels_info.h"
#include "vp_labels_io.h"

static const vp_opt_def opts[] = {
    {"json", 0, NULL, "print JSON instead of text"},
    {"tissues", 't', "TSV", "tissue table for a file that carries none (e.g. data/tissues_colin27.tsv)"},
    VP_OPT_END};

static int run(const vp_cmd *cmd, vp_opts *o)
{
    if (o->n_pos != 1) return vp_cli_usage_error(cmd, "expected one label file");
    vp_labels v;
    if (vp_labels_read(o->pos[0], vp_opts_get(o, "tissues"), &v)) return vp_cli_fail(cmd);
    vp_status s = vp_labels_info_print(stdout, &v, o->pos[0], vp_opts_has(o, "json"));
    vp_labels_free(&v);
    return s ? vp_cli_fail(cmd) : 0;
}

const vp_cmd vp_cmd_info = {"info", "info FILE [--json] [--tissues T.tsv]",
                            "summary of a label volume: geometry, tissue and region volumes, landmarks",
                            "FILE is any readable label format (.vdb .nii .nii.gz .hdr/.img .mha). Volumes in mL; the bounding\n"
                            "box is that of the labelled (non-zero) voxels, by their outer faces, in RAS mm.",
                            opts, run};
