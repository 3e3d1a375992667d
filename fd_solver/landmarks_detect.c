/* Landmarks found on the skin of a head label volume from its own geometry (docs/positions.md,
 * "Landmarks found on the skin"): the midsagittal plane from the left-right symmetry of the head's
 * outline, the skin profile in that plane (outermost 0.5-level crossings of horizontal rays, rebuilt
 * from its voxel treads), the nasion at the centroid of its concavity between the nose and the
 * forehead, the inion halfway up between the bottom of the suboccipital hollow and the occipital
 * apex, and the preauricular points and the vertex from the head's proportions. The volume is
 * taken as RAS with the head upright (superior = +z), as scanners and MNI space give it. */
#include "vp_positions.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "points_file.h"
#include "vp_log.h"
#include "scalp_arc.h"

const char *const vp_detect_names[VP_DETECT_N] = {"nasion", "inion", "preauricular_left", "preauricular_right",
                                                  "vertex"};

/* The preauricular midpoint below the top of the head, as fractions of the nasion-inion distance:
 * forward of the top's AP position, and below the nasion-inion line. Means of two heads with
 * known fiducials, measured from the nasion and inion this file finds (the 1 mm phantom: 0.031,
 * 0.092; Colin27 with the fiducials of FieldTrip's standard_1020.elc: 0.051, 0.074); docs/positions.md
 * lists the errors this gives. */
#define PA_FORWARD_OF_TOP 0.041
#define PA_BELOW_NAS_INI 0.0825
#define HEAD_DEPTH_MM 200.0   /* profiles reach this far below the top of the head */
#define MIN_CONCAVITY_MM 1.0  /* shallower hollows are not a suboccipital hollow */
/* Shallower pockets of the front profile are not a nasion: the profile rebuilt from its treads
 * (untread) keeps pockets of up to 1.4 mm from voxel stairs at 3 mm voxels (1.05 mm at 2 mm on the
 * forehead of the Colin27 surfaces), while the nasion is 3.1-5.5 mm deep on the heads at hand
 * (docs/positions.md). */
#define MIN_NASION_MM 2.0
#define TREAD_TOL_MM 0.01 /* profile samples this close lie on one voxel face */

typedef struct {
    const vp_labels *v;
    double O[3], lr[3], ap[3], up[3]; /* the midsagittal frame: origin, right, anterior, superior */
    double h0, dh;                    /* heights h0 + i dh, i = 0 .. n-1 (bottom to top) */
    int n;
    double *front, *back;             /* AP coordinate of the skin along +ap / -ap (NAN: none) */
} profile;

static void frame_point(const profile *p, double u, double h, double x[3])
{
    for (int a = 0; a < 3; a++) x[a] = p->O[a] + u * p->ap[a] + h * p->up[a];
}

/* Skin crossing from (u, h) along direction d; NAN when the ray finds no skin. */
static double ray_len(const profile *p, double u, double h, const double d[3])
{
    double x[3];
    frame_point(p, u, h, x);
    double t = vp_ray_to_scalp(p->v, x, d);
    return t < 0 ? NAN : t;
}

/* Top of the body (world z of the highest labelled voxel's upper face) and the mean x and y of
 * the labelled voxels within `depth` mm below it. */
static int body_top(const vp_labels *v, double depth, double *z_top, double *cx, double *cy)
{
    const vp_grid *g = &v->grid;
    int ktop = -1;
    for (int k = g->nz - 1; k >= 0 && ktop < 0; k--)
        for (size_t c = vp_grid_index(g, 0, 0, k), e = c + (size_t)g->nx * g->ny; c < e; c++)
            if (v->labels[c]) {
                ktop = k;
                break;
            }
    if (ktop < 0) return 0;
    double x[3];
    vp_grid_to_world(g, 0, 0, ktop, x);
    *z_top = x[2] + 0.5 * g->spacing_mm[2];
    double sx = 0, sy = 0, n = 0;
    for (int k = ktop; k >= 0; k--) {
        vp_grid_to_world(g, 0, 0, k, x);
        if (x[2] < *z_top - depth) break;
        for (int j = 0; j < g->ny; j++)
            for (int i = 0; i < g->nx; i++)
                if (v->labels[vp_grid_index(g, i, j, k)]) {
                    vp_grid_to_world(g, i, j, k, x);
                    sx += x[0], sy += x[1], n++;
                }
    }
    *cx = sx / n, *cy = sy / n;
    return 1;
}

