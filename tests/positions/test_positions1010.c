/* The 10-10 system on the 1 mm 3-shell sphere (scalp radius 95 mm), where every arc is a circle
 * and the proportional positions have closed forms: the midline, coronal and 0%/10% contours
 * are great or latitude circles, the transverse arcs (F7-Fz-F8, ...) the circle of the sphere in
 * the plane of their three points, divided by angle. Also: the names and aliases, the 10-20
 * positions through vp_1020_position and vp_position_resolve, a vertex derived from the four
 * fiducials, and nearest skin points against a brute-force search. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "vp_electrode.h"
#include "vp_phantom.h"
#include "vp_positions.h"
#include "vp_test.h"

#define R 95.0
#define D2R (M_PI / 180)

static double expect[VP_1010_COUNT][3];
static int have[VP_1010_COUNT];

static void set(const char *name, double x, double y, double z)
{
    int i = vp_1010_index(name);
    VP_CHECK(i >= 0);
    if (i < 0) return;
    expect[i][0] = x, expect[i][1] = y, expect[i][2] = z, have[i] = 1;
}

static const double *E(const char *name) { return expect[vp_1010_index(name)]; }

/* Points at fractions of the arc from a over m on the sphere's circle through a, m, b (left half
 * a..m, right half m..b), by angle about the circle's centre. */
static void transverse(const char *a, const char *m, const char *b, const char *const names[6])
{
    const double *pa = E(a), *pm = E(m), *pb = E(b);
    /* plane normal n = (pm - pa) x (pb - pa); circle centre = projection of the origin */
    double u[3], w[3], n[3];
    for (int k = 0; k < 3; k++) u[k] = pm[k] - pa[k], w[k] = pb[k] - pa[k];
    n[0] = u[1] * w[2] - u[2] * w[1], n[1] = u[2] * w[0] - u[0] * w[2], n[2] = u[0] * w[1] - u[1] * w[0];
    double nn = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int k = 0; k < 3; k++) n[k] /= nn;
    double dpl = n[0] * pa[0] + n[1] * pa[1] + n[2] * pa[2];
    double c[3] = {dpl * n[0], dpl * n[1], dpl * n[2]};
    const double *ends[2][2] = {{pa, pm}, {pm, pb}};
    for (int h = 0; h < 2; h++) {
        double e1[3], e2[3], r = 0, d = 0;
        for (int k = 0; k < 3; k++) e1[k] = ends[h][0][k] - c[k], r += e1[k] * e1[k];
        r = sqrt(r);
        for (int k = 0; k < 3; k++) e1[k] /= r, e2[k] = ends[h][1][k] - c[k], d += e2[k] * e1[k];
        double ne = 0;
        for (int k = 0; k < 3; k++) e2[k] -= d * e1[k], ne += e2[k] * e2[k];
        ne = sqrt(ne);
        for (int k = 0; k < 3; k++) e2[k] /= ne;
        double alpha = atan2(ne, d);
        for (int q = 0; q < 3; q++) {
            const char *nm = names[3 * h + q];
            if (!nm) continue;
            double t = 0.25 * (q + 1) * alpha, p[3];
            for (int k = 0; k < 3; k++) p[k] = c[k] + r * (cos(t) * e1[k] + sin(t) * e2[k]);
            set(nm, p[0], p[1], p[2]);
        }
    }
}

