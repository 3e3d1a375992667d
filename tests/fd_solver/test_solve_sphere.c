/* The analytic sphere cases of SimNIBS's validation, through the whole application layer
 * (sphere phantom labels, 10 mm disc electrodes projected onto the staircase skin, --bc current
 * with --pad-thickness 0, fields at voxel centres): E in the brain against the Legendre-series
 * reference of tests/fd_solver/sphere_ref.h, RDM < 0.1 and MAG < ln(1.1) at 1 mm.
 *   3shell: radii 85/90/95 mm, sigma 1/0.01/1, discs at (0,0,+95) and (0,0,-95);
 *   4thin: brain 78, CSF 81, skull 87, scalp 92 mm, sigma 0.275/1.654/0.010/0.465 (same discs);
 *   4shell: brain 82, CSF 85 (3 mm), skull 90, scalp 95 mm, sigma 0.33/1.79/0.01/0.43, discs
 *           at C3-like and Fp2-like directions (not on a common axis);
 *   4head: brain 75, CSF 78, skull 84.5, fat 88 mm, sigma 0.0275/2.0/0.0756/0.0377 (the head
 *           phantom's), the 4shell discs.
 * Run as `test_solve_sphere CASE RES_MM [harmonic|subvoxel|default [check]]`: prints RDM and MAG
 * (one row of the convergence table) and, with `check`, asserts the limits (ctest, the default
 * face scheme): every case RDM < 0.1 and MAG < ln(1.1) (SimNIBS's acceptance), and 4thin, the
 * resolution issue's case, and 4head, its thin CSF 73 times the brain's conductivity, those at
 * 2 mm and RDM <= 0.025, MAG <= 0.04 at 1 mm or finer (4head at 1 mm: RDM 0.027, MAG 0.046
 * while the moved tangential deficits took the tensor share 1 - n_a^2 only);
 * `test_solve_sphere CASE RES_MM compare` runs both schemes (the rows of
 * bench/solve_sphere/run.sh) and asserts that the sub-voxel faces lower both errors;
 * `test_solve_sphere CASE RES_MM mesh [check]` solves the phantom, the case's spheres as
 * icospheres voxelized with their level sets (vp_voxelize_meshes_geometry) and the same without
 * them, and with `check` asserts that the level sets lower both errors against the labels only
 * and come near the phantom's (MESH_RDM_NEAR, MESH_MAG_NEAR). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sphere_ref.h"
#include "vp_log.h"
#include "vp_phantom.h"
#include "vp_solve.h"
#include "vp_test.h"
#include "vp_test_icosphere.h"
#include "vp_voxelize.h"

typedef struct {
    const char *name;
    int n;
    double radii_mm[4], sigma[4];
    double dir[2][3];
} sphere_case;

static const sphere_case CASES[] = {
    {"3shell", 3, {85, 90, 95}, {1, 0.01, 1}, {{0, 0, 1}, {0, 0, -1}}},
    {"4shell", 4, {82, 85, 90, 95}, {0.33, 1.79, 0.01, 0.43}, {{-0.6, 0, 0.8}, {0.31, 0.95, 0}}},
    /* the thin-layer case of the resolution issue: a 3 mm CSF and a 5 mm scalp over a 6 mm skull */
    {"4thin", 4, {78, 81, 87, 92}, {0.275, 1.654, 0.010, 0.465}, {{-0.6, 0, 0.8}, {0.31, 0.95, 0}}},
    /* the head phantom's layers and conductivities (Table 5.1: brain as grey matter, a 3 mm CSF
     * 73 times as conductive, 6.5 mm of skull, 3.5 mm of fat; no skin): the error of its region
     * averages at coarse resolution (docs/validation.md); not a ctest case */
    {"4head", 4, {75, 78, 84.5, 88}, {0.0275, 2.0, 0.0756, 0.0377}, {{-0.6, 0, 0.8}, {0.31, 0.95, 0}}},
};

#define DISC_MM 10.0
#define MAX_POINTS 400000
/* mesh: the level sets of icospheres within 0.03 mm of the spheres against the phantom's exact
 * fields, at 2 mm: RDM within 0.0031 and MAG within 0.0090 in the four cases (4head's thin CSF,
 * 73 times the brain's conductivity, the most sensitive), so these hold with room */
#define MESH_RDM_NEAR 0.01
#define MESH_MAG_NEAR 0.015

/* The phantom's volume with labels and level sets voxelized from icospheres of its radii (level
 * 5: chord error below 0.03 mm) on its own grid (with_ls 0: the labels only). */