/* Solves the 3x3 system a x = b (Cramer); 0 when singular. */
static int solve3(double a[3][3], const double b[3], double x[3])
{
    double det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
                 a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    if (!(fabs(det) > 1e-12)) return 0;
    for (int c = 0; c < 3; c++) {
        double m[3][3];
        memcpy(m, a, sizeof m);
        for (int r = 0; r < 3; r++) m[r][c] = b[r];
        x[c] = (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])) /
               det;
    }
    return 1;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The midsagittal plane x = c0 + c1 y + c2 z, fitted to the midpoints of the head's left and right
 * outline along every row (y, z) of the upper head, by least squares with the rows that disagree
 * (the ears, a clipped side) dropped in two rounds. Rows touching the grid's side are skipped. */
static vp_status midsagittal(const vp_labels *v, double z_top, double c[3])
{
    const vp_grid *g = &v->grid;
    size_t cap = (size_t)g->ny * g->nz, n = 0;
    double *row = malloc(cap * 3 * sizeof(double)), *res = malloc(cap * sizeof(double));
    if (!row || !res) {
        free(row), free(res);
        return vp_error_set(VP_ERR_MEM, "landmark detection: out of memory");
    }
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++) {
            double x[3];
            vp_grid_to_world(g, 0, j, k, x);
            if (x[2] > z_top - 10 || x[2] < z_top - 150) continue;
            const uint16_t *r = v->labels + vp_grid_index(g, 0, j, k);
            int i0 = 0, i1 = g->nx - 1;
            while (i0 < g->nx && !r[i0]) i0++;
            while (i1 > i0 && !r[i1]) i1--;
            if (i0 >= g->nx || i0 == 0 || i1 == g->nx - 1) continue;
            if ((i1 - i0 + 1) * g->spacing_mm[0] < 40) continue;
            row[3 * n] = x[1], row[3 * n + 1] = x[2];
            row[3 * n + 2] = g->origin_mm[0] + 0.5 * (i0 + i1) * g->spacing_mm[0];
            n++;
        }
    double tol = DBL_MAX;
    int ok = n >= 50;
    for (int round = 0; round < 3 && ok; round++) {
        double a[3][3] = {{0}}, b[3] = {0};
        size_t used = 0;
        for (size_t i = 0; i < n; i++) {
            double f[3] = {1, row[3 * i], row[3 * i + 1]}, m = row[3 * i + 2];
            if (round > 0 && fabs(m - (c[0] + c[1] * f[1] + c[2] * f[2])) > tol) continue;
            for (int p = 0; p < 3; p++) {
                b[p] += f[p] * m;
                for (int q = 0; q < 3; q++) a[p][q] += f[p] * f[q];
            }
            used++;
        }
        if (used < 50 || !solve3(a, b, c)) {
            ok = 0;
            break;
        }
        for (size_t i = 0; i < n; i++) res[i] = fabs(row[3 * i + 2] - (c[0] + c[1] * row[3 * i] + c[2] * row[3 * i + 1]));
        qsort(res, n, sizeof *res, cmp_double);
        tol = fmax(3 * res[n / 2], 0.5 * g->spacing_mm[0]);
    }
    free(row), free(res);
    if (!ok) return vp_error_set(VP_ERR_ARG, "landmark detection: too few rows of the head to find its midsagittal plane");
    return VP_OK;
}

/* Depth below the upper concave hull of f over [i0, i1] (finite samples only), measured
 * perpendicular to the hull edge in (h, f) with h = i * dh; NAN where f is not finite. The hull's
 * vertices go to hull (room for i1 - i0 + 1), their count is returned. */
static int hull_depth(const double *f, int i0, int i1, double dh, double *depth, int *hull)
{
    int m = 0;
    for (int i = i0; i <= i1; i++) depth[i] = NAN;
    for (int i = i0; i <= i1; i++) {
        if (!isfinite(f[i])) continue;
        while (m >= 2) {
            int a = hull[m - 2], b = hull[m - 1];
            /* b lies on or below the line a-i: not a hull vertex */
            if ((f[b] - f[a]) * (i - a) <= (f[i] - f[a]) * (b - a)) m--;
            else break;
        }
        hull[m++] = i;
    }
    for (int e = 0; e + 1 < m; e++) {
        int a = hull[e], b = hull[e + 1];
        double slope = (f[b] - f[a]) / ((b - a) * dh);
        for (int i = a; i <= b; i++)
            if (isfinite(f[i])) depth[i] = (f[a] + slope * (i - a) * dh - f[i]) / sqrt(1 + slope * slope);
    }
    return m;
}

