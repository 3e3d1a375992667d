/* 10-20 electrode positions on the scalp of a label volume, by the standard proportional arcs
 * (Jasper 1958; the 10% names of Chatrian et al. 1985 for T7/T8/P7/P8): 10% and 20% steps along
 * the nasion-inion and preauricular arcs and along the circumference through Fpz, T7/T8 and Oz.
 * Each arc is the scalp curve in the plane of its end points and a via point, found by casting
 * rays in that plane from the chord's midpoint to the 0.5 level of the trilinear body indicator,
 * and measured by its length over the scalp. */
#include "vp_electrode.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

const char *const vp_1020_names[] = {"Nz", "Fpz", "Fp1", "Fp2", "Fz", "F3", "F4", "F7", "F8", "Cz",
                                     "C3", "C4", "T7", "T8", "P7", "P8", "Pz", "P3", "P4", "O1",
                                     "O2", "Oz", "Iz", "T3", "T4", "T5", "T6", NULL};

#define ARC_SAMPLES 721

typedef struct {
    double p[ARC_SAMPLES][3]; /* scalp points from A (theta 0) to B (theta pi) */
    double s[ARC_SAMPLES];    /* cumulative arc length (mm) */
    double o[3], u[3], w[3];  /* centre and in-plane frame */
} scalp_arc;

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static int normalise3(double *a)
{
    double n = sqrt(dot3(a, a));
    if (!(n > 1e-12)) return 0;
    for (int i = 0; i < 3; i++) a[i] /= n;
    return 1;
}

/* Trilinear interpolation of the body indicator (label != 0) at a RAS point. */
static double body_indicator(const vp_labels *v, const double x_mm[3])
{
    const vp_grid *g = &v->grid;
    double q[3];
    vp_grid_to_index(g, x_mm, q);
    int i0[3];
    double f[3];
    const int n[3] = {g->nx, g->ny, g->nz};
    for (int a = 0; a < 3; a++) {
        double fl = floor(q[a]);
        i0[a] = (int)fl;
        f[a] = q[a] - fl;
    }
    double val = 0;
    for (int c = 0; c < 8; c++) {
        int ii[3] = {i0[0] + (c & 1), i0[1] + ((c >> 1) & 1), i0[2] + ((c >> 2) & 1)};
        double wgt = 1;
        for (int a = 0; a < 3; a++) wgt *= ((c >> a) & 1) ? f[a] : 1 - f[a];
        if (wgt == 0) continue;
        int inside = 1;
        for (int a = 0; a < 3; a++) inside &= ii[a] >= 0 && ii[a] < n[a];
        if (inside && v->labels[vp_grid_index(g, ii[0], ii[1], ii[2])] != 0) val += wgt;
    }
    return val;
}

/* Distance along the ray o + t d to the outermost scalp crossing (0.5 level) that is reached
 * before the ray has been in air for 30 mm; -1 when the ray never enters the body. */