static int mesh_volume(const sphere_case *sc, int with_ls, vp_labels *v)
{
    vp_mesh m[4];
    vp_vox_input in[4];
    const double o[3] = {0, 0, 0};
    for (int i = 0; i < sc->n; i++) {
        icosphere(&m[i], sc->radii_mm[i], o, 5);
        in[i] = (vp_vox_input){&m[i], (uint16_t)(i + 1), v->tissues.rows[i].priority, "icosphere", v->tissues.rows[i].name};
    }
    vp_geometry *geo = NULL;
    vp_status st = vp_voxelize_meshes_geometry(in, sc->n, &v->grid, v->labels, with_ls ? &geo : NULL);
    for (int i = 0; i < sc->n; i++) vp_mesh_free(&m[i]);
    vp_labels_set_geometry(v, geo);
    if (st) fprintf(stderr, "voxelize: %s\n", vp_error_message());
    return st ? -1 : 0;
}

/* source 0: the phantom; 1: voxelized icospheres with level sets; 2: their labels only */
static int run_case(const sphere_case *sc, double res, int source, vp_face_scheme faces, double *rdm, double *mag,
                    double *ratio, int *iters, size_t *npts, double *secs)
{
    vp_labels v;
    if (vp_phantom_sphere(sc->radii_mm, sc->sigma, NULL, sc->n, res, &v)) {
        fprintf(stderr, "phantom: %s\n", vp_error_message());
        return -1;
    }
    if (source && mesh_volume(sc, source == 1, &v)) {
        vp_labels_free(&v);
        return -1;
    }
    vp_solve_config c;
    vp_solve_config_default(&c);
    c.bc = VP_BC_CURRENT;
    c.faces = faces;
    c.solve.tol = 1e-9;
    c.solve.max_iter = 400;
    c.n_el = 2;
    c.el = calloc(2, sizeof *c.el);
    const double I = 1e-3, R = sc->radii_mm[sc->n - 1];
    vp_sphere_electrode ref[2];
    for (int e = 0; e < 2; e++) {
        vp_electrode_spec_default(&c.el[e]);
        double d[3], nd = 0;
        for (int a = 0; a < 3; a++) nd += sc->dir[e][a] * sc->dir[e][a];
        for (int a = 0; a < 3; a++) d[a] = sc->dir[e][a] / sqrt(nd);
        snprintf(c.el[e].name, sizeof c.el[e].name, "e%d", e);
        snprintf(c.el[e].position, sizeof c.el[e].position, "%.6f,%.6f,%.6f", R * d[0], R * d[1], R * d[2]);
        c.el[e].current_A = e == 0 ? I : -I;
        c.el[e].pad.shape = VP_PAD_DISC;
        c.el[e].pad.size_mm[0] = c.el[e].pad.size_mm[1] = DISC_MM;
        c.el[e].pad.thickness_mm = 0;
        memcpy(ref[e].dir, d, sizeof d);
        ref[e].cap_radius = 0.5 * DISC_MM * 1e-3;
        ref[e].current = c.el[e].current_A;
    }
    double t0 = vp_time_now();
    vp_solution sol;
    vp_status st = vp_solve_run(&v, &c, &sol);
    *secs = vp_time_now() - t0;
    vp_solve_config_free(&c);
    if (st) {
        fprintf(stderr, "solve: %s\n", vp_error_message());
        vp_labels_free(&v);
        return -1;
    }
    *iters = sol.stats.iterations;
    vp_sphere s;
    double rs[4], sg[4];
    for (int i = 0; i < sc->n; i++) rs[i] = sc->radii_mm[i] * 1e-3, sg[i] = sc->sigma[i];
    if (vp_sphere_init(&s, sc->n, rs, sg, 0)) {
        fprintf(stderr, "sphere reference: bad model\n");
        return -1;
    }
    /* brain voxels (tissue id 1), every stride-th along each axis to bound the reference's cost */
    const vp_grid *g = &sol.dom.grid;
    size_t nb = 0, n = vp_grid_count(g);
    for (size_t i = 0; i < n; i++) nb += sol.dom.labels[i] == 1 && isfinite(vp_solution_phi(&sol, i));
    int stride = 1;
    while (nb / ((size_t)stride * stride * stride) > MAX_POINTS) stride++;
    double *E = malloc(sizeof(double) * 3 * (nb + 1)), *Er = malloc(sizeof(double) * 3 * (nb + 1));
    float *Jrow = malloc(6 * (size_t)g->nx * sizeof *Jrow), *Erow = Jrow + 3 * (size_t)g->nx;
    vp_field_rows *fr;
    VP_CHECK_OK(vp_field_rows_init(&sol, &fr));
    size_t m = 0;
    for (int k = 0; k < g->nz; k += stride)
        for (int j = 0; j < g->ny; j += stride) {
            vp_field_rows_get(fr, j, k, 0, g->nx, Jrow, Erow);
            for (int i = 0; i < g->nx; i += stride) {
                size_t cc = vp_grid_index(g, i, j, k);
                if (sol.dom.labels[cc] != 1 || !isfinite(Erow[3 * i])) continue;
                double x[3], p[3], phi;
                vp_grid_to_world(g, i, j, k, x);
                for (int a = 0; a < 3; a++) p[a] = x[a] * 1e-3, E[3 * m + a] = Erow[3 * i + a];
                vp_sphere_eval(&s, ref, 2, p, &phi, Er + 3 * m);
                m++;
            }
        }
    vp_field_rows_free(fr);
    free(Jrow);
    *rdm = vp_sphere_rdm(E, Er, m);
    *mag = vp_sphere_mag(E, Er, m);
    double ne = 0, nr = 0;
    for (size_t q = 0; q < 3 * m; q++) ne += E[q] * E[q], nr += Er[q] * Er[q];
    *ratio = sqrt(ne / nr);
    *npts = m;
    free(E), free(Er);
    vp_sphere_free(&s);
    vp_solution_free(&sol);
    vp_labels_free(&v);
    return 0;
}