/* The profile of a label volume is quantised to voxel faces where the skin runs nearly along the
 * profile's height: runs of equal samples (treads) joined by one-voxel steps. The skin passes
 * through the middle of each tread (exactly so for a plane), so every run is replaced by the
 * straight lines between the middles of neighbouring runs; a run next to a gap (NAN) or the end
 * keeps its value up to its middle. Without this the steps on a forehead are pockets as deep as a
 * voxel, deeper than the shallow nasion of smoothed surfaces at 2 and 3 mm. */
static void untread(double *f, int n)
{
    double c0 = 0, v0 = NAN; /* middle and value of the previous run, NAN after a gap */
    for (int i = 0; i < n;) {
        if (!isfinite(f[i])) {
            v0 = NAN, i++;
            continue;
        }
        int j = i;
        while (j + 1 < n && isfinite(f[j + 1]) && fabs(f[j + 1] - f[i]) <= TREAD_TOL_MM) j++;
        double c1 = 0.5 * (i + j), v1 = f[i];
        if (isfinite(v0))
            for (int q = (int)ceil(c0); q <= j && q < c1; q++) f[q] = v0 + (v1 - v0) * (q - c0) / (c1 - c0);
        c0 = c1, v0 = v1, i = j + 1;
    }
}

/* Centre index of the run of samples around i whose value is within tol of f[i]. */
static int plateau_centre(const double *f, int n, int i, double tol)
{
    int a = i, b = i;
    while (a > 0 && isfinite(f[a - 1]) && f[a - 1] >= f[i] - tol) a--;
    while (b < n - 1 && isfinite(f[b + 1]) && f[b + 1] >= f[i] - tol) b++;
    return (a + b) / 2;
}

/* Centroid (fractional index) of the area between a hull edge a-b and the profile below it: where
 * a pocket is, to within a small part of its depth, however the voxels quantise its deepest part
 * (the deepest sample of a shallow, broad pocket moves by several mm between resolutions). */
static double pocket_centroid(const double *d, int a, int b)
{
    double s = 0, si = 0;
    for (int i = a + 1; i < b; i++)
        if (isfinite(d[i]) && d[i] > 0) s += d[i], si += i * d[i];
    return s > 0 ? si / s : 0.5 * (a + b);
}