static double ray_to_scalp(const vp_labels *v, const double o[3], const double d[3])
{
    const vp_grid *g = &v->grid;
    double hmin = fmin(g->spacing_mm[0], fmin(g->spacing_mm[1], g->spacing_mm[2]));
    double step = 0.5 * hmin;
    double ext = g->nx * g->spacing_mm[0] + g->ny * g->spacing_mm[1] + g->nz * g->spacing_mm[2];
    double t_in = -1;
    for (double t = 0; t < ext; t += step) {
        double x[3] = {o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]};
        if (body_indicator(v, x) >= 0.5) t_in = t;
        else if (t_in >= 0 && t - t_in > 30.0) break;
    }
    if (t_in < 0) return -1;
    double lo = t_in, hi = t_in + step;
    for (int it = 0; it < 30; it++) {
        double mid = 0.5 * (lo + hi);
        double x[3] = {o[0] + mid * d[0], o[1] + mid * d[1], o[2] + mid * d[2]};
        if (body_indicator(v, x) >= 0.5) lo = mid;
        else hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* The scalp arc from A to B in the plane through A, B and via, on via's side of the chord. */
static vp_status arc_build(const vp_labels *v, const double A[3], const double B[3], const double via[3],
                           const char *what, scalp_arc *arc)
{
    for (int i = 0; i < 3; i++) {
        arc->o[i] = 0.5 * (A[i] + B[i]);
        arc->u[i] = A[i] - arc->o[i];
    }
    if (!normalise3(arc->u)) return vp_error_set(VP_ERR_ARG, "10-20 %s arc: its end points coincide", what);
    double r[3] = {via[0] - arc->o[0], via[1] - arc->o[1], via[2] - arc->o[2]};
    double ru = dot3(r, arc->u);
    for (int i = 0; i < 3; i++) arc->w[i] = r[i] - ru * arc->u[i];
    if (!normalise3(arc->w))
        return vp_error_set(VP_ERR_ARG, "10-20 %s arc: the landmarks are collinear", what);
    for (int k = 0; k < ARC_SAMPLES; k++) {
        double th = M_PI * k / (ARC_SAMPLES - 1);
        double d[3];
        for (int i = 0; i < 3; i++) d[i] = cos(th) * arc->u[i] + sin(th) * arc->w[i];
        double t = ray_to_scalp(v, arc->o, d);
        if (t < 0)
            return vp_error_set(VP_ERR_ARG, "10-20 %s arc: no scalp found from the landmarks (are they on this volume?)",
                                what);
        for (int i = 0; i < 3; i++) arc->p[k][i] = arc->o[i] + t * d[i];
        arc->s[k] = 0;
        if (k > 0) {
            double e[3] = {arc->p[k][0] - arc->p[k - 1][0], arc->p[k][1] - arc->p[k - 1][1],
                           arc->p[k][2] - arc->p[k - 1][2]};
            arc->s[k] = arc->s[k - 1] + sqrt(dot3(e, e));
        }
    }
    return VP_OK;
}

/* Point at arc length s (mm) from A. */
static void arc_at_length(const scalp_arc *arc, double s, double out[3])
{
    int k = 1;
    while (k < ARC_SAMPLES - 1 && arc->s[k] < s) k++;
    double ds = arc->s[k] - arc->s[k - 1];
    double f = ds > 0 ? (s - arc->s[k - 1]) / ds : 0;
    f = fmin(fmax(f, 0), 1);
    for (int i = 0; i < 3; i++) out[i] = (1 - f) * arc->p[k - 1][i] + f * arc->p[k][i];
}

static void arc_at(const scalp_arc *arc, double frac, double out[3])
{
    arc_at_length(arc, frac * arc->s[ARC_SAMPLES - 1], out);
}

/* Arc length from A to the sample nearest the direction of point q. */
static double arc_length_of(const scalp_arc *arc, const double q[3])
{
    double r[3] = {q[0] - arc->o[0], q[1] - arc->o[1], q[2] - arc->o[2]};
    double th = atan2(dot3(r, arc->w), dot3(r, arc->u));
    if (th < 0) th = 0;
    double x = th / M_PI * (ARC_SAMPLES - 1);
    int k = (int)floor(x);
    if (k >= ARC_SAMPLES - 1) return arc->s[ARC_SAMPLES - 1];
    double f = x - k;
    return (1 - f) * arc->s[k] + f * arc->s[k + 1];
}

static vp_status landmark(const vp_labels *v, const char *name, double out[3])
{
    const vp_landmark *l = vp_labels_find_landmark(v, name);
    if (!l)
        return vp_error_set(VP_ERR_ARG, "10-20 positions need the landmark '%s', which this volume lacks", name);
    memcpy(out, l->xyz_mm, sizeof l->xyz_mm);
    return VP_OK;
}

typedef struct {
    double Nz[3], Iz[3], Fpz[3], Fz[3], Cz[3], Pz[3], Oz[3];
    double T7[3], C3[3], C4[3], T8[3];
    double Fp1[3], F7[3], P7[3], O1[3], Fp2[3], F8[3], P8[3], O2[3];
    double F3[3], F4[3], P3[3], P4[3];
} all_1020;

static vp_status compute_all(const vp_labels *v, all_1020 *r)
{
    double nas[3], ini[3], lpa[3], rpa[3], vtx[3];
    vp_status st;
    if ((st = landmark(v, "nasion", nas)) || (st = landmark(v, "inion", ini)) ||
        (st = landmark(v, "preauricular_left", lpa)) || (st = landmark(v, "preauricular_right", rpa)) ||
        (st = landmark(v, "vertex", vtx)))
        return st;
    scalp_arc *arc = malloc(sizeof *arc);
    if (!arc) return vp_error_set(VP_ERR_MEM, "10-20 positions: out of memory");
    /* nasion - inion over the vertex */
    if ((st = arc_build(v, nas, ini, vtx, "nasion-inion", arc))) goto done;
    memcpy(r->Nz, arc->p[0], sizeof r->Nz);
    memcpy(r->Iz, arc->p[ARC_SAMPLES - 1], sizeof r->Iz);
    arc_at(arc, 0.1, r->Fpz), arc_at(arc, 0.3, r->Fz), arc_at(arc, 0.5, r->Cz);
    arc_at(arc, 0.7, r->Pz), arc_at(arc, 0.9, r->Oz);
    /* preauricular arc through Cz */
    if ((st = arc_build(v, lpa, rpa, r->Cz, "preauricular", arc))) goto done;
    arc_at(arc, 0.1, r->T7), arc_at(arc, 0.3, r->C3), arc_at(arc, 0.7, r->C4), arc_at(arc, 0.9, r->T8);
    /* half circumferences Fpz - Oz through T7 and through T8 */
    if ((st = arc_build(v, r->Fpz, r->Oz, r->T7, "left circumference", arc))) goto done;
    arc_at(arc, 0.1, r->Fp1), arc_at(arc, 0.3, r->F7), arc_at(arc, 0.7, r->P7), arc_at(arc, 0.9, r->O1);
    if ((st = arc_build(v, r->Fpz, r->Oz, r->T8, "right circumference", arc))) goto done;
    arc_at(arc, 0.1, r->Fp2), arc_at(arc, 0.3, r->F8), arc_at(arc, 0.7, r->P8), arc_at(arc, 0.9, r->O2);
    /* F3/F4 halfway between F7/F8 and Fz; P3/P4 between P7/P8 and Pz, over the scalp */
    if ((st = arc_build(v, r->F7, r->F8, r->Fz, "F7-Fz-F8", arc))) goto done;
    double sm = arc_length_of(arc, r->Fz), L = arc->s[ARC_SAMPLES - 1];
    arc_at_length(arc, 0.5 * sm, r->F3), arc_at_length(arc, 0.5 * (sm + L), r->F4);
    if ((st = arc_build(v, r->P7, r->P8, r->Pz, "P7-Pz-P8", arc))) goto done;
    sm = arc_length_of(arc, r->Pz), L = arc->s[ARC_SAMPLES - 1];
    arc_at_length(arc, 0.5 * sm, r->P3), arc_at_length(arc, 0.5 * (sm + L), r->P4);
done:
    free(arc);
    return st;
}

vp_status vp_1020_position(const vp_labels *v, const char *name, double xyz_mm[3])
{
    static const struct {
        const char *name;
        size_t off;
    } map[] = {
        {"Nz", offsetof(all_1020, Nz)},   {"Fpz", offsetof(all_1020, Fpz)}, {"Fp1", offsetof(all_1020, Fp1)},
        {"Fp2", offsetof(all_1020, Fp2)}, {"Fz", offsetof(all_1020, Fz)},   {"F3", offsetof(all_1020, F3)},
        {"F4", offsetof(all_1020, F4)},   {"F7", offsetof(all_1020, F7)},   {"F8", offsetof(all_1020, F8)},
        {"Cz", offsetof(all_1020, Cz)},   {"C3", offsetof(all_1020, C3)},   {"C4", offsetof(all_1020, C4)},
        {"T7", offsetof(all_1020, T7)},   {"T8", offsetof(all_1020, T8)},   {"P7", offsetof(all_1020, P7)},
        {"P8", offsetof(all_1020, P8)},   {"Pz", offsetof(all_1020, Pz)},   {"P3", offsetof(all_1020, P3)},
        {"P4", offsetof(all_1020, P4)},   {"O1", offsetof(all_1020, O1)},   {"O2", offsetof(all_1020, O2)},
        {"Oz", offsetof(all_1020, Oz)},   {"Iz", offsetof(all_1020, Iz)},   {"T3", offsetof(all_1020, T7)},
        {"T4", offsetof(all_1020, T8)},   {"T5", offsetof(all_1020, P7)},   {"T6", offsetof(all_1020, P8)},
    };
    for (size_t i = 0; i < sizeof map / sizeof map[0]; i++) {
        if (strcasecmp(name, map[i].name) != 0) continue;
        all_1020 *r = malloc(sizeof *r);
        if (!r) return vp_error_set(VP_ERR_MEM, "10-20 positions: out of memory");
        vp_status st = compute_all(v, r);
        if (!st) memcpy(xyz_mm, (const char *)r + map[i].off, 3 * sizeof(double));
        free(r);
        return st;
    }
    return vp_error_set(VP_ERR_ARG, "'%s' is not a 10-20 position", name);
}

vp_status vp_position_resolve(const vp_labels *v, const char *spec, double xyz_mm[3])
{
    /* RAS coordinates: three comma-separated numbers */
    if (strchr(spec, ',')) {
        char *end;
        const char *s = spec;
        for (int a = 0; a < 3; a++) {
            xyz_mm[a] = strtod(s, &end);
            if (end == s || !isfinite(xyz_mm[a]) || (a < 2 && *end != ',') || (a == 2 && *end != '\0'))
                return vp_error_set(VP_ERR_ARG, "position '%s': expected x,y,z in mm", spec);
            s = end + 1;
        }
        return VP_OK;
    }
    for (int i = 0; i < v->n_landmarks; i++)
        if (strcasecmp(v->landmarks[i].name, spec) == 0) {
            memcpy(xyz_mm, v->landmarks[i].xyz_mm, sizeof v->landmarks[i].xyz_mm);
            return VP_OK;
        }
    for (int i = 0; vp_1020_names[i]; i++)
        if (strcasecmp(spec, vp_1020_names[i]) == 0) return vp_1020_position(v, spec, xyz_mm);
    char known[512] = "";
    for (int i = 0; i < v->n_landmarks; i++) {
        size_t n = strlen(known);
        snprintf(known + n, sizeof known - n, "%s%s", n ? ", " : "", v->landmarks[i].name);
    }
    return vp_error_set(VP_ERR_ARG,
                        "position '%s' is neither a 10-20 name (Fp1, C3, ...), a landmark of the volume (%s) nor x,y,z in mm",
                        spec, known[0] ? known : "none");
}
