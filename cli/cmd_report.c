/* `voxphantom report DIR`: one self-contained HTML page (images embedded, charts as inline SVG,
 * no scripts) from a demo folder: timings, segmentation overlay and Dice, a picture of the
 * surfaces, the tDCS sweep's figures and tables beside the study's, links to the files. */
#include <cjson/cJSON.h>
#include <dirent.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "vp_cli.h"
#include "vp_image_io.h"
#include "vp_mesh_io.h"
#include "vp_report.h"

static const vp_opt_def opts[] = {
    {"output", 'o', "HTML", "the page to write (default DIR/report.html)"},
    {"title", 0, "TEXT", "page title", "voxphantom demo report"},
    {"slice", 0, "K", "axial slice of the segmentation overlay (default: the one with the most brain)"},
    VP_OPT_END};

/* snprintf for paths; a path that does not fit becomes "" (then reads as missing) */
static void pathf(char *buf, size_t n, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void pathf(char *buf, size_t n, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int r = vsnprintf(buf, n, fmt, ap);
    va_end(ap);
    if (r < 0 || (size_t)r >= n) buf[0] = 0;
}

static int exists(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0;
}

static const char *CSS =
    "body{font-family:sans-serif;max-width:1400px;margin:1em auto;padding:0 1em;color:#222}"
    "h1{border-bottom:2px solid #444}h2{margin-top:1.6em;border-bottom:1px solid #bbb}"
    "table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:2px 8px}"
    "th{background:#f0f0f0}td.num{text-align:right;font-variant-numeric:tabular-nums}"
    ".study{font-style:italic;color:#555}.note{color:#a00}.row{display:flex;gap:8px}"
    ".row figure{flex:1;margin:0}figcaption{text-align:center;font-size:90%}img{max-width:100%}";

static void timings(vp_html *h, const char *path)
{
    FILE *f = fopen(path, "r");
    vp_html_printf(h, "<h2 id=\"timings\">Timings</h2>\n");
    if (!f) {
        vp_html_printf(h, "<p class=\"note\">No timings (%s).</p>\n", "timings.tsv");
        return;
    }
    vp_html_printf(h, "<table id=\"timings\"><tr><th>stage</th><th>wall time (s)</th><th>CPU time (s)</th><th>command</th></tr>\n");
    char line[4096];
    double total = 0, total_cpu = 0;
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\r\n")] = 0;
        /* stage, wall s, [CPU s (user + system of the stage's processes),] command */
        char *stage = strtok(line, "\t"), *sec = strtok(NULL, "\t"), *cpu = strtok(NULL, "\t"), *cmd = strtok(NULL, "");
        if (!stage || !sec) continue;
        if (cpu && !cmd && strspn(cpu, "0123456789.") != strlen(cpu)) cmd = cpu, cpu = NULL;
        double s = atof(sec), c = cpu ? atof(cpu) : NAN;
        total += s;
        if (cpu) total_cpu += c;
        vp_html_printf(h, "<tr><td>");
        vp_html_text(h, stage);
        vp_html_printf(h, "</td><td class=\"num\" data-key=\"time.%s\" data-value=\"%g\">%.1f</td><td class=\"num\">", stage, s, s);
        if (cpu) vp_html_printf(h, "%.1f", c);
        vp_html_printf(h, "</td><td><code>");
        vp_html_text(h, cmd ? cmd : "");
        vp_html_printf(h, "</code></td></tr>\n");
    }
    fclose(f);
    vp_html_printf(h, "<tr><th>total</th><th class=\"num\">%.1f</th><th class=\"num\">%.1f</th><th></th></tr></table>\n"
                      "<p>CPU time: user + system seconds of the stage's processes; on a busy machine the wall time "
                      "grows with the load, the CPU time much less.</p>\n", total, total_cpu);
}

