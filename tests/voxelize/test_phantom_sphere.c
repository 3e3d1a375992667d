/* Concentric-sphere phantom: shell volumes against the exact 4/3 pi (r2^3 - r1^3), the symmetric
 * grid, default and given names, landmarks on the outer sphere, and refused arguments. */
#include <string.h>

#include "vp_phantom.h"
#include "vp_test.h"

static double shell_mm3(const vp_labels *v, uint16_t id)
{
    size_t n = vp_grid_count(&v->grid), c = 0;
    for (size_t i = 0; i < n; i++) c += v->labels[i] == id;
    return (double)c * vp_grid_voxel_mm3(&v->grid);
}

static void check_shells(const double *r, int n, double res)
{
    static const double sig[4] = {0.33, 1.79, 0.0042, 0.43};
    vp_labels v;
    VP_CHECK_OK(vp_phantom_sphere(r, sig, NULL, n, res, &v));
    if (!v.labels) return;
    double r_in = 0;
    for (int i = 0; i < n; i++) {
        double exact = 4.0 / 3.0 * M_PI * (r[i] * r[i] * r[i] - r_in * r_in * r_in);
        VP_CHECK_REL(shell_mm3(&v, (uint16_t)(i + 1)), exact, 0.01);
        VP_CHECK_NEAR(v.tissues.rows[i].sigma, sig[i], 0);
        r_in = r[i];
    }
    const vp_grid *g = &v.grid;
    /* Symmetric about the origin, no voxel centre on the axes planes. */
    for (int a = 0; a < 3; a++) {
        int nn = a == 0 ? g->nx : a == 1 ? g->ny : g->nz;
        VP_CHECK_NEAR(g->origin_mm[a], -(nn - 1) * res / 2, 1e-9);
        VP_CHECK(nn % 2 == 0);
    }
    /* Mirror symmetry in x and an empty border. */
    int asym = 0, border = 0;
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++)
            for (int i = 0; i < g->nx; i++) {
                uint16_t l = v.labels[vp_grid_index(g, i, j, k)];
                asym += l != v.labels[vp_grid_index(g, g->nx - 1 - i, j, k)];
                if (i == 0 || j == 0 || k == 0 || i == g->nx - 1 || j == g->ny - 1 || k == g->nz - 1) border += l != 0;
            }
    VP_CHECK(asym == 0);
    VP_CHECK(border == 0);
    const vp_landmark *vx = vp_labels_find_landmark(&v, "vertex");
    const vp_landmark *pl = vp_labels_find_landmark(&v, "preauricular_left");
    const vp_landmark *na = vp_labels_find_landmark(&v, "nasion");
    VP_CHECK(vx && pl && na && vp_labels_find_landmark(&v, "inion") && vp_labels_find_landmark(&v, "preauricular_right"));
    if (vx && pl && na) {
        VP_CHECK_NEAR(vx->xyz_mm[2], r[n - 1], 1e-9);
        VP_CHECK_NEAR(pl->xyz_mm[0], -r[n - 1], 1e-9);
        VP_CHECK_NEAR(na->xyz_mm[1], r[n - 1], 1e-9);
    }
    if (n == 3) {
        VP_CHECK(strcmp(v.tissues.rows[0].name, "brain") == 0 && strcmp(v.tissues.rows[2].name, "scalp") == 0);
    } else if (n == 4) {
        VP_CHECK(strcmp(v.tissues.rows[1].name, "csf") == 0);
    }
    vp_labels_free(&v);
}

int main(void)
{
    const double three[3] = {85, 90, 95}, four[4] = {80, 82, 87, 92};
    check_shells(three, 3, 1.0);
    check_shells(four, 4, 1.0);

    /* Given names, five shells, a resolution that does not divide the radii. */
    const double five[5] = {20, 30, 40, 45, 50}, sig5[5] = {1, 2, 3, 4, 5};
    const char *names[5] = {"a", "b", "c", "d", "e"};
    vp_labels v;
    VP_CHECK_OK(vp_phantom_sphere(five, sig5, names, 5, 0.7, &v));
    if (v.labels) {
        VP_CHECK(v.tissues.n == 5 && strcmp(v.tissues.rows[4].name, "e") == 0);
        VP_CHECK_REL(shell_mm3(&v, 5), 4.0 / 3.0 * M_PI * (50.0 * 50 * 50 - 45.0 * 45 * 45), 0.01);
        vp_labels_free(&v);
    }
    VP_CHECK_OK(vp_phantom_sphere(five, sig5, NULL, 5, 2.0, &v));
    if (v.labels) {
        VP_CHECK(strcmp(v.tissues.rows[0].name, "shell1") == 0);
        vp_labels_free(&v);
    }

    /* Refused: resolution <= 0 or too fine for memory, radii out of order, bad conductivity. */
    const double bad_r[3] = {85, 80, 95}, bad_s[3] = {1, -1, 1};
    VP_CHECK(vp_phantom_sphere(three, sig5, NULL, 3, 0.0, &v) == VP_ERR_ARG && v.labels == NULL);
    VP_CHECK(vp_phantom_sphere(three, sig5, NULL, 3, -1.0, &v) == VP_ERR_ARG && v.labels == NULL);
    VP_CHECK(vp_phantom_sphere(three, sig5, NULL, 3, NAN, &v) == VP_ERR_ARG && v.labels == NULL);
    VP_CHECK(vp_phantom_sphere(three, sig5, NULL, 3, 0.005, &v) == VP_ERR_MEM && v.labels == NULL);
    VP_CHECK(strstr(vp_error_message(), "too large for memory") != NULL);
    VP_CHECK(vp_phantom_sphere(bad_r, sig5, NULL, 3, 1.0, &v) == VP_ERR_ARG && v.labels == NULL);
    VP_CHECK(vp_phantom_sphere(three, bad_s, NULL, 3, 1.0, &v) == VP_ERR_ARG && v.labels == NULL);
    VP_CHECK(vp_phantom_sphere(three, sig5, NULL, 0, 1.0, &v) == VP_ERR_ARG && v.labels == NULL);
    VP_TEST_END();
}