static vp_status detect_profiles(profile *p, double *nas_uh, double *ini_uh)
{
    double *d = malloc(sizeof(double) * (size_t)p->n), *negb = malloc(sizeof(double) * (size_t)p->n);
    int *hull = malloc(sizeof(int) * (size_t)p->n);
    if (!d || !negb || !hull) {
        free(d), free(negb), free(hull);
        return vp_error_set(VP_ERR_MEM, "landmark detection: out of memory");
    }
    const double tol = 0.1 * p->dh;
    vp_status st = VP_OK;
    /* the nasion's pocket: going down from the top, the first pocket under the convex hull of the
     * front profile at least MIN_NASION_MM deep whose deepest point lies at least 40 mm below the top
     * and whose lower end (the nose tip, or the face where a grid or a clipped atlas cuts the nose)
     * at least 60 mm below it. The nose need not be the most anterior point: on surfaces made from
     * an MNI-boxed atlas the cut, smoothed nose lies behind the forehead. Higher up the skull is
     * convex, and lower down lie the mouth's and the neck's pockets, often deeper. */
    int top = p->n - 1, face = -1;
    int i_nose_max = (int)((HEAD_DEPTH_MM - 60) / p->dh), i_forehead = (int)((HEAD_DEPTH_MM - 40) / p->dh);
    for (int i = 0; i <= i_nose_max && i < p->n && face < 0; i++)
        if (isfinite(p->front[i])) face = i;
    if (face < 0) {
        st = vp_error_set(VP_ERR_ARG, "landmark detection: no face found on the midsagittal skin profile");
        goto done;
    }
    int m = hull_depth(p->front, face, top, p->dh, d, hull), in = -1;
    double nas_depth = 0, cn = 0;
    for (int e = m - 2; e >= 0 && in < 0; e--) {
        int a = hull[e], b = hull[e + 1], k = -1;
        if (a > i_nose_max) continue;
        for (int i = a + 1; i < b && i <= i_forehead; i++)
            if (isfinite(d[i]) && (k < 0 || d[i] > d[k])) k = i;
        if (k >= 0 && d[k] >= MIN_NASION_MM) nas_depth = d[k], cn = pocket_centroid(d, a, b), in = (int)lround(cn);
    }
    if (in < 0) {
        st = vp_error_set(VP_ERR_ARG,
                          "landmark detection: no concavity between the nose and the forehead on the midsagittal skin "
                          "profile (is the face in the volume?); give the nasion with --landmarks");
        goto done;
    }
    /* the nasion: the pocket's centroid, on the skin as the rays see it */
    nas_uh[1] = p->h0 + cn * p->dh;
    nas_uh[0] = ray_len(p, 0, nas_uh[1], p->ap);
    if (!isfinite(nas_uh[0])) nas_uh[0] = p->front[in];
    /* occipital apex: the most posterior point above the nasion's height */
    for (int i = 0; i < p->n; i++) negb[i] = -p->back[i];
    int ia = -1;
    for (int i = in; i <= top; i++)
        if (isfinite(negb[i]) && (ia < 0 || negb[i] > negb[ia])) ia = i;
    if (ia < 0) {
        st = vp_error_set(VP_ERR_ARG, "landmark detection: no back of the head on the midsagittal skin profile");
        goto done;
    }
    ia = plateau_centre(negb, p->n, ia, tol);
    /* the suboccipital hollow below it: the deepest point under the convex hull of the profile */
    int lo = ia - (int)(100 / p->dh);
    if (lo < 0) lo = 0;
    hull_depth(negb, lo, ia, p->dh, d, hull);
    int ih = -1;
    for (int i = lo; i < ia; i++)
        if (isfinite(d[i]) && (ih < 0 || d[i] > d[ih])) ih = i;
    if (ih < 0 || d[ih] < MIN_CONCAVITY_MM) {
        st = vp_error_set(VP_ERR_ARG,
                          "landmark detection: no hollow below the back of the head on the midsagittal skin profile "
                          "(does the volume reach below the skull?); give the inion with --landmarks");
        goto done;
    }
    /* the middle of the hollow's bottom, as of the apex's top: a voxel profile is flat there */
    double hollow_depth = d[ih];
    ih = plateau_centre(p->back, p->n, ih, tol);
    vp_log_debug("landmark detection: nasion pocket %.1f mm deep, centroid at h %.1f; occipital apex at h %.1f, "
                 "hollow %.1f mm deep at h %.1f",
                 nas_depth, nas_uh[1], p->h0 + ia * p->dh, hollow_depth, p->h0 + ih * p->dh);
    int ii = (ia + ih) / 2;
    while (ii < ia && !isfinite(p->back[ii])) ii++;
    ini_uh[0] = p->back[ii], ini_uh[1] = p->h0 + ii * p->dh;
done:
    free(d), free(negb), free(hull);
    return st;
}