static void closed_forms(void)
{
    static const char *const midline[11] = {"Nz", "Fpz", "AFz", "Fz", "FCz", "Cz", "CPz", "Pz", "POz", "Oz", "Iz"};
    static const char *const coronal[11] = {"T9", "T7", "C5", "C3", "C1", "Cz", "C2", "C4", "C6", "T8", "T10"};
    static const char *const c10l[9] = {"Fp1", "AF7", "F7", "FT7", NULL, "TP7", "P7", "PO7", "O1"};
    static const char *const c10r[9] = {"Fp2", "AF8", "F8", "FT8", NULL, "TP8", "P8", "PO8", "O2"};
    static const char *const c0l[9] = {NULL, NULL, "F9", "FT9", NULL, "TP9", "P9", "PO9", "I1"};
    static const char *const c0r[9] = {NULL, NULL, "F10", "FT10", NULL, "TP10", "P10", "PO10", "I2"};
    for (int i = 0; i < 11; i++) {
        double th = M_PI * 0.1 * i;
        if (i != 5) set(midline[i], 0, R * cos(th), R * sin(th));
        set(coronal[i], -R * cos(th), 0, R * sin(th));
    }
    double rc = R * cos(18 * D2R), rs = R * sin(18 * D2R);
    for (int i = 0; i < 9; i++) {
        double ph = M_PI * 0.1 * (i + 1);
        if (c10l[i]) set(c10l[i], -rc * sin(ph), rc * cos(ph), rs), set(c10r[i], rc * sin(ph), rc * cos(ph), rs);
        if (c0l[i]) set(c0l[i], -R * sin(ph), R * cos(ph), 0), set(c0r[i], R * sin(ph), R * cos(ph), 0);
    }
    static const char *const af[6] = {NULL, "AF3", NULL, NULL, "AF4", NULL};
    static const char *const f[6] = {"F5", "F3", "F1", "F2", "F4", "F6"};
    static const char *const fc[6] = {"FC5", "FC3", "FC1", "FC2", "FC4", "FC6"};
    static const char *const cp[6] = {"CP5", "CP3", "CP1", "CP2", "CP4", "CP6"};
    static const char *const pp[6] = {"P5", "P3", "P1", "P2", "P4", "P6"};
    static const char *const po[6] = {NULL, "PO3", NULL, NULL, "PO4", NULL};
    transverse("AF7", "AFz", "AF8", af);
    transverse("F7", "Fz", "F8", f);
    transverse("FT7", "FCz", "FT8", fc);
    transverse("TP7", "CPz", "TP8", cp);
    transverse("P7", "Pz", "P8", pp);
    transverse("PO7", "POz", "PO8", po);
}