static void dice_rows(vp_html *h, const cJSON *arr, int bold)
{
    const cJSON *e;
    cJSON_ArrayForEach(e, arr)
    {
        const cJSON *n = cJSON_GetObjectItemCaseSensitive(e, "name"), *d = cJSON_GetObjectItemCaseSensitive(e, "dice");
        const cJSON *vd = cJSON_GetObjectItemCaseSensitive(e, "volume_difference_pct");
        if (!cJSON_IsString(n) || !cJSON_IsNumber(d)) continue;
        vp_html_printf(h, "<tr><td>%s", bold ? "<b>" : "");
        vp_html_text(h, n->valuestring);
        vp_html_printf(h, "%s</td><td class=\"num\" data-key=\"dice.%s\" data-value=\"%.17g\">%.3f</td><td class=\"num\">%+.1f</td></tr>\n",
                       bold ? "</b>" : "", n->valuestring, d->valuedouble, d->valuedouble,
                       cJSON_IsNumber(vd) ? vd->valuedouble : NAN);
    }
}

static vp_status segmentation(vp_html *h, const char *dir, const char *out_dir, int slice)
{
    char photo[4096], seg[4096], truth[4096], png[4096], dice[4096];
    pathf(photo, sizeof photo, "%s/cryo/slice_%%04d.png", dir);
    pathf(seg, sizeof seg, "%s/segmented.vdb", dir);
    pathf(truth, sizeof truth, "%s/cryo/truth.vdb", dir);
    pathf(png, sizeof png, "%s/report_overlay.png", out_dir);
    pathf(dice, sizeof dice, "%s/dice.json", dir);
    vp_html_printf(h, "<h2 id=\"segmentation\">Segmentation of the synthetic cryosections</h2>\n");
    if (!exists(seg) || !exists(truth)) {
        vp_html_printf(h, "<p class=\"note\">No segmentation in this folder (segmented.vdb, cryo/truth.vdb).</p>\n");
        return VP_OK;
    }
    int k = slice;
    vp_status st = vp_report_overlay(photo, seg, truth, slice, png, &k);
    if (st) return st;
    vp_html_printf(h, "<p>Axial slice %d: the photograph (<code>cryosim</code>), the segmentation's tissue colours over it, "
                      "and in red the voxels where it differs from the truth (anterior up).</p>\n", k);
    if ((st = vp_html_img_png(h, png, "segmentation overlay", "width:100%;image-rendering:pixelated"))) return st;
    vp_status js;
    cJSON *j = vp_report_json_read(dice, &js);
    if (!j) return js;
    vp_html_printf(h, "<table id=\"dice\"><tr><th>tissue</th><th>Dice</th><th>volume difference (%%)</th></tr>\n");
    dice_rows(h, cJSON_GetObjectItemCaseSensitive(j, "tissues"), 0);
    dice_rows(h, cJSON_GetObjectItemCaseSensitive(j, "groups"), 1);
    vp_html_printf(h, "</table>\n");
    cJSON_Delete(j);
    return VP_OK;
}

/* colours and opacities of the surface picture: the skin and skull see-through */
static void surface_style(const char *name, uint8_t rgb[3], double *alpha)
{
    static const struct {
        const char *name;
        uint8_t rgb[3];
        double alpha;
    } S[] = {{"skin", {235, 190, 160}, 0.18}, {"skull", {240, 235, 215}, 0.22}, {"csf", {120, 170, 255}, 0.15},
             {"grey_matter", {200, 120, 120}, 1}, {"white_matter", {245, 245, 245}, 1}};
    for (size_t i = 0; i < sizeof S / sizeof S[0]; i++)
        if (strcmp(S[i].name, name) == 0) {
            memcpy(rgb, S[i].rgb, 3), *alpha = S[i].alpha;
            return;
        }
    rgb[0] = 150, rgb[1] = 150, rgb[2] = 200, *alpha = 1;
}

