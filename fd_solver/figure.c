/* Cut-plane figures of |J|/J_in on a logarithmic colour scale, as the study's Figs. 5.4-5.8:
 * the sagittal and coronal planes through the anode, the mid-axial plane of the brain and the
 * vertical plane through anode and cathode (the diagonal plane of Fig. 5.8), each with tissue
 * outlines and a labelled colour bar drawn with a tiny built-in 3x5 bitmap font. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_image_io.h"
#include "vp_solve.h"

#define LOG_MIN (-3.0) /* colour scale: 1e-3 .. 1e1 of J_in */
#define LOG_MAX (1.0)
#define FONT_SCALE 2
#define MAX_PIXELS 1400

/* 3x5 glyphs, rows top to bottom, bit 2 = left column */
static const struct {
    char c;
    uint8_t rows[5];
} FONT[] = {
    {'0', {7, 5, 5, 5, 7}}, {'1', {2, 6, 2, 2, 7}}, {'2', {7, 1, 7, 4, 7}}, {'3', {7, 1, 7, 1, 7}},
    {'4', {5, 5, 7, 1, 1}}, {'5', {7, 4, 7, 1, 7}}, {'6', {7, 4, 7, 5, 7}}, {'7', {7, 1, 1, 1, 1}},
    {'8', {7, 5, 7, 5, 7}}, {'9', {7, 5, 7, 1, 7}}, {'e', {2, 5, 7, 4, 3}}, {'-', {0, 0, 7, 0, 0}},
    {'.', {0, 0, 0, 0, 2}}, {'|', {2, 2, 2, 2, 2}}, {'J', {1, 1, 1, 5, 7}}, {'/', {1, 1, 2, 4, 4}},
    {'i', {2, 0, 2, 2, 2}}, {'n', {0, 6, 5, 5, 5}}, {' ', {0, 0, 0, 0, 0}},
};

typedef struct {
    int w, h;
    uint8_t *rgb;
} canvas;

static void put(canvas *cv, int x, int y, const uint8_t c[3])
{
    if (x < 0 || y < 0 || x >= cv->w || y >= cv->h) return;
    memcpy(cv->rgb + 3 * ((size_t)y * cv->w + x), c, 3);
}

static int text_width(const char *s) { return (int)strlen(s) * 4 * FONT_SCALE; }

static void draw_text(canvas *cv, int x, int y, const char *s, const uint8_t col[3])
{
    for (; *s; s++, x += 4 * FONT_SCALE) {
        const uint8_t *rows = NULL;
        for (size_t g = 0; g < sizeof FONT / sizeof FONT[0]; g++)
            if (FONT[g].c == *s) rows = FONT[g].rows;
        if (!rows) continue;
        for (int r = 0; r < 5; r++)
            for (int b = 0; b < 3; b++)
                if (rows[r] >> (2 - b) & 1)
                    for (int dy = 0; dy < FONT_SCALE; dy++)
                        for (int dx = 0; dx < FONT_SCALE; dx++) put(cv, x + b * FONT_SCALE + dx, y + r * FONT_SCALE + dy, col);
    }
}

/* Jet-like colour map, t in [0,1]. */
static void colormap(double t, uint8_t out[3])
{
    t = fmin(fmax(t, 0), 1);
    double r = fmin(fmax(1.5 - fabs(4 * t - 3), 0), 1);
    double g = fmin(fmax(1.5 - fabs(4 * t - 2), 0), 1);
    double b = fmin(fmax(1.5 - fabs(4 * t - 1), 0), 1);
    out[0] = (uint8_t)lround(255 * r), out[1] = (uint8_t)lround(255 * g), out[2] = (uint8_t)lround(255 * b);
}

typedef struct {
    const char *file;
    double p0[3], u[3], v[3]; /* plane point; image right and up directions (unit) */
} plane;

static void normalise(double *a)
{
    double n = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    if (n > 0)
        for (int i = 0; i < 3; i++) a[i] /= n;
}