static double dist(const double *a, const double *b)
{
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

int main(void)
{
    /* names: 77, unique, 10-20 a subset, aliases */
    int n = 0;
    while (vp_1010_names[n]) n++;
    VP_CHECK(n == VP_1010_COUNT);
    for (int i = 0; i < n; i++) VP_CHECK(vp_1010_index(vp_1010_names[i]) == i);
    for (int i = 0; vp_1020_names[i]; i++) VP_CHECK(vp_1010_index(vp_1020_names[i]) >= 0);
    VP_CHECK(vp_1010_index("t3") == vp_1010_index("T7"));
    VP_CHECK(vp_1010_index("O10") == vp_1010_index("I2"));
    VP_CHECK(vp_1010_index("C9") < 0 && vp_1010_index("AF1") < 0);

    const double radii[3] = {85, 90, 95}, sigma[3] = {1, 0.01, 1};
    vp_labels v;
    VP_CHECK_OK(vp_phantom_sphere(radii, sigma, NULL, 3, 1.0, &v));
    if (vp_test_failures) VP_TEST_END();
    closed_forms();
    for (int i = 0; i < VP_1010_COUNT; i++) VP_CHECK(have[i]);

    double(*pos)[3] = malloc(sizeof(double[VP_1010_COUNT][3]));
    VP_CHECK_OK(vp_1010_positions(&v, pos));
    /* The scalp is the 0.5 level of a 1 mm staircase: within 0.6 mm of the sphere; positions along an
     * arc inherit the arc's length error (below 1%); transverse arcs also their end points'. */
    double worst = 0;
    const char *worst_name = "";
    for (int i = 0; i < VP_1010_COUNT; i++) {
        double d = dist(pos[i], expect[i]);
        if (d > worst) worst = d, worst_name = vp_1010_names[i];
        if (!(d <= 1.0))
            fprintf(stderr, "%s at (%.2f %.2f %.2f), expected (%.2f %.2f %.2f): %.2f mm off\n", vp_1010_names[i],
                    pos[i][0], pos[i][1], pos[i][2], expect[i][0], expect[i][1], expect[i][2], d);
        VP_CHECK(d <= 1.0);
    }
    printf("10-10 on the 1 mm sphere: worst %s %.2f mm from the closed form\n", worst_name, worst);

    /* the 10-20 names give the same points through every entry */
    for (int i = 0; vp_1020_names[i]; i++) {
        double a[3], b[3];
        VP_CHECK_OK(vp_1020_position(&v, vp_1020_names[i], a));
        VP_CHECK_OK(vp_position_resolve(&v, vp_1020_names[i], b));
        const double *c = pos[vp_1010_index(vp_1020_names[i])];
        VP_CHECK(dist(a, c) < 1e-9 && dist(b, c) < 1e-9);
    }
    double p[3];
    VP_CHECK(vp_1020_position(&v, "FC1", p) == VP_ERR_ARG); /* 10-10 but not 10-20 */
    VP_CHECK_OK(vp_position_resolve(&v, "fc1", p));
    VP_CHECK(dist(p, pos[vp_1010_index("FC1")]) < 1e-9);
    VP_CHECK(vp_position_resolve(&v, "C9", p) == VP_ERR_ARG);
    VP_CHECK_OK(vp_position_resolve(&v, "LPA", p)); /* a landmark by its alias */
    VP_CHECK(dist(p, vp_labels_find_landmark(&v, "preauricular_left")->xyz_mm) < 1e-12);

    /* a measured position stored as a landmark wins over the arcs (also through an alias) */
    double t7[3] = {-90, 1, 30};
    VP_CHECK_OK(vp_labels_set_landmark(&v, "T7", t7));
    VP_CHECK_OK(vp_position_resolve(&v, "T3", p));
    VP_CHECK(dist(p, t7) < 1e-12);
    v.n_landmarks--; /* T7 was added last */

    /* without a vertex: the scalp above the preauricular midpoint, here the true vertex */
    for (int i = 0; i < v.n_landmarks; i++)
        if (strcmp(v.landmarks[i].name, "vertex") == 0) v.landmarks[i] = v.landmarks[--v.n_landmarks];
    VP_CHECK(vp_labels_find_landmark(&v, "vertex") == NULL);
    double(*pos2)[3] = malloc(sizeof(double[VP_1010_COUNT][3]));
    VP_CHECK_OK(vp_1010_positions(&v, pos2));
    for (int i = 0; i < VP_1010_COUNT; i++) VP_CHECK(dist(pos[i], pos2[i]) < 0.05);
    /* and without the nasion, none */
    for (int i = 0; i < v.n_landmarks; i++)
        if (strcmp(v.landmarks[i].name, "nasion") == 0) v.landmarks[i] = v.landmarks[--v.n_landmarks];
    VP_CHECK(vp_1010_positions(&v, pos2) == VP_ERR_ARG);
    VP_CHECK(strstr(vp_error_message(), "nasion") != NULL);

    /* nearest skin point: against a brute-force search over the same faces */
    vp_skin s;
    VP_CHECK_OK(vp_skin_build(&v, &s));
    srand(7);
    for (int q = 0; q < 200; q++) {
        double x[3], got[3], best = 1e300;
        for (int a = 0; a < 3; a++) x[a] = (rand() / (double)RAND_MAX - 0.5) * 300;
        double d = vp_skin_nearest(&s, x, got);
        for (size_t f = 0; f < s.n; f++) {
            double e = sqrt((s.face[f][0] - x[0]) * (s.face[f][0] - x[0]) + (s.face[f][1] - x[1]) * (s.face[f][1] - x[1]) +
                            (s.face[f][2] - x[2]) * (s.face[f][2] - x[2]));
            if (e < best) best = e;
        }
        VP_CHECK_NEAR(d, best, 1e-9);
        /* the faces lie on the sphere's staircase: the distance to the 95 mm sphere, within a voxel */
        double r = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
        VP_CHECK_NEAR(d, fabs(r - R), 1.0);
    }
    vp_skin_free(&s);
    free(pos), free(pos2);
    vp_labels_free(&v);
    VP_TEST_END();
}