static int cmp_str(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

static vp_status surfaces(vp_html *h, const char *dir, const char *out_dir)
{
    char sdir[4096], png[4096];
    pathf(sdir, sizeof sdir, "%s/surfaces", dir);
    pathf(png, sizeof png, "%s/report_surfaces.png", out_dir);
    vp_html_printf(h, "<h2 id=\"surfaces\">Closed tissue surfaces</h2>\n");
    DIR *d = opendir(sdir);
    if (!d) {
        vp_html_printf(h, "<p class=\"note\">No surfaces/ folder.</p>\n");
        return VP_OK;
    }
    char *names[64];
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)) && n < 64) {
        size_t l = strlen(e->d_name);
        if (l > 4 && strcmp(e->d_name + l - 4, ".stl") == 0) names[n++] = strdup(e->d_name);
    }
    closedir(d);
    qsort(names, (size_t)n, sizeof names[0], cmp_str);
    vp_mesh m[64];
    uint8_t rgb[64 * 3];
    double alpha[64];
    vp_status st = VP_OK;
    int nm = 0;
    for (int i = 0; i < n && !st; i++) {
        char p[4096];
        pathf(p, sizeof p, "%s/%s", sdir, names[i]);
        if (!(st = vp_mesh_read(p, &m[nm]))) {
            names[i][strlen(names[i]) - 4] = 0;
            surface_style(names[i], rgb + 3 * nm, alpha + nm);
            nm++;
        }
    }
    if (!st && nm) {
        /* two views side by side: from the front-left and from the left */
        int w = 560, hh = 560;
        uint8_t *img = malloc((size_t)2 * w * hh * 3), *view = malloc((size_t)w * hh * 3);
        if (!img || !view) st = vp_error_set(VP_ERR_MEM, "surfaces: out of memory");
        for (int v = 0; v < 2 && !st; v++) {
            st = vp_mesh_render(m, nm, rgb, alpha, v ? -90 : -35, 15, w, hh, view);
            for (int y = 0; y < hh && !st; y++) memcpy(img + 3 * ((size_t)y * 2 * w + (size_t)v * w), view + 3 * (size_t)y * w, 3 * (size_t)w);
        }
        if (!st) st = vp_image_write_rgb8(png, 2 * w, hh, img);
        free(img), free(view);
        if (!st) {
            vp_html_printf(h, "<p>Rendered by voxphantom's own z-buffer rasteriser (io/report_render.c), orthographic, "
                              "from the front-left and from the left (the C3 side); skin, skull and CSF translucent.</p>\n");
            st = vp_html_img_png(h, png, "tissue surfaces", NULL);
        }
        vp_html_printf(h, "<table id=\"surfaces\"><tr><th>surface</th><th>nodes #P</th><th>triangles #t</th><th>files</th></tr>\n");
        for (int i = 0; i < nm; i++) {
            vp_html_printf(h, "<tr><td>");
            vp_html_text(h, names[i]);
            vp_html_printf(h, "</td><td class=\"num\">%d</td><td class=\"num\">%d</td><td><a href=\"surfaces/%s.stl\">STL</a>",
                           m[i].np, m[i].nt, names[i]);
            char nas[4096];
            pathf(nas, sizeof nas, "%s/%s.nas", sdir, names[i]);
            if (exists(nas)) vp_html_printf(h, " <a href=\"surfaces/%s.nas\">NASTRAN</a>", names[i]);
            vp_html_printf(h, "</td></tr>\n");
        }
        vp_html_printf(h, "</table>\n");
    }
    for (int i = 0; i < nm; i++) vp_mesh_free(&m[i]);
    for (int i = 0; i < n; i++) free(names[i]);
    return st;
}

/* links to the top-level files and folders of DIR, folders with their file count */
static void files(vp_html *h, const char *dir)
{
    vp_html_printf(h, "<h2 id=\"files\">Files</h2>\n<ul>\n");
    DIR *d = opendir(dir);
    if (!d) return;
    char *names[256];
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)) && n < 256)
        if (e->d_name[0] != '.' && !strstr(e->d_name, ".tmp.")) names[n++] = strdup(e->d_name);
    closedir(d);
    qsort(names, (size_t)n, sizeof names[0], cmp_str);
    for (int i = 0; i < n; i++) {
        char p[4096];
        pathf(p, sizeof p, "%s/%s", dir, names[i]);
        struct stat st;
        if (stat(p, &st) != 0) continue;
        vp_html_printf(h, "<li><a href=\"%s%s\">", names[i], S_ISDIR(st.st_mode) ? "/" : "");
        vp_html_text(h, names[i]);
        if (S_ISDIR(st.st_mode)) {
            int c = 0;
            DIR *s = opendir(p);
            while (s && (e = readdir(s))) c += e->d_name[0] != '.';
            if (s) closedir(s);
            vp_html_printf(h, "/</a> (%d entries)</li>\n", c);
        } else
            vp_html_printf(h, "</a> (%.1f kB)</li>\n", st.st_size / 1e3);
        free(names[i]);
    }
    vp_html_printf(h, "</ul>\n");
}

