/* Regions: tissue classes by name, the default grey/white/brain regions, region tables in the
 * common formats, and a user's region map resampled onto a label volume by nearest neighbour. */
#include "vp_regions.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_labels_io.h"
#include "vp_log.h"

/* ---- tissue classes ---- */

/* Lower case with every run of spaces, '-', '_', '/' and '.' removed: "Gray-Matter" -> "graymatter". */
static void squash(const char *s, char *out, size_t n)
{
    size_t k = 0;
    for (; *s && k + 1 < n; s++)
        if (isalnum((unsigned char)*s)) out[k++] = (char)tolower((unsigned char)*s);
    out[k] = '\0';
}

vp_tissue_class vp_tissue_class_of(const char *name)
{
    static const struct {
        const char *name;
        vp_tissue_class c;
    } k[] = {
        {"greymatter", VP_CLASS_GM},       {"graymatter", VP_CLASS_GM},     {"gm", VP_CLASS_GM},
        {"grey", VP_CLASS_GM},             {"gray", VP_CLASS_GM},           {"cortex", VP_CLASS_GM},
        {"cerebralcortex", VP_CLASS_GM},   {"corticalgreymatter", VP_CLASS_GM}, {"corticalgraymatter", VP_CLASS_GM},
        {"whitematter", VP_CLASS_WM},      {"wm", VP_CLASS_WM},             {"white", VP_CLASS_WM},
        {"cerebralwhitematter", VP_CLASS_WM},
        {"csf", VP_CLASS_CSF},             {"cerebrospinalfluid", VP_CLASS_CSF}, {"ventricles", VP_CLASS_CSF},
        {"ventricle", VP_CLASS_CSF},       {"lateralventricles", VP_CLASS_CSF},
        {"brain", VP_CLASS_BRAIN_OTHER},   {"cerebellum", VP_CLASS_BRAIN_OTHER}, {"brainstem", VP_CLASS_BRAIN_OTHER},
        {"gliamatter", VP_CLASS_BRAIN_OTHER}, {"glialmatter", VP_CLASS_BRAIN_OTHER},
        {"deepgreymatter", VP_CLASS_BRAIN_OTHER}, {"deepgraymatter", VP_CLASS_BRAIN_OTHER},
        {"thalamus", VP_CLASS_BRAIN_OTHER}, {"hippocampus", VP_CLASS_BRAIN_OTHER},
        {"cerebellumgreymatter", VP_CLASS_BRAIN_OTHER}, {"cerebellumwhitematter", VP_CLASS_BRAIN_OTHER},
    };
    char s[VP_NAME_MAX];
    squash(name, s, sizeof s);
    for (size_t i = 0; i < sizeof k / sizeof k[0]; i++)
        if (strcmp(s, k[i].name) == 0) return k[i].c;
    return VP_CLASS_OTHER;
}

const vp_tissue *vp_tissue_find_class(const vp_tissue_table *t, vp_tissue_class c)
{
    for (int i = 0; i < t->n; i++)
        if (vp_tissue_class_of(t->rows[i].name) == c) return &t->rows[i];
    return NULL;
}

const char *const vp_default_region_names[VP_DEFAULT_REGIONS] = {"grey_matter", "white_matter", "brain"};

int vp_default_region_has(int r, const char *name)
{
    vp_tissue_class c = vp_tissue_class_of(name);
    switch (r) {
    case 0: return c == VP_CLASS_GM;
    case 1: return c == VP_CLASS_WM;
    case 2: return c == VP_CLASS_GM || c == VP_CLASS_WM || c == VP_CLASS_BRAIN_OTHER;
    default: return 0;
    }
}

/* ---- region tables ---- */

static char *trim(char *s)
{
    while (isspace((unsigned char)*s)) s++;
    size_t n = strlen(s);
    while (n && isspace((unsigned char)s[n - 1])) s[--n] = '\0';
    return s;
}

static int parse_id(const char *s, long *id)
{
    char *end;
    errno = 0;
    *id = strtol(s, &end, 10);
    return *s && !*end && !errno && *id >= 0 && *id <= 65535;
}

/* Splits a row into fields: tabs, else commas, else whitespace (a "quoted label" is one field). */
static int split(char *s, char **f, int max)
{
    const char *sep = strchr(s, '\t') ? "\t" : strchr(s, ',') ? "," : NULL;
    int n = 0;
    if (sep) {
        for (char *p = s; n < max;) {
            char *c = p + strcspn(p, sep);
            int last = *c == '\0';
            *c = '\0';
            f[n++] = trim(p);
            if (last) break;
            p = c + 1;
        }
        return n;
    }
    for (char *p = s; *p && n < max;) {
        while (isspace((unsigned char)*p)) p++;
        if (!*p) break;
        if (*p == '"') {
            char *q = strchr(p + 1, '"');
            if (!q) return -1;
            *q = '\0';
            f[n++] = p + 1;
            p = q + 1;
        } else {
            f[n++] = p;
            while (*p && !isspace((unsigned char)*p)) p++;
            if (*p) *p++ = '\0';
        }
    }
    return n;
}

