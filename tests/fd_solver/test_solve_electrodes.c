/* 10-20 positions and pads on the 1 mm 3-shell sphere (radius 95 mm), where the proportional arcs
 * have closed forms: Cz at the vertex, C3 at 54 degrees from the left preauricular point on the
 * coronal circle, Fpz 18 degrees above the nasion, Fp1 18 degrees round the circle at the 10% level;
 * pads: projected contact area equals the footprint area, pad volume = area x thickness, the
 * footprint turned by the pad angle, overlap and off-body errors. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "vp_electrode.h"
#include "vp_phantom.h"
#include "vp_test.h"

#define R 95.0
#define D2R (M_PI / 180)

static void check_pos(const vp_labels *v, const char *name, double x, double y, double z, double tol)
{
    double p[3] = {0, 0, 0};
    VP_CHECK_OK(vp_position_resolve(v, name, p));
    double d = sqrt((p[0] - x) * (p[0] - x) + (p[1] - y) * (p[1] - y) + (p[2] - z) * (p[2] - z));
    if (!(d <= tol))
        fprintf(stderr, "%s at (%.2f %.2f %.2f), expected (%.2f %.2f %.2f): %.2f mm off\n", name, p[0], p[1], p[2], x, y, z, d);
    VP_CHECK(d <= tol);
}

static void check_mirror(const vp_labels *v, const char *a, const char *b)
{
    double p[3], q[3];
    VP_CHECK_OK(vp_position_resolve(v, a, p));
    VP_CHECK_OK(vp_position_resolve(v, b, q));
    VP_CHECK_NEAR(p[0], -q[0], 0.6);
    VP_CHECK_NEAR(p[1], q[1], 0.6);
    VP_CHECK_NEAR(p[2], q[2], 0.6);
    VP_CHECK_NEAR(sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]), R, 1.0);
}

/* Contact area projected onto the pad plane: the staircase faces cover the footprint once. */
static double projected_area_mm2(const vp_domain *d, const vp_pad *p)
{
    double a = 0;
    for (size_t i = 0; i < p->n_contact; i++) {
        int ax = p->contact[i].axis;
        a += vp_face_area_m2(&d->grid, ax) * 1e6 * fabs(p->normal[ax]);
    }
    return a;
}