static int run(const vp_cmd *cmd, vp_opts *o)
{
    if (o->n_pos != 1) return vp_cli_usage_error(cmd, "expected one demo folder");
    const char *dir = o->pos[0];
    char out[4096], sweep[4096], tpath[4096];
    const char *out_opt = vp_opts_get(o, "output");
    pathf(out, sizeof out, "%s", out_opt ? out_opt : "");
    if (!out_opt) pathf(out, sizeof out, "%s/report.html", dir);
    int slice = -1;
    if (vp_opts_int(o, "slice", &slice)) return vp_cli_usage_error(cmd, "%s", vp_error_message());
    pathf(sweep, sizeof sweep, "%s/sweep/sweep.json", dir);
    if (!exists(sweep)) {
        vp_error_set(VP_ERR_IO, "%s: no sweep results (run the demo, or `voxphantom sweep ... -o %s/sweep`)", sweep, dir);
        return vp_cli_fail(cmd);
    }
    /* the page's own pictures go beside the page, so its links and the files stay together */
    char out_dir[4096];
    pathf(out_dir, sizeof out_dir, "%s", out);
    char *slash = strrchr(out_dir, '/');
    if (slash) *slash = 0;
    else pathf(out_dir, sizeof out_dir, ".");
    const char *title = vp_opts_value(o, "title");
    vp_html h;
    vp_html_init(&h);
    vp_html_printf(&h, "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>");
    vp_html_text(&h, title);
    vp_html_printf(&h, "</title><style>%s</style></head><body>\n<h1>", CSS);
    vp_html_text(&h, title);
    vp_html_printf(&h, "</h1>\n<p>The whole pipeline on the built-in head phantom: synthetic cryosections, segmentation, "
                       "closed surfaces, a voxel phantom and the study's six tDCS cases (three montages x dry/wet skin, "
                       "2 mA, 5 x 5 cm saline pads; dissertation chapter 5). Sections: <a href=\"#timings\">timings</a>, "
                       "<a href=\"#segmentation\">segmentation</a>, <a href=\"#surfaces\">surfaces</a>, "
                       "<a href=\"#fields\">|J| figures</a>, <a href=\"#table53\">Table 5.3</a>, "
                       "<a href=\"#fig510\">Fig. 5.10</a>, <a href=\"#files\">files</a>.</p>\n");
    pathf(tpath, sizeof tpath, "%s/timings.tsv", dir);
    timings(&h, tpath);
    vp_status st = segmentation(&h, dir, out_dir, slice);
    if (!st) st = surfaces(&h, dir, out_dir);
    pathf(sweep, sizeof sweep, "%s/sweep", dir);
    if (!st) {
        vp_html_printf(&h, "<h2>tDCS: the study's montages</h2>\n");
        st = vp_report_sweep(&h, sweep, "sweep");
    }
    if (!st) {
        files(&h, dir);
        vp_html_printf(&h, "</body></html>\n");
        st = vp_html_write(&h, out);
    }
    vp_html_free(&h);
    if (st) return vp_cli_fail(cmd);
    printf("report: %s\n", out);
    return 0;
}

const vp_cmd vp_cmd_report = {
    "report", "report DIR [-o report.html]",
    "one self-contained HTML page from a demo folder (figures, tables, timings, links)",
    "DIR holds sweep/ (voxphantom sweep: sweep.json, fields/CASE/J_*.png), and optionally cryo/ (cryosim:\n"
    "slice_NNNN.png, truth.vdb), segmented.vdb, dice.json (segment-eval --json), surfaces/*.stl|.nas and\n"
    "timings.tsv (stage<TAB>wall s<TAB>[CPU s<TAB>]command). Images are embedded as base64 PNG, charts are inline SVG;\n"
    "the page needs no network and no scripts. Beside the page: report_overlay.png, report_surfaces.png.\n"
    "Written through a temporary file and a rename.",
    opts, run};