static vp_status render(const vp_solution *sol, const vp_field_rows *fr, const plane *pl, const char *dir)
{
    const vp_grid *g = &sol->dom.grid;
    double h = fmin(g->spacing_mm[0], fmin(g->spacing_mm[1], g->spacing_mm[2]));
    /* extent: the domain box corners projected onto the plane axes */
    double umin = INFINITY, umax = -INFINITY, vmin = INFINITY, vmax = -INFINITY;
    for (int c = 0; c < 8; c++) {
        double x[3];
        vp_grid_to_world(g, (c & 1) ? g->nx - 1 : 0, (c & 2) ? g->ny - 1 : 0, (c & 4) ? g->nz - 1 : 0, x);
        double r[3] = {x[0] - pl->p0[0], x[1] - pl->p0[1], x[2] - pl->p0[2]};
        double uu = r[0] * pl->u[0] + r[1] * pl->u[1] + r[2] * pl->u[2];
        double vv = r[0] * pl->v[0] + r[1] * pl->v[1] + r[2] * pl->v[2];
        umin = fmin(umin, uu), umax = fmax(umax, uu), vmin = fmin(vmin, vv), vmax = fmax(vmax, vv);
    }
    double px = h;
    double ext = fmax(umax - umin, vmax - vmin);
    if (ext / px < 500) px = ext / 500; /* small grids: enlarge, nearest voxel per pixel */
    int iw = (int)ceil((umax - umin) / px), ih = (int)ceil((vmax - vmin) / px);
    while (iw > MAX_PIXELS || ih > MAX_PIXELS) px *= 1.25, iw = (int)ceil((umax - umin) / px), ih = (int)ceil((vmax - vmin) / px);
    if (iw < 1) iw = 1;
    if (ih < 1) ih = 1;
    int bar_w = 20, margin = 10, label_w = text_width("1e-3") + 6;
    int top = 5 * FONT_SCALE + 2 * margin;
    canvas cv = {iw + 2 * margin + bar_w + label_w + margin, (ih > 160 ? ih : 160) + top + margin, NULL};
    cv.rgb = malloc((size_t)cv.w * cv.h * 3);
    uint16_t *lab = malloc((size_t)iw * ih * sizeof(uint16_t));
    if (!cv.rgb || !lab) {
        free(cv.rgb), free(lab);
        return vp_error_set(VP_ERR_MEM, "figure %s: out of memory", pl->file);
    }
    memset(cv.rgb, 255, (size_t)cv.w * cv.h * 3);
    const uint8_t air[3] = {255, 255, 255}, dead[3] = {200, 200, 200}, line[3] = {40, 40, 40}, black[3] = {0, 0, 0};
    /* a row of pixels at a time (rows in parallel): its pixels' voxels first, then J of each run
     * of pixels on one grid row in one call (a voxel's J does not depend on the call's span), then
     * the colours; the axis planes' pixel rows are runs along one grid row */
    int oom = 0;
#pragma omp parallel reduction(| : oom)
    {
        int *vox = malloc((size_t)iw * 3 * sizeof *vox);
        float *Jrow = malloc((size_t)g->nx * 3 * sizeof *Jrow);
        oom = !vox || !Jrow;
#pragma omp for schedule(dynamic, 8)
        for (int y = 0; y < ih; y++) {
            if (!vox || !Jrow) continue;
            for (int x = 0; x < iw; x++) {
                double uu = umin + (x + 0.5) * px, vv = vmax - (y + 0.5) * px, w[3];
                for (int a = 0; a < 3; a++) w[a] = pl->p0[a] + uu * pl->u[a] + vv * pl->v[a];
                if (!vp_grid_nearest(g, w, vox + 3 * x)) vox[3 * x] = -1;
            }
            for (int x = 0; x < iw;) {
                const int *q = vox + 3 * x;
                int x1 = x + 1, i0 = q[0], i1 = q[0];
                if (q[0] >= 0)
                    for (; x1 < iw && vox[3 * x1] >= 0 && vox[3 * x1 + 1] == q[1] && vox[3 * x1 + 2] == q[2]; x1++)
                        i0 = vox[3 * x1] < i0 ? vox[3 * x1] : i0, i1 = vox[3 * x1] > i1 ? vox[3 * x1] : i1;
                if (q[0] >= 0) vp_field_rows_get(fr, q[1], q[2], i0, i1 + 1, Jrow, NULL);
                for (; x < x1; x++) {
                    const int *c = vox + 3 * x;
                    uint16_t id = 0;
                    double val = NAN;
                    if (c[0] >= 0) {
                        id = sol->dom.labels[vp_grid_index(g, c[0], c[1], c[2])];
                        const float *J = Jrow + 3 * (size_t)(c[0] - i0);
                        double qx = J[0], qy = J[1], qz = J[2];
                        val = sqrt(qx * qx + qy * qy + qz * qz) / sol->J_in;
                    }
                    lab[(size_t)y * iw + x] = id;
                    uint8_t col[3];
                    if (id == 0) memcpy(col, air, 3);
                    else if (!isfinite(val)) memcpy(col, dead, 3);
                    else colormap((log10(fmax(val, 1e-30)) - LOG_MIN) / (LOG_MAX - LOG_MIN), col);
                    put(&cv, margin + x, top + y, col);
                }
            }
        }
        free(vox), free(Jrow);
    }
    if (oom) {
        free(cv.rgb), free(lab);
        return vp_error_set(VP_ERR_MEM, "figure %s: out of memory", pl->file);
    }
    /* tissue outlines: where the label changes to the right or below */
    for (int y = 0; y < ih; y++)
        for (int x = 0; x < iw; x++) {
            uint16_t id = lab[(size_t)y * iw + x];
            int edge = (x + 1 < iw && lab[(size_t)y * iw + x + 1] != id) || (y + 1 < ih && lab[(size_t)(y + 1) * iw + x] != id);
            if (edge) put(&cv, margin + x, top + y, line);
        }
    /* colour bar with a tick and a label per decade, title on top */
    int bx = margin + iw + margin, bh = (ih > 160 ? ih : 160);
    for (int y = 0; y < bh; y++) {
        uint8_t col[3];
        colormap(1.0 - (y + 0.5) / bh, col);
        for (int x = 0; x < bar_w; x++) put(&cv, bx + x, top + y, col);
    }
    for (int d = (int)LOG_MIN; d <= (int)LOG_MAX; d++) {
        int y = top + (int)lround((LOG_MAX - d) / (LOG_MAX - LOG_MIN) * (bh - 1));
        for (int x = 0; x < 4; x++) put(&cv, bx + bar_w + x, y, black);
        char txt[16];
        snprintf(txt, sizeof txt, "1e%d", d);
        int ty = y - 5 * FONT_SCALE / 2;
        if (ty < top) ty = top;
        if (ty > top + bh - 5 * FONT_SCALE) ty = top + bh - 5 * FONT_SCALE;
        draw_text(&cv, bx + bar_w + 6, ty, txt, black);
    }
    draw_text(&cv, margin, margin, "|J|/Jin", black);
    char path[8400];
    snprintf(path, sizeof path, "%s/%s", dir, pl->file);
    vp_status st = vp_image_write_rgb8(path, cv.w, cv.h, cv.rgb);
    free(cv.rgb), free(lab);
    return st;
}

