/* The tDCS sections of `voxphantom report` from a sweep folder (sweep.json and the PNGs in fields/CASE/):
 * the |J|/J_in cut planes of the montages side by side (Figs. 5.4-5.9 of the study), Fig. 5.10 as
 * grouped bar charts of Jz_avg and Jxy_avg per region, and Table 5.3 (V0, S x 10^3 per tissue)
 * with the study's numbers beside ours. Every number cell carries data-case / data-key / data-value
 * (full precision), so a reader (the report test) can compare the page with sweep.json. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "vp_report.h"

/* The study's Table 5.3 (dry skin, 1 mm VHP-Female model): V0 in V and S of the skin x 10^3. */
static const struct {
    const char *cathode;
    double V0, S_skin;
} STUDY[] = {{"Fp2", 19.33, 813}, {"shoulder_right", 21.99, 802}, {"shoulder_left", 21.84, 801}};

static const char *const CASE_COLORS[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22"};
#define N_COLORS ((int)(sizeof CASE_COLORS / sizeof CASE_COLORS[0]))

static const char *const PLANES[][2] = {{"J_sagittal_anode.png", "sagittal plane through the anode"},
                                        {"J_coronal_anode.png", "coronal plane through the anode"},
                                        {"J_axial_brain.png", "mid-axial plane of the brain"},
                                        {"J_oblique_anode_cathode.png", "vertical plane through anode and cathode"}};

static cJSON *read_json(const char *path, vp_status *st)
{
    *st = VP_ERR_IO;
    FILE *f = fopen(path, "rb");
    if (!f) return vp_error_set(VP_ERR_IO, "%s: cannot open", path), NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = n >= 0 ? malloc((size_t)n + 1) : NULL;
    size_t r = s ? fread(s, 1, (size_t)n, f) : 0;
    fclose(f);
    if (!s || r != (size_t)n) {
        free(s);
        return vp_error_set(VP_ERR_IO, "%s: cannot read", path), NULL;
    }
    s[n] = 0;
    cJSON *j = cJSON_Parse(s);
    free(s);
    if (!j) *st = vp_error_set(VP_ERR_FORMAT, "%s: not valid JSON", path);
    else *st = VP_OK;
    return j;
}

cJSON *vp_report_json_read(const char *path, vp_status *st) { return read_json(path, st); }

static double num(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

static const char *str(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsString(v) ? v->valuestring : "";
}

static const cJSON *find_named(const cJSON *arr, const char *name)
{
    const cJSON *e;
    cJSON_ArrayForEach(e, arr) if (strcmp(str(e, "name"), name) == 0) return e;
    return NULL;
}

/* a number cell the test can read back: shown rounded, data-value exact */
static void num_cell(vp_html *h, const char *case_name, const char *key, double v, double shown_factor, const char *fmt)
{
    vp_html_printf(h, "<td class=\"num\" data-case=\"");
    vp_html_text(h, case_name);
    vp_html_printf(h, "\" data-key=\"");
    vp_html_text(h, key);
    if (!isfinite(v)) {
        vp_html_printf(h, "\" data-value=\"\">&ndash;</td>");
        return;
    }
    vp_html_printf(h, "\" data-value=\"%.17g\" data-factor=\"%g\">", v, shown_factor);
    vp_html_printf(h, fmt, v * shown_factor);
    vp_html_printf(h, "</td>");
}

static const char *cathode_of(const cJSON *c)
{
    const cJSON *e;
    cJSON_ArrayForEach(e, cJSON_GetObjectItemCaseSensitive(c, "electrodes")) if (num(e, "current_A") < 0) return str(e, "position");
    return "";
}

static int is_file(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0 && S_ISREG(st.st_mode);
}

static vp_status figures(vp_html *h, const cJSON *cases, const char *dir)
{
    /* the cases with field figures, in sweep order */
    const cJSON *c, *with[16];
    int n = 0;
    char path[4096], safe[256];
    cJSON_ArrayForEach(c, cases)
    {
        snprintf(safe, sizeof safe, "%s", str(c, "case"));
        for (char *p = safe; *p; p++)
            if (*p == '/') memmove(p + 1, p, strlen(p) + 1), p[0] = '_', p[1] = '_', p++;
        snprintf(path, sizeof path, "%s/fields/%s/%s", dir, safe, PLANES[0][0]);
        if (n < 16 && is_file(path)) with[n++] = c;
    }
    vp_html_printf(h, "<h2 id=\"fields\">Current density |J|/J<sub>in</sub> (Figs. 5.4&ndash;5.9)</h2>\n");
    if (!n) {
        vp_html_printf(h, "<p class=\"note\">No case of this sweep wrote field figures (the spec's \"fields\").</p>\n");
        return VP_OK;
    }
    vp_html_printf(h, "<p>|J| divided by the injected current density J<sub>in</sub> = I / pad area, on one logarithmic "
                      "colour scale for every picture (10<sup>-3</sup> to 10<sup>1</sup>, fd_solver/figure.c), with tissue "
                      "outlines; white: air, grey: non-conducting.</p>\n");
    for (size_t p = 0; p < sizeof PLANES / sizeof PLANES[0]; p++) {
        vp_html_printf(h, "<h3>%s</h3>\n<div class=\"row\">\n", PLANES[p][1]);
        for (int i = 0; i < n; i++) {
            const char *name = str(with[i], "case");
            snprintf(safe, sizeof safe, "%s", name);
            for (char *q = safe; *q; q++)
                if (*q == '/') memmove(q + 1, q, strlen(q) + 1), q[0] = '_', q[1] = '_', q++;
            snprintf(path, sizeof path, "%s/fields/%s/%s", dir, safe, PLANES[p][0]);
            vp_html_printf(h, "<figure>");
            char alt[512];
            snprintf(alt, sizeof alt, "%s, %s", name, PLANES[p][1]);
            if (is_file(path)) {
                vp_status st = vp_html_img_png(h, path, alt, "width:100%");
                if (st) return st;
            } else
                vp_html_printf(h, "<p class=\"note\">missing</p>");
            vp_html_printf(h, "<figcaption>");
            vp_html_text(h, name);
            vp_html_printf(h, "</figcaption></figure>\n");
        }
        vp_html_printf(h, "</div>\n");
    }
    return VP_OK;
}

/* Fig. 5.10: one chart per quantity and skin variant, bars = montages, groups = regions + WM + GM */
static void charts(vp_html *h, const cJSON *cases)
{
    vp_html_printf(h, "<h2 id=\"fig510\">Mean current density per brain region (Fig. 5.10)</h2>\n"
                      "<p>Jz_avg: mean |J<sub>z</sub>| (radial-like, superior-inferior component), Jxy_avg: mean in-plane "
                      "|J<sub>xy</sub>|, in A/m<sup>2</sup>, per cortex region, white and grey matter.</p>\n");
    /* the skin (second axis) variants, in order of first appearance */
    const char *variants[8];
    int nv = 0;
    const cJSON *c;
    cJSON_ArrayForEach(c, cases)
    {
        const cJSON *ax = cJSON_GetObjectItemCaseSensitive(c, "axes"), *a;
        const char *var = "";
        cJSON_ArrayForEach(a, ax) if (strcmp(a->string, "montage") != 0 && cJSON_IsString(a)) var = a->valuestring;
        int seen = 0;
        for (int i = 0; i < nv; i++) seen |= strcmp(variants[i], var) == 0;
        if (!seen && nv < 8) variants[nv++] = var;
    }
    static const char *const keys[2][2] = {{"Jz_avg_A_per_m2", "Jz_avg"}, {"Jxy_avg_A_per_m2", "Jxy_avg"}};
    for (int q = 0; q < 2; q++)
        for (int v = 0; v < nv; v++) {
            const cJSON *sel[N_COLORS];
            const char *series[N_COLORS];
            int ns = 0;
            cJSON_ArrayForEach(c, cases)
            {
                if (!cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(c, "ok")) || ns >= N_COLORS) continue;
                const cJSON *ax = cJSON_GetObjectItemCaseSensitive(c, "axes"), *a;
                const char *var = "", *mont = str(c, "case");
                cJSON_ArrayForEach(a, ax)
                {
                    if (!cJSON_IsString(a)) continue;
                    if (strcmp(a->string, "montage") == 0) mont = a->valuestring;
                    else var = a->valuestring;
                }
                if (strcmp(var, variants[v]) == 0) sel[ns] = c, series[ns++] = mont;
            }
            if (!ns) continue;
            const cJSON *regs = cJSON_GetObjectItemCaseSensitive(sel[0], "regions"), *r;
            const char *groups[24];
            int ng = 0;
            cJSON_ArrayForEach(r, regs) if (ng < 22) groups[ng++] = str(r, "name");
            groups[ng++] = "white_matter", groups[ng++] = "grey_matter";
            double *vals = calloc((size_t)ng * ns, sizeof(double));
            if (!vals) return;
            for (int g = 0; g < ng; g++)
                for (int s = 0; s < ns; s++) {
                    const cJSON *e = find_named(cJSON_GetObjectItemCaseSensitive(sel[s], "regions"), groups[g]);
                    if (!e) e = find_named(cJSON_GetObjectItemCaseSensitive(sel[s], "tissues"), groups[g]);
                    vals[g * ns + s] = e ? num(e, keys[q][0]) : NAN;
                }
            char title[160], ylab[64];
            snprintf(title, sizeof title, "%s, %s skin", keys[q][1], variants[v]);
            snprintf(ylab, sizeof ylab, "%s (A/m^2)", keys[q][1]);
            vp_bar_chart bc = {title, ylab, ng, ns, groups, series, CASE_COLORS, vals, 760, 320};
            vp_html_bar_chart(h, &bc);
            free(vals);
        }
}

static void table_regions(vp_html *h, const cJSON *cases)
{
    vp_html_printf(h, "<details><summary>The numbers of Fig. 5.10 (A/m<sup>2</sup>)</summary>\n"
                      "<table id=\"regions\"><tr><th>case</th><th>region</th><th>Jz_avg</th><th>Jxy_avg</th><th>mean |E| (V/m)</th></tr>\n");
    const cJSON *c, *r;
    cJSON_ArrayForEach(c, cases)
    {
        if (!cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(c, "ok"))) continue;
        const char *name = str(c, "case");
        cJSON_ArrayForEach(r, cJSON_GetObjectItemCaseSensitive(c, "regions"))
        {
            char key[160];
            vp_html_printf(h, "<tr><td>");
            vp_html_text(h, name);
            vp_html_printf(h, "</td><td>");
            vp_html_text(h, str(r, "name"));
            vp_html_printf(h, "</td>");
            snprintf(key, sizeof key, "regions.%s.Jz_avg_A_per_m2", str(r, "name"));
            num_cell(h, name, key, num(r, "Jz_avg_A_per_m2"), 1, "%.4g");
            snprintf(key, sizeof key, "regions.%s.Jxy_avg_A_per_m2", str(r, "name"));
            num_cell(h, name, key, num(r, "Jxy_avg_A_per_m2"), 1, "%.4g");
            snprintf(key, sizeof key, "regions.%s.E_mean_V_per_m", str(r, "name"));
            num_cell(h, name, key, num(r, "E_mean_V_per_m"), 1, "%.4g");
            vp_html_printf(h, "</tr>\n");
        }
    }
    vp_html_printf(h, "</table></details>\n");
}