static vp_status detect_geometry(const vp_labels *v, vp_detect_result *r)
{
    const vp_grid *g = &v->grid;
    double z_top, cx, cy, c[3] = {0, 0, 0};
    if (!body_top(v, 150, &z_top, &cx, &cy))
        return vp_error_set(VP_ERR_ARG, "landmark detection: the volume has no labelled voxels");
    vp_status st = midsagittal(v, z_top, c);
    if (st) return st;
    profile p = {.v = v};
    double nl = sqrt(1 + c[1] * c[1] + c[2] * c[2]);
    p.lr[0] = 1 / nl, p.lr[1] = -c[1] / nl, p.lr[2] = -c[2] / nl;
    double z[3] = {0, 0, 1};
    for (int a = 0; a < 3; a++) p.up[a] = z[a] - p.lr[2] * p.lr[a];
    vp_normalise3(p.up);
    p.ap[0] = p.up[1] * p.lr[2] - p.up[2] * p.lr[1];
    p.ap[1] = p.up[2] * p.lr[0] - p.up[0] * p.lr[2];
    p.ap[2] = p.up[0] * p.lr[1] - p.up[1] * p.lr[0];
    /* origin on the plane at the head's mean AP position and height 0 */
    p.O[0] = c[0] + c[1] * cy, p.O[1] = cy, p.O[2] = 0;
    r->plane[0] = p.lr[0], r->plane[1] = p.lr[1], r->plane[2] = p.lr[2], r->plane[3] = vp_dot3(p.lr, p.O);
    double top_pt[3] = {p.O[0], p.O[1], z_top};
    double h_top = vp_dot3(top_pt, p.up) - vp_dot3(p.O, p.up);
    p.dh = 0.5 * fmin(g->spacing_mm[0], fmin(g->spacing_mm[1], g->spacing_mm[2]));
    p.n = (int)(HEAD_DEPTH_MM / p.dh) + 1;
    p.h0 = h_top - (p.n - 1) * p.dh;
    p.front = malloc(sizeof(double) * (size_t)p.n);
    p.back = malloc(sizeof(double) * (size_t)p.n);
    if (!p.front || !p.back) {
        free(p.front), free(p.back);
        return vp_error_set(VP_ERR_MEM, "landmark detection: out of memory");
    }
    double back_dir[3] = {-p.ap[0], -p.ap[1], -p.ap[2]};
#pragma omp parallel for schedule(dynamic, 16)
    for (int i = 0; i < p.n; i++) {
        p.front[i] = ray_len(&p, 0, p.h0 + i * p.dh, p.ap);
        p.back[i] = -ray_len(&p, 0, p.h0 + i * p.dh, back_dir);
    }
    untread(p.front, p.n);
    untread(p.back, p.n);
    double nas[2] = {0, 0}, ini[2] = {0, 0};
    st = detect_profiles(&p, nas, ini);
    /* the top of the head: where the skin is within 3 mm of its highest, above the nasion-inion line */
    double top_u = 0;
    if (!st) {
        int nu = (int)((nas[0] - ini[0]) / p.dh) + 1;
        double tmax = -DBL_MAX, su = 0, sn = 0;
        double *t = malloc(sizeof(double) * (size_t)nu);
        if (!t) st = vp_error_set(VP_ERR_MEM, "landmark detection: out of memory");
        for (int i = 0; !st && i < nu; i++) {
            t[i] = ray_len(&p, ini[0] + i * p.dh, nas[1], p.up);
            if (isfinite(t[i])) tmax = fmax(tmax, t[i]);
        }
        for (int i = 0; !st && i < nu; i++)
            if (isfinite(t[i]) && t[i] >= tmax - 3) su += ini[0] + i * p.dh, sn++;
        free(t);
        if (!st && sn == 0) st = vp_error_set(VP_ERR_ARG, "landmark detection: no top of the head found");
        top_u = su / fmax(sn, 1);
    }
    if (!st) {
        double L = hypot(nas[0] - ini[0], nas[1] - ini[1]);
        double u_pa = top_u + PA_FORWARD_OF_TOP * L;
        double h_line = nas[1] + (u_pa - nas[0]) * (ini[1] - nas[1]) / (ini[0] - nas[0]);
        double h_pa = h_line - PA_BELOW_NAS_INI * L;
        double left[3] = {-p.lr[0], -p.lr[1], -p.lr[2]};
        double tl = ray_len(&p, u_pa, h_pa, left), tr = ray_len(&p, u_pa, h_pa, p.lr), tv = ray_len(&p, u_pa, h_pa, p.up);
        if (!isfinite(tl) || !isfinite(tr) || !isfinite(tv)) {
            st = vp_error_set(VP_ERR_ARG, "landmark detection: no skin at the sides or the top of the head");
        } else {
            frame_point(&p, nas[0], nas[1], r->xyz_mm[0]);
            frame_point(&p, ini[0], ini[1], r->xyz_mm[1]);
            double m[3];
            frame_point(&p, u_pa, h_pa, m);
            for (int a = 0; a < 3; a++) {
                r->xyz_mm[2][a] = m[a] + tl * left[a];
                r->xyz_mm[3][a] = m[a] + tr * p.lr[a];
                r->xyz_mm[4][a] = m[a] + tv * p.up[a];
            }
        }
    }
    free(p.front), free(p.back);
    return st;
}

vp_status vp_landmarks_detect(const vp_labels *v, vp_detect_method m, vp_detect_result *r)
{
    memset(r, 0, sizeof *r);
    r->method = m;
    if (m == VP_DETECT_MNI) return vp_landmarks_detect_mni(v, r);
    return detect_geometry(v, r);
}
