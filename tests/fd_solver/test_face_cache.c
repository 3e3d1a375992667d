/* The face cache (fd_solver/face_cache.c) against composing afresh, on the resolution issue's
 * 4-shell sphere at 2 mm (oblique interfaces everywhere, a thin CSF over a resistive skull, the
 * body surface: every kind of moved tangential conductance):
 *   - every face between two conducting cells: the cached composition gives the same
 *     conductance and the same sigma dg/dsigma split, bit for bit, for the phantom's
 *     conductivities, CSF +20% and an order of the conductivities turned round (CSF below
 *     brain, so that the moved conductances change sides), and some faces do receive;
 *   - the solver's --check-sensitivity re-solves (the cached faces with one conductivity
 *     changed) give the V0 of a fresh solve of a phantom made with that conductivity. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_face_geom.h"
#include "vp_log.h"
#include "vp_phantom.h"
#include "vp_solve.h"
#include "vp_test.h"

static const double RADII[4] = {78, 81, 87, 92}, SIGMA[4] = {0.275, 1.654, 0.010, 0.465};
static const double DIR[2][3] = {{-0.6, 0, 0.8}, {0.31, 0.95, 0}};
#define RES_MM 2.0

static void config(vp_solve_config *c, int sensitivity)
{
    vp_solve_config_default(c);
    c->bc = VP_BC_CURRENT;
    c->faces = VP_FACES_SUBVOXEL;
    c->solve.tol = 1e-10;
    c->solve.max_iter = 400;
    c->check_sensitivity = sensitivity;
    c->n_el = 2;
    c->el = calloc(2, sizeof *c->el);
    for (int e = 0; e < 2; e++) {
        vp_electrode_spec_default(&c->el[e]);
        double nd = sqrt(DIR[e][0] * DIR[e][0] + DIR[e][1] * DIR[e][1] + DIR[e][2] * DIR[e][2]), R = RADII[3] / nd;
        snprintf(c->el[e].name, sizeof c->el[e].name, "e%d", e);
        snprintf(c->el[e].position, sizeof c->el[e].position, "%.6f,%.6f,%.6f", R * DIR[e][0], R * DIR[e][1], R * DIR[e][2]);
        c->el[e].current_A = e == 0 ? 1e-3 : -1e-3;
        c->el[e].pad.shape = VP_PAD_DISC;
        c->el[e].pad.size_mm[0] = c->el[e].pad.size_mm[1] = 10;
        c->el[e].pad.thickness_mm = 0;
    }
}

/* V0 of the phantom with conductivities sigma (into *v), solved into *sol (which points into v,
 * and its face cache into itself: solve where both stay) */
static double solve_v0(const double *sigma, int sensitivity, vp_labels *v, vp_solution *sol)
{
    VP_CHECK_OK(vp_phantom_sphere(RADII, sigma, NULL, 4, RES_MM, v));
    vp_solve_config c;
    config(&c, sensitivity);
    VP_CHECK_OK(vp_solve_run(v, &c, sol));
    vp_solve_config_free(&c);
    return sol->V0;
}

/* Faces of row (j,k) whose row-wise g (vp_face_geom_face_row, all at once; fresh[a][i], NAN where
 * no face) or whose vp_face_row_get walked backwards differ from vp_face_cache_get. */
static size_t compare_row(const vp_face_geom *fa, int nx, int j, int k, float *const fresh[3], uint8_t *want)
{
    for (int i = 0; i < nx; i++) {
        want[i] = 0;
        for (int a = 0; a < 3; a++) want[i] |= (uint8_t)((isnan(fresh[a][i]) ? 0 : 1) << a);
    }
    float *row[3];
    for (int a = 0; a < 3; a++) row[a] = calloc((size_t)nx, sizeof *row[a]);
    vp_face_geom_face_row(fa, 0, nx, j, k, want, row);
    size_t bad = 0;
    for (int a = 0; a < 3; a++)
        for (int i = 0; i < nx; i++) bad += (want[i] >> a & 1) && row[a][i] != fresh[a][i];
    vp_face_row r;
    vp_face_geom_row(fa, j, k, &r);
    for (int a = 0; a < 3; a++)
        for (int i = nx - 1; i >= 0; i--) {
            vp_face_comp ca, cb;
            uint16_t t = 0;
            const int got = vp_face_row_get(&r, i, a, &t, &ca);
            if (got == 1) vp_face_comp_one(&ca, t);
            const int want_got = vp_face_cache_get(fa->cache, i, j, k, a, &cb);
            bad += (got != 0) != want_got ||
                   (got && vp_face_geom_g(fa, a, &ca, fa->sigma_of_id) != vp_face_geom_g(fa, a, &cb, fa->sigma_of_id));
        }
    for (int a = 0; a < 3; a++) free(row[a]);
    return bad;
}

/* Faces whose cached and fresh compositions disagree for conductivities sig (as one face at a
 * time, and through a row of the cache, vp_face_row); *recv counts those that receive a moved
 * conductance. */