vp_status vp_region_table_read(const char *path, vp_tissue_table *t)
{
    vp_tissue_table_init(t);
    FILE *fp = fopen(path, "r");
    if (!fp) return vp_error_set(VP_ERR_IO, "%s: cannot open region table: %s", path, strerror(errno));
    char line[4096];
    int lineno = 0, rows = 0;
    vp_status st = VP_OK;
    while (!st && fgets(line, sizeof line, fp)) {
        lineno++;
        char *s = trim(line);
        if (!*s || *s == '#') continue;
        char *f[16];
        int n = split(s, f, 16);
        long id;
        rows++;
        if (n < 2 || !parse_id(f[0], &id)) {
            if (rows == 1) continue; /* a header row */
            st = vp_error_set(VP_ERR_FORMAT, "%s:%d: expected a region id (0..65535) and a name", path, lineno);
            break;
        }
        if (id == 0) continue; /* 0 is "no region" */
        vp_tissue row;
        memset(&row, 0, sizeof row);
        row.id = (uint16_t)id;
        row.sigma = NAN;
        /* ITK-SNAP: IDX R G B A VIS MSH "LABEL"; others: id name [r g b ...] */
        long num;
        int itk = n == 8 && parse_id(f[1], &num);
        const char *name = itk ? f[7] : f[1];
        if (!name[0] || strlen(name) >= VP_NAME_MAX) {
            st = vp_error_set(VP_ERR_FORMAT, "%s:%d: region name empty or longer than %d characters", path, lineno,
                              VP_NAME_MAX - 1);
            break;
        }
        snprintf(row.name, sizeof row.name, "%s", name);
        for (int c = 0; c < 3; c++) {
            long v;
            int col = itk ? 1 + c : 2 + c;
            if (col < n && parse_id(f[col], &v) && v <= 255) row.rgb[c] = (uint8_t)v;
        }
        if ((st = vp_tissue_table_add(t, &row))) {
            char why[512];
            snprintf(why, sizeof why, "%s", vp_error_message());
            st = vp_error_set(VP_ERR_FORMAT, "%s:%d: %s", path, lineno, why);
        }
    }
    if (!st && ferror(fp)) st = vp_error_set(VP_ERR_IO, "%s: read error", path);
    fclose(fp);
    if (!st && t->n == 0) st = vp_error_set(VP_ERR_FORMAT, "%s: no regions in the table", path);
    if (st) vp_tissue_table_free(t);
    return st;
}

/* ---- region maps ---- */

/* The rotation left after snapping the voxel axes of affine m to the nearest RAS axes: columns of
 * the direction cosines, reordered and signed onto x, y, z. */
static void residual_rotation(const double m[3][4], double q[3][3])
{
    for (int a = 0; a < 3; a++) {
        double len = sqrt(m[0][a] * m[0][a] + m[1][a] * m[1][a] + m[2][a] * m[2][a]);
        int w = 0;
        for (int r = 1; r < 3; r++)
            if (fabs(m[r][a]) > fabs(m[w][a])) w = r;
        double sg = m[w][a] < 0 ? -1 : 1;
        for (int r = 0; r < 3; r++) q[r][w] = sg * m[r][a] / len;
    }
}

/* Angle (degrees) between the residual rotations of two files. */
static double rotation_between(const double a[3][4], const double b[3][4])
{
    double qa[3][3], qb[3][3], tr = 0;
    residual_rotation(a, qa);
    residual_rotation(b, qb);
    for (int i = 0; i < 3; i++)
        for (int r = 0; r < 3; r++) tr += qa[r][i] * qb[r][i];
    double c = fmin(1, fmax(-1, 0.5 * (tr - 1)));
    return acos(c) * 180 / M_PI;
}