static int parse_scheme(const char *s, vp_face_scheme *f)
{
    if (strcmp(s, "harmonic") == 0) *f = VP_FACES_HARMONIC;
    else if (strcmp(s, "subvoxel") == 0) *f = VP_FACES_SUBVOXEL;
    else if (strcmp(s, "default") == 0) *f = VP_FACES_DEFAULT;
    else return -1;
    return 0;
}

/* `mesh`: the phantom, the icospheres voxelized with level sets and their labels only, all with
 * the default faces; with check, the level sets must beat the labels on both errors and come
 * within `near` of the phantom's (RDM and MAG differences). */
static int mesh_rows(const sphere_case *sc, double res, int check)
{
    static const char *const what[3] = {"phantom", "mesh level sets", "mesh labels only"};
    double rdm[3], mag[3], ratio[3], secs;
    int it;
    size_t np;
    for (int src = 0; src < 3; src++) {
        VP_CHECK(run_case(sc, res, src, VP_FACES_DEFAULT, &rdm[src], &mag[src], &ratio[src], &it, &np, &secs) == 0);
        printf("%s %g mm %s: RDM %.4f MAG %.4f, ||E|| %.3f x the reference's (%zu brain voxels, %d iterations, %.1f s)\n",
               sc->name, res, what[src], rdm[src], mag[src], ratio[src], np, it, secs);
    }
    if (check) {
        VP_CHECK(rdm[1] < rdm[2]);
        VP_CHECK(mag[1] < mag[2]);
        VP_CHECK_NEAR(rdm[1], rdm[0], MESH_RDM_NEAR);
        VP_CHECK_NEAR(mag[1], mag[0], MESH_MAG_NEAR);
    }
    VP_TEST_END();
}

int main(int argc, char **argv)
{
    vp_log_set_level(VP_LOG_WARN);
    vp_face_scheme faces = VP_FACES_DEFAULT;
    const int mesh = argc > 3 && strcmp(argv[3], "mesh") == 0;
    if (argc < 3 || (argc > 3 && !mesh && strcmp(argv[3], "compare") != 0 && parse_scheme(argv[3], &faces))) {
        fprintf(stderr, "usage: %s 3shell|4shell|4thin|4head RES_MM [harmonic|subvoxel|default [check] | compare | mesh [check]]\n",
                argv[0]);
        return 2;
    }
    const int compare = argc > 3 && strcmp(argv[3], "compare") == 0;
    const int check = argc > 4 && strcmp(argv[4], "check") == 0;
    for (size_t i = 0; i < sizeof CASES / sizeof CASES[0]; i++) {
        if (strcmp(argv[1], CASES[i].name) != 0) continue;
        if (mesh) return mesh_rows(&CASES[i], atof(argv[2]), check);
        const vp_face_scheme run[2] = {compare ? VP_FACES_HARMONIC : faces, VP_FACES_SUBVOXEL};
        double rdm[2] = {1, 1}, mag[2] = {1, 1}, ratio[2] = {1, 1};
        for (int r = 0; r < 1 + compare; r++) {
            double secs = 0;
            int it = 0;
            size_t np = 0;
            VP_CHECK(run_case(&CASES[i], atof(argv[2]), 0, run[r], &rdm[r], &mag[r], &ratio[r], &it, &np, &secs) == 0);
            printf("%s %s mm %s: RDM %.4f MAG %.4f, ||E|| %.3f x the reference's (%zu brain voxels, %d iterations, %.1f s)\n",
                   argv[1], argv[2], run[r] == VP_FACES_SUBVOXEL ? "subvoxel" : "harmonic", rdm[r], mag[r], ratio[r], np, it,
                   secs);
            VP_CHECK(np > 1000);
        }
        if (check) {
            VP_CHECK(rdm[0] < 0.1);
            VP_CHECK(mag[0] < log(1.1));
            if ((strcmp(argv[1], "4thin") == 0 || strcmp(argv[1], "4head") == 0) && atof(argv[2]) <= 1.0) {
                VP_CHECK(rdm[0] <= 0.025);
                VP_CHECK(mag[0] <= 0.04);
            }
        }
        if (compare) { /* the sub-voxel interfaces must lower both errors */
            VP_CHECK(rdm[1] < rdm[0]);
            VP_CHECK(mag[1] < mag[0]);
        }
        VP_TEST_END();
    }
    fprintf(stderr, "unknown case %s\n", argv[1]);
    return 2;
}
