/* `voxphantom voxelize --mesh FILE:TISSUE ... --res MM -o LABELS`: closed surface meshes to a
 * label volume (inside by ray parity, overlaps by priority, nested surfaces inner-wins). */
#include <stdlib.h>
#include <string.h>

#include "vp_cli.h"
#include "vp_labels_io.h"
#include "vp_log.h"
#include "vp_mesh_io.h"
#include "vp_surface.h"
#include "vp_voxelize.h"

static const vp_opt_def opts[] = {
    {"mesh", 'm', "FILE[:TISSUE]", "a closed mesh and its tissue name (default: the file's base name); repeat"},
    {"tissues", 'T', "TSV", "tissue table giving ids, colours, conductivities and priorities of the names"},
    {"res", 'r', "MM", "voxel size in mm, 0.05 to 50", "1"},
    {"like", 0, "LABELS", "take the grid (dims, spacing, origin) from this label volume instead"},
    {"mesh-frame", 0, "world|tkr",
     "frame of the mesh coordinates: world (RAS mm); tkr = FreeSurfer surface RAS of the --like volume "
     "(0 mm at its file voxel index n/2 per axis, RAS axes)", "world"},
    {"heal", 0, NULL, "heal meshes with holes or non-manifold edges instead of rejecting them"},
    {"labels-only", 0, NULL, "write the labels without the meshes' level sets (into a .vdb)"},
    {"output", 'o', "FILE",
     "label volume to write (.vdb: labels and each mesh's level set; .nii .nii.gz .mha .vti: labels only)", NULL,
     VP_OPT_REQUIRED},
    VP_OPT_DEPRECATED(NULL, 't', "tissues"),
    VP_OPT_END};

#define MAXM 256

/* FreeSurfer's tkregister ("surface RAS") frame (MRIxfmCRS2XYZtkreg): the volume's own
 * voxel-to-RAS matrix M with its translation replaced so that file voxel (w/2, h/2, d/2) is at 0 mm,
 * i.e. tkr = M (crs - n/2): the axes are RAS already, so world = tkr + (M n/2 + t). Computed from
 * the file's own axes (vp_labels_file_affine), because the reader reorders a mirrored axis and
 * the file voxel n/2 is then not our grid's voxel n/2. */
static void tkr_to_world(vp_mesh *m, const double A[3][4], const int dims[3])
{
    double c[3];
    for (int r = 0; r < 3; r++) c[r] = A[r][0] * 0.5 * dims[0] + A[r][1] * 0.5 * dims[1] + A[r][2] * 0.5 * dims[2] + A[r][3];
    for (int32_t v = 0; v < m->np; v++)
        for (int a = 0; a < 3; a++) m->P[3 * v + a] += c[a];
}