/* Table 5.3: V0 and S x 10^3 of the tissues that take at least 0.1 % of the power in some case */
static void table_53(vp_html *h, const cJSON *cases)
{
    const cJSON *c, *t, *first = NULL;
    cJSON_ArrayForEach(c, cases) if (!first && cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(c, "ok"))) first = c;
    vp_html_printf(h, "<h2 id=\"table53\">Voltage and voltage response (Table 5.3)</h2>\n");
    if (!first) {
        vp_html_printf(h, "<p class=\"note\">No case finished.</p>\n");
        return;
    }
    const char *shown[32];
    int n = 0;
    cJSON_ArrayForEach(t, cJSON_GetObjectItemCaseSensitive(first, "tissues"))
    {
        const char *name = str(t, "name");
        int keep = 0;
        cJSON_ArrayForEach(c, cases)
        {
            const cJSON *e = find_named(cJSON_GetObjectItemCaseSensitive(c, "tissues"), name);
            if (e && num(e, "S") >= 1e-3) keep = 1;
        }
        if (keep && n < 32) shown[n++] = name;
    }
    vp_html_printf(h, "<p>V0: the anode voltage for 2 mA (cathode at 0 V); S = P<sub>tissue</sub> / P<sub>total</sub> "
                      "(Eq. 5.2) x 10<sup>3</sup>, for the tissues with S &ge; 10<sup>-3</sup> in some case. The "
                      "study's values (dry skin, VHP-Female at 1 mm) in <span class=\"study\">italics</span>.</p>\n"
                      "<table id=\"table53\"><tr><th>case</th><th>V0 (V)</th><th class=\"study\">study V0 (V)</th>");
    for (int i = 0; i < n; i++) {
        vp_html_printf(h, "<th>S ");
        vp_html_text(h, shown[i]);
        vp_html_printf(h, "</th>");
        if (strcmp(shown[i], "skin") == 0) vp_html_printf(h, "<th class=\"study\">study S skin</th>");
    }
    vp_html_printf(h, "</tr>\n");
    cJSON_ArrayForEach(c, cases)
    {
        const char *name = str(c, "case");
        int ok = cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(c, "ok"));
        int dry = strstr(name, "dry") != NULL;
        const char *cat = cathode_of(c);
        double sV0 = NAN, sS = NAN;
        for (size_t s = 0; s < sizeof STUDY / sizeof STUDY[0]; s++)
            if (dry && strcmp(cat, STUDY[s].cathode) == 0) sV0 = STUDY[s].V0, sS = STUDY[s].S_skin;
        vp_html_printf(h, "<tr><td>");
        vp_html_text(h, name);
        vp_html_printf(h, "</td>");
        if (!ok) {
            vp_html_printf(h, "<td colspan=\"%d\" class=\"note\">failed: ", n + 3);
            vp_html_text(h, str(c, "error"));
            vp_html_printf(h, "</td></tr>\n");
            continue;
        }
        num_cell(h, name, "V0_V", num(c, "V0_V"), 1, "%.2f");
        if (isfinite(sV0)) vp_html_printf(h, "<td class=\"num study\">%.2f</td>", sV0);
        else vp_html_printf(h, "<td class=\"study\"></td>");
        for (int i = 0; i < n; i++) {
            const cJSON *e = find_named(cJSON_GetObjectItemCaseSensitive(c, "tissues"), shown[i]);
            char key[160];
            snprintf(key, sizeof key, "tissues.%s.S", shown[i]);
            num_cell(h, name, key, e ? num(e, "S") : NAN, 1e3, "%.1f");
            if (strcmp(shown[i], "skin") == 0) {
                if (isfinite(sS)) vp_html_printf(h, "<td class=\"num study\">%.0f</td>", sS);
                else vp_html_printf(h, "<td class=\"study\"></td>");
            }
        }
        vp_html_printf(h, "</tr>\n");
    }
    vp_html_printf(h, "</table>\n");
}

vp_status vp_report_sweep(vp_html *h, const char *sweep_dir, const char *href)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/sweep.json", sweep_dir);
    vp_status st;
    cJSON *j = read_json(path, &st);
    if (!j) return st;
    const cJSON *cases = cJSON_GetObjectItemCaseSensitive(j, "cases");
    if (!cJSON_IsArray(cases)) {
        cJSON_Delete(j);
        return vp_error_set(VP_ERR_FORMAT, "%s: no \"cases\" array (not a sweep.json)", path);
    }
    vp_html_printf(h, "<p>Sweep: %d cases, %d finished, %d failed (<a href=\"%s/sweep.json\">sweep.json</a>, "
                      "<a href=\"%s/sweep.csv\">sweep.csv</a>).</p>\n",
                   (int)num(j, "cases_total"), (int)num(j, "cases_ok"), (int)num(j, "cases_failed"), href, href);
    st = figures(h, cases, sweep_dir);
    if (!st) {
        table_53(h, cases);
        charts(h, cases);
        table_regions(h, cases);
    }
    cJSON_Delete(j);
    return st;
}
