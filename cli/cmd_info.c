/* `voxphantom info FILE`: what a label volume holds (geometry, bounding box, tissues and regions
 * with voxel counts and volumes, landmarks), as text or JSON. */
#include <stdio.h>
#include <stdlib.h>

#include "vp_cli.h"
#include "vp_labels_info.h"
#include "vp_labels_io.h"
#include "vp_topology.h"

/* The topology table (voxelize/vp_topology.h) as text or JSON. */
static vp_status print_topology(const vp_labels *v, int json)
{
    vp_tissue_topology *t;
    int n;
    vp_status st = vp_labels_topology(v, &t, &n);
    if (st) return st;
    if (json) printf("{\"topology\": [");
    else printf("%-20s %12s %11s %9s %7s %7s\n", "tissue", "voxels", "components", "cavities", "genus", "euler");
    for (int i = 0; i < n; i++) {
        const vp_tissue *row = vp_tissue_table_find_id(&v->tissues, t[i].id);
        const char *name = row ? row->name : "?";
        if (json)
            printf("%s\n  {\"id\": %u, \"name\": \"%s\", \"voxels\": %zu, \"components\": %ld, \"cavities\": %ld, "
                   "\"genus\": %ld, \"euler\": %ld}",
                   i ? "," : "", t[i].id, name, t[i].voxels, t[i].components, t[i].cavities, t[i].tunnels, t[i].euler);
        else
            printf("%-20s %12zu %11ld %9ld %7ld %7ld\n", name, t[i].voxels, t[i].components, t[i].cavities, t[i].tunnels,
                   t[i].euler);
    }
    if (json) printf("\n]}\n");
    free(t);
    return VP_OK;
}

static const vp_opt_def opts[] = {
    {"json", 0, NULL, "print JSON instead of text"},
    {"topology", 0, NULL, "per tissue: voxels, components, cavities, genus of its boundary (tunnels), Euler characteristic"},
    {"tissues", 't', "TSV", "tissue table for a file that carries none (e.g. data/tissues_colin27.tsv)"},
    VP_OPT_END};

static int run(const vp_cmd *cmd, vp_opts *o)
{
    if (o->n_pos != 1) return vp_cli_usage_error(cmd, "expected one label file");
    vp_labels v;
    if (vp_labels_read(o->pos[0], vp_opts_get(o, "tissues"), &v)) return vp_cli_fail(cmd);
    vp_status s = vp_opts_has(o, "topology") ? print_topology(&v, vp_opts_has(o, "json"))
                                             : vp_labels_info_print(stdout, &v, o->pos[0], vp_opts_has(o, "json"));
    vp_labels_free(&v);
    return s ? vp_cli_fail(cmd) : 0;
}

const vp_cmd vp_cmd_info = {"info", "info FILE [--json] [--topology] [--tissues T.tsv]",
                            "summary of a label volume: geometry, tissue and region volumes, landmarks",
                            "FILE is any readable label format (.vdb .nii .nii.gz .hdr/.img .mha). Volumes in mL; the bounding\n"
                            "box is that of the labelled (non-zero) voxels, by their outer faces, in RAS mm.\n"
                            "--topology: a tissue is the union of its voxels as closed cubes (26-connected); its cavities\n"
                            "are the 6-connected pockets it encloses; genus = components + cavities - Euler characteristic\n"
                            "(a closed shell: 1 component, 1 cavity, genus 0).",
                            opts, run};