static int run(const vp_cmd *cmd, vp_opts *o)
{
    const char *specs[MAXM];
    int ns = vp_opts_all(o, "mesh", specs, MAXM);
    for (int i = 0; i < o->n_pos && ns < MAXM; i++) specs[ns++] = o->pos[i];
    if (ns == 0) return vp_cli_usage_error(cmd, "give at least one --mesh FILE[:TISSUE]");
    const char *outp = vp_opts_get(o, "output");
    double res = 1;
    if (vp_opts_double(o, "res", &res)) return vp_cli_fail(cmd);
    const char *frame = vp_opts_value(o, "mesh-frame");
    int tkr = 0;
    if (frame && !strcmp(frame, "tkr")) tkr = 1;
    else if (frame && strcmp(frame, "world"))
        return vp_cli_usage_error(cmd, "--mesh-frame must be world or tkr, not '%s'", frame);
    if (tkr && !vp_opts_get(o, "like"))
        return vp_cli_usage_error(cmd, "--mesh-frame tkr needs --like REF (the volume the surfaces were made from)");
    vp_tissue_table tab;
    vp_tissue_table_init(&tab);
    const char *tsv = vp_opts_get(o, "tissues");
    if (tsv && vp_tissue_table_read_tsv(tsv, &tab)) return vp_cli_fail(cmd);

    vp_mesh ms[MAXM];
    vp_vox_input in[MAXM];
    char files[MAXM][1024], names[MAXM][VP_NAME_MAX];
    int n = 0, rc = 0;
    vp_labels L;
    vp_labels_init(&L);
    vp_tissue_table out_tab;
    vp_tissue_table_init(&out_tab);
    for (int i = 0; i < ns; i++) {
        char file[1024], name[VP_NAME_MAX] = "";
        snprintf(file, sizeof file, "%s", specs[i]);
        char *colon = strrchr(file, ':');
        if (colon && colon != file) {
            snprintf(name, sizeof name, "%s", colon + 1);
            *colon = '\0';
        }
        if (vp_mesh_read(file, &ms[n])) {
            rc = vp_cli_fail(cmd);
            goto out;
        }
        if (!name[0]) snprintf(name, sizeof name, "%s", ms[n].name);
        snprintf(files[n], sizeof files[n], "%s", file);
        int64_t nb, nm;
        if (vp_mesh_open_edges(&ms[n], &nb, &nm)) {
            rc = vp_cli_fail(cmd);
            n++;
            goto out;
        }
        if ((nb || nm) && vp_opts_has(o, "heal")) {
            vp_log_warn("voxelize: %s has %lld boundary and %lld non-manifold edges; healing", file, (long long)nb,
                        (long long)nm);
            vp_status hs = vp_mesh_heal(&ms[n], NULL, NULL);
            if (hs) {
                vp_error_set(hs, "%s: %s", file, vp_error_message());
                rc = vp_cli_fail(cmd);
                n++;
                goto out;
            }
        }
        vp_tissue row;
        memset(&row, 0, sizeof row);
        const vp_tissue *t = tsv ? vp_tissue_table_find_name(&tab, name) : NULL;
        if (tsv && !t) {
            vp_error_set(VP_ERR_ARG, "%s: tissue '%s' is not in %s", file, name, tsv);
            rc = vp_cli_fail(cmd);
            n++;
            goto out;
        }
        const vp_tissue *prev = vp_tissue_table_find_name(&out_tab, name);
        if (prev) row = *prev;
        else if (t) row = *t;
        else {
            row.id = (uint16_t)(out_tab.n ? vp_tissue_table_max_id(&out_tab) + 1 : 1);
            snprintf(row.name, sizeof row.name, "%s", name);
            row.rgb[0] = (uint8_t)(60 * row.id), row.rgb[1] = (uint8_t)(100 + 37 * row.id), row.rgb[2] = 160;
        }
        if (!prev && vp_tissue_table_add(&out_tab, &row)) {
            rc = vp_cli_fail(cmd);
            n++;
            goto out;
        }
        snprintf(names[n], sizeof names[n], "%s", row.name);
        in[n].mesh = &ms[n], in[n].id = row.id, in[n].priority = row.priority, in[n].what = files[n], in[n].name = names[n];
        n++;
    }
    vp_grid g;
    const char *like = vp_opts_get(o, "like");
    if (like) {
        vp_labels T;
        if (vp_labels_read(like, NULL, &T)) {
            rc = vp_cli_fail(cmd);
            goto out;
        }
        g = T.grid;
        double A[3][4];
        int dims[3];
        vp_status st = tkr ? vp_labels_file_affine(like, &T, A, dims) : VP_OK;
        vp_labels_free(&T);
        if (st) {
            rc = vp_cli_fail(cmd);
            goto out;
        }
        if (tkr)
            for (int i = 0; i < n; i++) tkr_to_world(&ms[i], A, dims);
    } else {
        const vp_mesh *mp[MAXM];
        for (int i = 0; i < n; i++) mp[i] = &ms[i];
        if (vp_voxelize_grid_for(mp, n, res, &g)) {
            rc = vp_cli_fail(cmd);
            goto out;
        }
    }
    /* the level sets where the output holds them (a .vdb), unless --labels-only */
    int want_ls = vp_format_from_path(outp) == VP_FMT_VDB && !vp_opts_has(o, "labels-only");
    if (want_ls && n > VP_GEOM_MAX_FIELDS) {
        vp_log_warn("voxelize: %d meshes, more than the %d level sets a geometry holds: writing the labels only", n,
                    VP_GEOM_MAX_FIELDS);
        want_ls = 0;
    }
    vp_geometry *geo = NULL;
    if (vp_labels_alloc(&L, &g, 0) || vp_voxelize_meshes_geometry(in, n, &g, L.labels, want_ls ? &geo : NULL)) {
        rc = vp_cli_fail(cmd);
        goto out;
    }
    vp_labels_set_geometry(&L, geo); /* L owns it */
    if (vp_tissue_table_copy(&L.tissues, &out_tab)) {
        rc = vp_cli_fail(cmd);
        goto out;
    }
    char prov[512];
    snprintf(prov, sizeof prov, "voxphantom voxelize of %d mesh(es) at %g x %g x %g mm", n, g.spacing_mm[0],
             g.spacing_mm[1], g.spacing_mm[2]);
    vp_labels_set_provenance(&L, prov);
    if (vp_labels_write(outp, &L)) {
        rc = vp_cli_fail(cmd);
        goto out;
    }
    vp_log_info("voxelize: %d x %d x %d voxels -> %s", g.nx, g.ny, g.nz, outp);
    if (geo)
        vp_log_info("voxelize: %d level sets (band %g mm, %.1f MB) written beside the labels", geo->n_field, geo->band_mm,
                    vp_geometry_bytes(geo) / 1e6);
    else
        vp_log_info("voxelize: labels only, no level sets (%s)", vp_opts_has(o, "labels-only") ? "--labels-only"
                                                                 : n > VP_GEOM_MAX_FIELDS ? "too many meshes"
                                                                                          : "the format holds none");
out:
    for (int i = 0; i < n; i++) vp_mesh_free(&ms[i]);
    vp_labels_free(&L);
    vp_tissue_table_free(&tab);
    vp_tissue_table_free(&out_tab);
    return rc;
}

const vp_cmd vp_cmd_voxelize = {
    "voxelize", "voxelize --mesh FILE[:TISSUE] ... [-T T.tsv] [--res MM | --like LABELS] -o OUT",
    "closed surface meshes to a label volume",
    "Every voxel whose centre lies inside a mesh (exact scanline ray parity) takes that mesh's tissue.\n"
    "Where meshes overlap the tissue of higher priority (from --tissues) wins, and at equal priority the\n"
    "mesh of smaller volume, so nested surfaces (skin, skull, brain) give shells. A mesh with holes or\n"
    "non-manifold edges is an error unless --heal is given. Without --like the grid covers the meshes\n"
    "with one voxel of margin and voxel centres at (k + 1/2) * res mm. --mesh-frame tkr reads FreeSurfer\n"
    "surfaces (.asc, surface RAS) made from the --like volume: world = tkr + the RAS position of that\n"
    "file's voxel index (n/2, n/2, n/2) along its own axes (FreeSurfer's MRIxfmCRS2XYZtkreg).\n"
    "A .vdb output also holds each mesh's signed distance (level set) on the label grid: the exact\n"
    "distance to its triangles within 2 voxels, negative where the ray parity says inside, so that\n"
    "solve composes the faces from the surfaces themselves (docs/surface.md); --labels-only omits\n"
    "them. The other formats hold the labels only. At most 64 meshes carry level sets.",
    opts, run};