static size_t compare_faces(const vp_solution *sol, const float *sig, size_t *recv)
{
    vp_face_geom fa, fb;
    vp_face_geom_init(&fa, sol->geo, &sol->dom, sig);
    vp_face_geom_use_cache(&fa, sol->face_cache);
    vp_face_geom_init(&fb, sol->geo, &sol->dom, sig);
    VP_CHECK(fa.cache != NULL && fb.cache == NULL);
    const vp_grid *g = &sol->dom.grid;
    size_t bad = 0, nr = 0;
    float *fresh[3];
    for (int a = 0; a < 3; a++) fresh[a] = malloc((size_t)g->nx * sizeof *fresh[a]);
    uint8_t *want = malloc((size_t)g->nx);
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++) {
            vp_face_row fr;
            vp_face_geom_row(&fa, j, k, &fr);
            for (int a = 0; a < 3; a++)
                for (int i = 0; i < g->nx; i++) fresh[a][i] = NAN;
            for (int i = 0; i < g->nx; i++) {
                if (!(sig[sol->dom.labels[vp_grid_index(g, i, j, k)]] > 0)) continue;
                for (int a = 0; a < 3; a++) {
                    int n[3] = {i, j, k};
                    n[a]++;
                    if (n[0] >= g->nx || n[1] >= g->ny || n[2] >= g->nz ||
                        !(sig[sol->dom.labels[vp_grid_index(g, n[0], n[1], n[2])]] > 0))
                        continue;
                    vp_face_comp ca, cb;
                    vp_face_geom_compose(&fa, i, j, k, a, &ca);
                    vp_face_geom_compose(&fb, i, j, k, a, &cb);
                    const double ga = vp_face_geom_g(&fa, a, &ca, sig), gb = vp_face_geom_g(&fb, a, &cb, sig);
                    vp_face_comp own = cb;
                    own.nd = own.nl = 0;
                    nr += gb != vp_face_geom_g(&fb, a, &own, sig);
                    uint16_t ta[VP_GEOM_MAX_PIECES], tb[VP_GEOM_MAX_PIECES];
                    double sa[VP_GEOM_MAX_PIECES], sb[VP_GEOM_MAX_PIECES];
                    const int na = vp_face_geom_sdg(&fa, a, &ca, ta, sa), nb = vp_face_geom_sdg(&fb, a, &cb, tb, sb);
                    uint16_t tr[VP_GEOM_MAX_PIECES];
                    double sr[VP_GEOM_MAX_PIECES];
                    const int nrow = vp_face_geom_row_sdg(&fa, &fr, i, a, tr, sr);
                    int same = ga == gb && na == nb && nrow == nb;
                    for (int q = 0; same && q < na; q++) same = ta[q] == tb[q] && sa[q] == sb[q] && tr[q] == tb[q] && sr[q] == sb[q];
                    if (!same && bad < 3)
                        printf("face %d %d %d axis %d: g %.9g cached %.9g; n %d/%d nd %d/%d nl %d/%d ap %g/%g\n", i, j, k, a, gb,
                               ga, cb.n, ca.n, cb.nd, ca.nd, cb.nl, ca.nl, cb.aperture, ca.aperture);
                    bad += !same;
                    fresh[a][i] = (float)gb;
                }
            }
            const size_t rb = compare_row(&fa, g->nx, j, k, fresh, want);
            if (rb && bad < 3) printf("row %d %d: %zu faces differ through the row view\n", j, k, rb);
            bad += rb;
        }
    for (int a = 0; a < 3; a++) free(fresh[a]);
    free(want);
    *recv = nr;
    return bad;
}

int main(void)
{
    vp_log_set_level(VP_LOG_WARN);
    vp_labels v;
    vp_solution sol;
    const double V0 = solve_v0(SIGMA, 1, &v, &sol);
    VP_CHECK(sol.face_cache != NULL);
    float *sig = malloc(65536 * sizeof *sig);
    /* faces: the phantom's conductivities, CSF +20%, CSF below brain */
    for (int var = 0; var < 3; var++) {
        memcpy(sig, sol.sigma_of_id, 65536 * sizeof *sig);
        if (var == 1) sig[2] *= 1.2f;
        if (var == 2) sig[2] = 0.2f;
        size_t recv = 0, bad = compare_faces(&sol, sig, &recv);
        printf("faces, variant %d: %zu receive a moved conductance, %zu differ from composing afresh\n", var, recv, bad);
        VP_CHECK(bad == 0);
        VP_CHECK(recv > 1000);
    }
    /* re-solves: each tissue +20% through the cache against a fresh solve */
    for (int r = 0; r < sol.metrics.n_tissue; r++) {
        const vp_metric_row *row = &sol.metrics.tissue[r];
        if (row->n_cells == 0 || row->id < 1 || row->id > 4) continue;
        double s[4];
        memcpy(s, SIGMA, sizeof s);
        s[row->id - 1] *= 1.2;
        vp_labels vf;
        vp_solution fresh;
        const double v_fresh = solve_v0(s, 0, &vf, &fresh), v_resolve = V0 * (1 - 0.2 * row->S_fd);
        printf("%s +20%%: V0 re-solve %.10g V, fresh %.10g V (relative %.2e)\n", row->name, v_resolve, v_fresh,
               fabs(v_resolve / v_fresh - 1));
        VP_CHECK(fabs(v_resolve / v_fresh - 1) < 1e-8);
        vp_solution_free(&fresh);
        vp_labels_free(&vf);
    }
    free(sig);
    vp_solution_free(&sol);
    vp_labels_free(&v);
    VP_TEST_END();
}
