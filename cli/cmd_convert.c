/* `voxphantom convert IN OUT`: a label volume from one format to another, chosen by the file
 * extensions; the tissue table, regions, landmarks and provenance travel where OUT can hold them. */
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "vp_cli.h"
#include "vp_labels_io.h"
#include "vp_log.h"
#include "vp_topology.h"

static const vp_opt_def opts[] = {
    {"tissues", 't', "TSV", "tissue table for IN (overrides the one in the file), e.g. data/tissues_colin27.tsv"},
    {"close-shells", 0, "T,..", "close the shells of these tissues, outermost first (e.g. skin,fat,skull,csf): a voxel "
                                "enclosed by a shell that touches the outside through a face joins the shell"},
    VP_OPT_END};

static int run(const vp_cmd *cmd, vp_opts *o)
{
    if (o->n_pos != 2) return vp_cli_usage_error(cmd, "expected IN and OUT");
    const char *in = o->pos[0], *out = o->pos[1];
    if (vp_format_from_path(out) == VP_FMT_UNKNOWN || vp_format_from_path(out) == VP_FMT_ANALYZE) {
        vp_error_set(VP_ERR_ARG, "%s: cannot write this format (use .vdb .nii .nii.gz .mha .vti)", out);
        return vp_cli_fail(cmd);
    }
    /* Refuse an unwritable destination before the (possibly long) read. */
    char dir[4096];
    const char *slash = strrchr(out, '/');
    snprintf(dir, sizeof dir, "%.*s", slash ? (int)(slash - out) + (slash == out) : 1, slash ? out : ".");
    if (access(dir, W_OK) != 0) {
        vp_error_set(VP_ERR_IO, "%s: cannot write into %s: %s", out, dir, strerror(errno));
        return vp_cli_fail(cmd);
    }
    vp_labels v;
    if (vp_labels_read(in, vp_opts_get(o, "tissues"), &v)) return vp_cli_fail(cmd);
    vp_status s = VP_OK;
    const char *shells = vp_opts_get(o, "close-shells");
    if (shells) {
        char buf[1024];
        const char *names[64];
        int n = 0;
        snprintf(buf, sizeof buf, "%s", shells);
        for (char *save = NULL, *t = strtok_r(buf, ",", &save); t && n < 64; t = strtok_r(NULL, ",", &save)) names[n++] = t;
        size_t changed = 0;
        if (!(s = vp_labels_close_shells(&v, names, n, &changed)))
            vp_log_info("%s: %zu voxels relabelled to close the shells %s", in, changed, shells);
    }
    if (!s) s = vp_labels_write(out, &v);
    if (!s) vp_log_info("%s -> %s: %d x %d x %d voxels", in, out, v.grid.nx, v.grid.ny, v.grid.nz);
    vp_labels_free(&v);
    return s ? vp_cli_fail(cmd) : 0;
}

const vp_cmd vp_cmd_convert = {"convert", "convert IN OUT [--tissues T.tsv] [--close-shells T,..]",
                               "convert a label volume between formats (.vdb .nii .nii.gz .hdr/.img .mha -> .vdb .nii .nii.gz .mha .vti)",
                               "The format of each file follows from its extension. NIfTI output also writes\n"
                               "OUT_BASE.label.txt (ITK-SNAP) and OUT_BASE.ctbl (3D Slicer), and OUT_BASE_regions.nii[.gz]\n"
                               "when the volume has regions; .mha output writes OUT_BASE.tissues.tsv and the label files\n"
                               "too. See docs/formats.md.",
                               opts, run};
