/* `voxphantom cryosim`: renders a label volume as VHP-like colour cryosection photographs
 * (slice_NNNN.png) with their ground truth (truth_NNNN.png, 16-bit tissue ids; truth.vdb; the
 * tissue table tissues.tsv), for testing and demonstrating the segmentation. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_cli.h"
#include "vp_cryosim.h"
#include "vp_image_io.h"
#include "vp_labels_io.h"
#include "vp_log.h"
#include "vp_outdir.h"

static const vp_opt_def opts[] = {
    {"output", 'o', "DIR", "output folder (created; must not exist or be empty)", NULL, VP_OPT_REQUIRED},
    {"noise", 0, "S", "per-pixel noise standard deviation, 8-bit units", "6"},
    {"jitter", 0, "PX", "slice-to-slice shift, up to PX whole pixels in x and y", "0"},
    {"drift", 0, "PX", "plus a slow drift over the volume's slices: D in x, D/2 (a half sine) in y", "0"},
    {"texture", 0, "A", "relative tissue texture amplitude", "0.04"},
    {"texture-cell", 0, "PX", "size of the texture's cells in pixels", "5"},
    {"palette", 0, "TSV", "photograph colours: the r g b columns of this tissue table, by id (default: VHP-like)"},
    {"gel", 0, "R,G,B", "colour of the gelatin around the body", "40,130,192"},
    {"gradient", 0, "G", "relative illumination change across the frame", "0.06"},
    {"seed", 0, "N", "random seed", "1"},
    {"slices", 0, "A:B", "render only z slices A..B (inclusive, 0-based; default all)"},
    VP_OPT_END};

static int run(const vp_cmd *cmd, vp_opts *o)
{
    const char *out = vp_opts_get(o, "output");
    if (o->n_pos != 1) return vp_cli_usage_error(cmd, "expects one label volume");
    vp_cryosim_opts so;
    vp_cryosim_defaults(&so);
    int seed = 1;
    if (vp_opts_double(o, "noise", &so.noise) || vp_opts_double(o, "jitter", &so.jitter_px) ||
        vp_opts_double(o, "drift", &so.drift_px) ||
        vp_opts_double(o, "texture", &so.texture) || vp_opts_double(o, "gradient", &so.gradient) ||
        vp_opts_int(o, "seed", &seed))
        return vp_cli_fail(cmd);
    if (vp_opts_double(o, "texture-cell", &so.texture_cell_px)) return vp_cli_fail(cmd);
    if (so.noise < 0 || so.jitter_px < 0 || so.drift_px < 0 || so.texture < 0 || so.texture > 0.5)
        return vp_cli_usage_error(cmd, "--noise, --jitter and --drift must be >= 0, --texture in 0..0.5");
    if (!(so.texture_cell_px >= 1 && so.texture_cell_px <= 1000))
        return vp_cli_usage_error(cmd, "--texture-cell must be in 1..1000 pixels");
    if (vp_opts_has(o, "gel")) {
        double gel[3];
        int nd = 0;
        if (vp_opts_doubles(o, "gel", gel, 3, &nd)) return vp_cli_fail(cmd);
        for (int c = 0; c < 3; c++)
            if (nd != 3 || !(gel[c] >= 0 && gel[c] <= 255) || gel[c] != (int)gel[c])
                return vp_cli_usage_error(cmd, "--gel: needs R,G,B, three integers in 0..255");
        for (int c = 0; c < 3; c++) so.gel[c] = (uint8_t)gel[c];
    }
    so.seed = (uint64_t)seed;
    const char *sl = vp_opts_get(o, "slices");
    vp_tissue_table palette;
    vp_tissue_table_init(&palette);
    const char *pal = vp_opts_get(o, "palette");
    if (pal && vp_tissue_table_read_tsv(pal, &palette)) return vp_cli_fail(cmd);
    if (pal) so.palette = &palette;
    vp_labels v;
    if (vp_labels_read(o->pos[0], NULL, &v)) {
        vp_tissue_table_free(&palette);
        return vp_cli_fail(cmd);
    }
    const int nz = v.grid.nz;
    int k0 = 0, k1 = nz - 1;
    if (sl) {
        char end;
        const char *why = NULL;
        if (sscanf(sl, "%d:%d%c", &k0, &k1, &end) != 2) why = "is not A:B (two whole numbers)";
        else if (k1 < k0) why = "ends before it starts (A must not exceed B)";
        else if (k0 < 0 || k1 >= nz) why = "is outside the volume's slices";
        if (why) {
            vp_labels_free(&v), vp_tissue_table_free(&palette);
            return vp_cli_usage_error(cmd, "--slices %s %s: z slices of %s are 0..%d", sl, why, o->pos[0], nz - 1);
        }
    }
    vp_outdir od; /* all files or none: written into od.tmp, put in place at the end */
    if (vp_outdir_begin(&od, out, VP_OUTDIR_NEW, NULL)) {
        vp_labels_free(&v), vp_tissue_table_free(&palette);
        return vp_cli_fail(cmd);
    }
    const char *tmp = od.tmp;
    const int n = k1 - k0 + 1, nx = v.grid.nx, ny = v.grid.ny;
    vp_labels truth;
    vp_labels_init(&truth);
    vp_grid tg = v.grid;
    tg.nz = n;
    tg.origin_mm[2] += k0 * v.grid.spacing_mm[2];
    vp_status st = vp_labels_alloc(&truth, &tg, 0);
    if (!st) st = vp_tissue_table_copy(&truth.tissues, &v.tissues);
    vp_status bad = st;
    char msg[1024] = "";
    vp_progress prog = vp_progress_start("cryosim", (size_t)n);
    int done = 0;
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < n; i++) {
        if (bad) continue;
        uint8_t *rgb = malloc((size_t)nx * ny * 3);
        uint16_t *t = malloc((size_t)nx * ny * sizeof *t);
        char p[4300];
        vp_status r = rgb && t ? vp_cryosim_slice(&v, k0 + i, &so, rgb, t) : vp_error_set(VP_ERR_MEM, "out of memory");
        if (!r) snprintf(p, sizeof p, "%s/slice_%04d.png", tmp, i), r = vp_image_write_rgb8(p, nx, ny, rgb);
        if (!r) snprintf(p, sizeof p, "%s/truth_%04d.png", tmp, i), r = vp_image_write_grey16(p, nx, ny, t);
        /* the volume truth is the anatomy itself, before the jitter of the photographs */
        if (!r) memcpy(truth.labels + (size_t)nx * ny * i, v.labels + (size_t)nx * ny * (k0 + i), (size_t)nx * ny * sizeof *t);
        free(rgb), free(t);
#pragma omp critical(vp_cryosim)
        {
            if (r && !bad) bad = r, snprintf(msg, sizeof msg, "%s", vp_error_message());
            vp_progress_step(&prog, (size_t)++done);
        }
    }
    vp_progress_end(&prog);
    st = bad ? vp_error_set(bad, "%s", msg) : VP_OK;
    char p[4300];
    if (!st) {
        char prov[512];
        snprintf(prov, sizeof prov,
                 "voxphantom cryosim ground truth: slices %d..%d of %s, noise %g, jitter %g px, drift %g px, seed %d", k0,
                 k1, o->pos[0], so.noise, so.jitter_px, so.drift_px, seed);
        st = vp_labels_set_provenance(&truth, prov);
    }
    if (!st) snprintf(p, sizeof p, "%s/truth.vdb", tmp), st = vp_labels_write(p, &truth);
    if (!st) snprintf(p, sizeof p, "%s/tissues.tsv", tmp), st = vp_tissue_table_write_tsv(p, &v.tissues);
    if (!st) {
        snprintf(p, sizeof p, "%s/shifts.csv", tmp);
        FILE *f = fopen(p, "w");
        if (!f) st = vp_error_set(VP_ERR_IO, "%s: cannot write: %s", p, strerror(errno));
        else {
            fprintf(f, "slice,dx_px,dy_px\n");
            for (int i = 0; i < n; i++) {
                int dx, dy;
                vp_cryosim_jitter(&so, k0 + i, nz, &dx, &dy);
                fprintf(f, "%d,%d,%d\n", i, dx, dy);
            }
            if (fclose(f) != 0) st = vp_error_set(VP_ERR_IO, "%s: write failed", p);
        }
    }
    if (!st) st = vp_outdir_commit(&od);
    if (st) vp_outdir_abort(&od);
    else vp_log_info("cryosim: %d slices of %d x %d written to %s", n, nx, ny, out);
    vp_labels_free(&truth);
    vp_labels_free(&v), vp_tissue_table_free(&palette);
    return st ? vp_cli_fail(cmd) : 0;
}

const vp_cmd vp_cmd_cryosim = {
    "cryosim", "cryosim LABELS -o DIR [--noise S --jitter PX --seed N]",
    "render a label volume as synthetic VHP-like cryosection photographs",
    "Writes DIR/slice_NNNN.png (8-bit RGB, one per z slice, row j = y index j), DIR/truth_NNNN.png\n"
    "(16-bit tissue ids of what each photograph shows, after jitter), DIR/truth.vdb (the anatomy:\n"
    "the label slices before jitter), DIR/shifts.csv (each photograph's jitter, dx/dy px) and\n"
    "DIR/tissues.tsv. Blue gelatin surrounds the body; each tissue has a VHP-like\n"
    "colour, texture, noise and a smooth illumination gradient.",
    opts, run};