/* Centre of the brain's bounding box (grey/white matter, cerebellum, ventricles), else of the
 * domain. The box is found in voxel indices (rows in parallel), then its two corners placed:
 * world coordinates grow with the index along each axis, so they are the extreme voxels' own. */
static void brain_centre(const vp_solution *sol, double c[3])
{
    const vp_grid *g = &sol->dom.grid;
    static const char *const brain[] = {"grey_matter", "white_matter", "cerebellum", "ventricles", "brain", NULL};
    uint8_t is[65536] = {0};
    int any = 0;
    for (int i = 0; brain[i]; i++) {
        const vp_tissue *t = vp_tissue_table_find_name(&sol->tissues, brain[i]);
        if (t) is[t->id] = 1, any = 1;
    }
    int i0 = g->nx, j0 = g->ny, k0 = g->nz, i1 = -1, j1 = -1, k1 = -1;
    if (any) {
#pragma omp parallel for collapse(2) schedule(static) reduction(min : i0, j0, k0) reduction(max : i1, j1, k1)
        for (int k = 0; k < g->nz; k++)
            for (int j = 0; j < g->ny; j++) {
                const uint16_t *row = sol->dom.labels + vp_grid_index(g, 0, j, k);
                int a = 0, b = g->nx - 1;
                while (a <= b && !is[row[a]]) a++;
                while (b >= a && !is[row[b]]) b--;
                if (a > b) continue;
                i0 = a < i0 ? a : i0, i1 = b > i1 ? b : i1;
                j0 = j < j0 ? j : j0, j1 = j > j1 ? j : j1, k0 = k < k0 ? k : k0, k1 = k > k1 ? k : k1;
            }
    }
    double lo[3], hi[3];
    if (i1 >= 0) {
        vp_grid_to_world(g, i0, j0, k0, lo);
        vp_grid_to_world(g, i1, j1, k1, hi);
    } else {
        vp_grid_to_world(g, 0, 0, 0, lo);
        vp_grid_to_world(g, g->nx - 1, g->ny - 1, g->nz - 1, hi);
    }
    for (int a = 0; a < 3; a++) c[a] = 0.5 * (lo[a] + hi[a]);
}

vp_status vp_solve_figures(const vp_solution *sol, const char *dir)
{
    const double *an = NULL, *ca = NULL;
    for (int e = 0; e < sol->n_el; e++) {
        if (!an && sol->el[e].spec.current_A > 0) an = sol->el[e].pad.skin_mm;
        if (!ca && sol->el[e].spec.current_A < 0) ca = sol->el[e].pad.skin_mm;
    }
    double bc[3];
    brain_centre(sol, bc);
    plane pl[4] = {
        {"J_sagittal_anode.png", {an[0], an[1], an[2]}, {0, 1, 0}, {0, 0, 1}},
        {"J_axial_brain.png", {bc[0], bc[1], bc[2]}, {1, 0, 0}, {0, 1, 0}},
        {"J_coronal_anode.png", {an[0], an[1], an[2]}, {1, 0, 0}, {0, 0, 1}},
        {"J_oblique_anode_cathode.png", {an[0], an[1], an[2]}, {ca[0] - an[0], ca[1] - an[1], 0}, {0, 0, 1}},
    };
    if (hypot(pl[3].u[0], pl[3].u[1]) < 1e-6 * (1 + fabs(ca[2] - an[2]))) pl[3].u[0] = 1, pl[3].u[1] = 1;
    normalise(pl[3].u);
    vp_field_rows *fr;
    vp_status st = vp_field_rows_init(sol, &fr);
    for (int i = 0; i < 4 && !st; i++) st = render(sol, fr, &pl[i], dir);
    vp_field_rows_free(fr);
    return st;
}