vp_status vp_regions_apply(vp_labels *v, const char *labels_path, const char *regions_path, const char *table_path)
{
    vp_labels r;
    /* the reader's notes (no table in the file, oblique axes) are settled here, by the table given
     * and by the orientation check */
    vp_log_level lvl = vp_log_get_level();
    if (lvl > VP_LOG_ERROR) vp_log_set_level(VP_LOG_ERROR);
    vp_status st = vp_labels_read(regions_path, NULL, &r);
    vp_log_set_level(lvl);
    if (st) return st;
    double ml[3][4], mr[3][4];
    int dl[3], dr[3];
    vp_tissue_table tab;
    vp_tissue_table_init(&tab);
    uint16_t *reg = NULL;
    uint8_t *brain = NULL;
    if (!(st = vp_labels_file_affine(regions_path, &r, mr, dr)) &&
        !(st = vp_labels_file_affine(labels_path ? labels_path : "", v, ml, dl))) {
        double ang = rotation_between(ml, mr);
        if (ang > 1.0)
            st = vp_error_set(VP_ERR_ARG,
                              "%s: its voxel axes are turned %.1f degrees against those of %s (another orientation): "
                              "resample it onto the labels' grid first",
                              regions_path, ang, labels_path ? labels_path : "the labels");
    }
    if (st) goto done;
    if (table_path) st = vp_region_table_read(table_path, &tab);
    else st = vp_tissue_table_copy(&tab, &r.tissues);
    if (st) goto done;
    /* every region id in the map must be named */
    uint64_t *counts = malloc(sizeof(uint64_t) * 65536);
    if (!counts) {
        st = vp_error_set(VP_ERR_MEM, "%s: out of memory", regions_path);
        goto done;
    }
    vp_labels_histogram(r.labels, vp_grid_count(&r.grid), counts);
    for (unsigned id = 1; id < 65536 && !st; id++)
        if (counts[id] && !vp_tissue_table_find_id(&tab, (uint16_t)id))
            st = vp_error_set(VP_ERR_FORMAT, "%s: region id %u (%llu voxels) is not in the region table %s", regions_path,
                              id, (unsigned long long)counts[id], table_path ? table_path : "of the file");
    free(counts);
    if (st) goto done;
    const vp_grid *g = &v->grid;
    size_t n = vp_grid_count(g), inside = 0, outside = 0, in_brain = 0;
    /* brain tissue (CSF included), for the check that a brain atlas sits on the brain */
    brain = calloc(65536, 1);
    if (!brain) {
        st = vp_error_set(VP_ERR_MEM, "%s: out of memory", regions_path);
        goto done;
    }
    int any_brain = 0;
    for (int t = 0; t < v->tissues.n; t++)
        if (vp_tissue_class_of(v->tissues.rows[t].name) != VP_CLASS_OTHER) brain[v->tissues.rows[t].id] = 1, any_brain = 1;
    reg = calloc(n, sizeof *reg);
    if (!reg) {
        st = vp_error_set(VP_ERR_MEM, "%s: out of memory", regions_path);
        goto done;
    }
    int same = vp_grid_equal(g, &r.grid, 1e-6);
#pragma omp parallel for collapse(2) reduction(+ : inside, outside, in_brain) schedule(static)
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++)
            for (int i = 0; i < g->nx; i++) {
                size_t c = vp_grid_index(g, i, j, k);
                uint16_t id = 0;
                if (same) {
                    id = r.labels[c];
                } else {
                    double x[3];
                    int q[3];
                    vp_grid_to_world(g, i, j, k, x);
                    if (vp_grid_nearest(&r.grid, x, q)) id = r.labels[vp_grid_index(&r.grid, q[0], q[1], q[2])];
                }
                reg[c] = id;
                if (id) {
                    if (v->labels[c]) inside++;
                    else outside++;
                    in_brain += brain[v->labels[c]];
                }
            }
    if (inside + outside == 0)
        st = vp_error_set(VP_ERR_ARG, "%s: no region voxel falls on the labels' grid (another space?)", regions_path);
    else if (outside > 0.1 * (double)(inside + outside))
        st = vp_error_set(VP_ERR_ARG,
                          "%s: %.0f%% of its region voxels fall outside the body of the labels (another orientation "
                          "or space?)",
                          regions_path, 100.0 * (double)outside / (double)(inside + outside));
    else if (any_brain && in_brain < 0.5 * (double)(inside + outside))
        st = vp_error_set(VP_ERR_ARG,
                          "%s: only %.0f%% of its region voxels fall on the brain of the labels (another orientation or "
                          "space?)",
                          regions_path, 100.0 * (double)in_brain / (double)(inside + outside));
    if (st) goto done;
    free(v->regions);
    v->regions = reg, reg = NULL;
    vp_tissue_table_free(&v->regions_table);
    v->regions_table = tab;
    vp_tissue_table_init(&tab);
done:
    free(reg), free(brain);
    vp_tissue_table_free(&tab);
    vp_labels_free(&r);
    return st;
}