int main(void)
{
    const double radii[3] = {85, 90, 95}, sigma[3] = {1, 0.01, 1};
    vp_labels v;
    VP_CHECK_OK(vp_phantom_sphere(radii, sigma, NULL, 3, 1.0, &v));
    if (vp_test_failures) VP_TEST_END();

    /* positions: tolerance 1 mm (the scalp is the 0.5 level of a 1 mm staircase) */
    check_pos(&v, "Cz", 0, 0, R, 1.0);
    check_pos(&v, "c3", -R * cos(54 * D2R), 0, R * sin(54 * D2R), 1.0);
    check_pos(&v, "T7", -R * cos(18 * D2R), 0, R * sin(18 * D2R), 1.0);
    check_pos(&v, "Fpz", 0, R * cos(18 * D2R), R * sin(18 * D2R), 1.0);
    check_pos(&v, "Oz", 0, -R * cos(18 * D2R), R * sin(18 * D2R), 1.0);
    check_pos(&v, "Pz", 0, -R * cos(54 * D2R), R * sin(54 * D2R), 1.0);
    double rc = R * cos(18 * D2R), rs = R * sin(18 * D2R);
    check_pos(&v, "Fp1", -rc * sin(18 * D2R), rc * cos(18 * D2R), rs, 1.0);
    check_pos(&v, "F8", rc * sin(54 * D2R), rc * cos(54 * D2R), rs, 1.0);
    check_pos(&v, "T3", -R * cos(18 * D2R), 0, R * sin(18 * D2R), 1.0); /* old name of T7 */
    check_pos(&v, "Nz", 0, R, 0, 1.0);
    check_pos(&v, "vertex", 0, 0, R, 1e-9);
    check_pos(&v, "10,-20,30.5", 10, -20, 30.5, 1e-12);
    check_mirror(&v, "F3", "F4");
    check_mirror(&v, "P3", "P4");
    check_mirror(&v, "O1", "O2");
    check_mirror(&v, "C3", "C4");
    double f3[3], f7[3], fz[3];
    VP_CHECK_OK(vp_position_resolve(&v, "F3", f3));
    VP_CHECK_OK(vp_position_resolve(&v, "F7", f7));
    VP_CHECK_OK(vp_position_resolve(&v, "Fz", fz));
    VP_CHECK(f3[0] < -10 && f3[0] > f7[0] + 10); /* between F7 and Fz */
    double p[3];
    VP_CHECK(vp_position_resolve(&v, "C9", p) == VP_ERR_ARG);
    VP_CHECK(strstr(vp_error_message(), "C9") != NULL);
    VP_CHECK(vp_position_resolve(&v, "1,2", p) == VP_ERR_ARG);

    /* pads */
    float *sig = calloc(65536, sizeof(float));
    sig[1] = 1, sig[2] = 0.01f, sig[3] = 1, sig[4] = 2;
    vp_pad_spec rect = {VP_PAD_RECT, {50, 50}, 3, 0};
    vp_domain d;
    VP_CHECK_OK(vp_domain_build(&v, vp_pad_margin(&v.grid, 3), 4, &d));
    double c3[3], fp2[3];
    VP_CHECK_OK(vp_position_resolve(&v, "C3", c3));
    VP_CHECK_OK(vp_position_resolve(&v, "Fp2", fp2));
    vp_pad a, b, x;
    VP_CHECK_OK(vp_pad_build(&d, sig, 0, "anode", c3, &rect, &a));
    VP_CHECK_REL(projected_area_mm2(&d, &a), 2500, 0.03);
    /* pad volume ~ area x thickness (x (1 + T/R) for the convex sphere) */
    VP_CHECK_REL(a.n_pad * 1.0, 2500 * 3 * (1 + 3 / R), 0.08);
    for (size_t i = 0; i < a.n_pad; i++) VP_CHECK(d.labels[a.pad[i]] == 4);
    size_t bad = 0;
    for (size_t i = 0; i < a.n_outer; i++) bad += d.labels[a.outer[i].cell] != 4;
    VP_CHECK(bad == 0);
    VP_CHECK(a.n_outer > 2000);
    /* the normal at C3 points away from the centre */
    double nr = (a.normal[0] * c3[0] + a.normal[1] * c3[1] + a.normal[2] * c3[2]) / R;
    VP_CHECK(nr > 0.99);
    VP_CHECK_OK(vp_pad_build(&d, sig, 1, "cathode", fp2, &rect, &b));
    /* a third pad 20 mm from C3 overlaps the first */
    double near[3] = {c3[0], c3[1] + 20, c3[2]};
    VP_CHECK(vp_pad_build(&d, sig, 2, "extra", near, &rect, &x) == VP_ERR_ARG);
    VP_CHECK(strstr(vp_error_message(), "overlaps") != NULL);
    double off[3] = {0, 0, 200}; /* beyond the grid: said so (off the body is for points inside it) */
    VP_CHECK(vp_pad_build(&d, sig, 2, "extra", off, &rect, &x) == VP_ERR_ARG);
    VP_CHECK(strstr(vp_error_message(), "outside the grid") != NULL);
    /* a 20 mm disc without thickness at the south pole: contact only, area of the disc */
    vp_pad_spec disc = {VP_PAD_DISC, {20, 20}, 0, 0};
    double sp[3] = {0, 0, -95};
    VP_CHECK_OK(vp_pad_build(&d, sig, 2, "disc", sp, &disc, &x));
    VP_CHECK(x.n_pad == 0 && x.outer == x.contact);
    VP_CHECK_REL(projected_area_mm2(&d, &x), M_PI * 100, 0.08);
    VP_CHECK_REL(x.area_m2, M_PI * 1e-4, 1e-12);
    VP_CHECK_NEAR(x.normal[2], -1, 1e-3);
    /* --pad-angle: a 60 x 16 mm rectangle at the vertex lies along t1 (anterior there); turned by
     * 90 degrees it lies along x */
    for (int turn = 0; turn < 2; turn++) {
        vp_pad_spec r2 = {VP_PAD_RECT, {60, 16}, 0, turn ? 90 : 0};
        double top[3] = {0, 0, 95};
        vp_pad y;
        VP_CHECK_OK(vp_pad_build(&d, sig, 3 + turn, "strip", top, &r2, &y));
        double lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9};
        for (size_t i = 0; i < y.n_contact; i++) {
            double w[3];
            size_t cc = y.contact[i].cell;
            vp_grid_to_world(&d.grid, (double)(cc % d.grid.nx), (double)((cc / d.grid.nx) % d.grid.ny),
                             (double)(cc / ((size_t)d.grid.nx * d.grid.ny)), w);
            for (int q = 0; q < 2; q++) lo[q] = fmin(lo[q], w[q]), hi[q] = fmax(hi[q], w[q]);
        }
        double ext_x = hi[0] - lo[0], ext_y = hi[1] - lo[1];
        VP_CHECK(turn ? (ext_x > 55 && ext_y < 17) : (ext_y > 55 && ext_x < 17));
        /* release the cells so that the turned strip can take the same place */
        for (size_t i = 0; i < y.n_contact; i++) d.owner[y.contact[i].cell] = 0;
        vp_pad_free(&y);
    }
    vp_pad_free(&a), vp_pad_free(&b), vp_pad_free(&x);
    vp_domain_free(&d);
    free(sig);
    vp_labels_free(&v);
    VP_TEST_END();
}
