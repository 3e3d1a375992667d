/* vp_mmesh_fit_geometry through the chain (vp_surface_set_make with opts.geometry): the 3-shell
 * sphere phantom at 2 mm carries its exact level sets (|p| - r_i); every node of the fitted
 * surfaces lies much nearer the analytic spheres than the midpoints of the labels-only surfaces
 * do, within the clamp's bound, and the fitted surfaces are still closed, outward, free of
 * self-intersections and of crossings between tissues (the argument in surface/mmesh_fit.c). A
 * voxel outside the spheres relabelled scalp (as the surface's sealing relabels voxels of a one-voxel
 * shell) has the geometry's background all along its outward edges: their nodes go a quarter edge
 * from its centre, to the clamp nearest the true surface, not to the midpoints. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_phantom.h"
#include "vp_surface.h"
#include "vp_test.h"

#define NSHELL 3
static const double k_radii[NSHELL] = {40, 46, 52};

/* rms and largest distance of the surface nodes of S from the nearest analytic sphere */
static void node_errors(const vp_surface_set *S, double *rms, double *max)
{
    double s2 = 0, mx = 0;
    long n = 0;
    for (int i = 0; i < S->n; i++) {
        const vp_mesh *m = &S->meshes[i];
        for (int32_t v = 0; v < m->np; v++) {
            const double *p = m->P + 3 * (size_t)v, r = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
            double e = INFINITY;
            for (int k = 0; k < NSHELL; k++) e = fmin(e, fabs(r - k_radii[k]));
            s2 += e * e, mx = fmax(mx, e), n++;
        }
    }
    *rms = sqrt(s2 / (double)n), *max = mx;
}

/* The nodes on the outward Kuhn edges (+x half-space) of the voxel centre c (index coordinates):
 * how many, and how many sit at a fraction s of their edge from c, within 1e-9. */
static void nodes_from(const vp_mmesh *mm, const vp_grid *g, const int c[3], double s, int *n, int *at_s)
{
    *n = *at_s = 0;
    for (int32_t v = 0; v < mm->m.np; v++) {
        double ijk[3], r[3], m = 0;
        vp_grid_to_index(g, mm->m.P + 3 * (size_t)v, ijk);
        for (int d = 0; d < 3; d++) r[d] = ijk[d] - c[d], m = fmax(m, fabs(r[d]));
        if (r[0] < -1e-9 || m <= 1e-9 || m >= 1 - 1e-9) continue;
        /* on the segment c -> c + e (e in {-1, 0, 1}^3, one sign): r = m e */
        int on = 1, pos = 0, neg = 0;
        for (int d = 0; d < 3; d++) {
            const double e = r[d] / m;
            if (fabs(e) > 1e-9 && fabs(fabs(e) - 1) > 1e-9) on = 0;
            pos |= e > 0.5, neg |= e < -0.5;
        }
        if (!on || (pos && neg)) continue;
        (*n)++;
        if (fabs(m - s) < 1e-9) (*at_s)++;
    }
}

/* The voxel just outside the outer sphere on the +x axis relabelled scalp, then extracted and fitted
 * without the chain's healing: its outward edges' nodes at a quarter edge from it. */
static void relabelled_voxel(const vp_labels *L)
{
    const vp_grid *g = &L->grid;
    const double o[3] = {0, 0, 0};
    double ijk[3], x[3];
    vp_grid_to_index(g, o, ijk);
    int c[3] = {0, (int)lround(ijk[1]), (int)lround(ijk[2])};
    for (c[0] = (int)lround(ijk[0]); c[0] < g->nx - 2; c[0]++) {
        vp_grid_to_world(g, c[0], c[1], c[2], x);
        if (x[0] > k_radii[NSHELL - 1]) break;
    }
    const size_t ci = vp_grid_index(g, c[0], c[1], c[2]);
    const uint16_t scalp = L->labels[vp_grid_index(g, c[0] - 1, c[1], c[2])];
    VP_CHECK(L->labels[ci] == 0 && scalp != 0);
    size_t nv = vp_grid_count(g);
    uint16_t *lab = malloc(sizeof(uint16_t) * nv);
    VP_CHECK(lab != NULL);
    if (!lab) return;
    memcpy(lab, L->labels, sizeof(uint16_t) * nv);
    lab[ci] = scalp;
    vp_mmesh mm;
    vp_mmesh_init(&mm);
    int64_t moved = 0;
    int n, at;
    VP_CHECK_OK(vp_mmesh_extract(lab, g, &mm));
    nodes_from(&mm, g, c, 0.5, &n, &at);
    /* the 10 Kuhn edges into x >= c's x (5 face, 4 edge and 1 corner neighbours), all background */
    VP_CHECK(n == 10 && at == n);
    VP_CHECK_OK(vp_mmesh_fit_geometry(&mm, lab, g, L->geometry, 0.25, &moved));
    nodes_from(&mm, g, c, 0.25, &n, &at);
    printf("relabelled voxel: %d of its %d outward edge nodes a quarter edge from it\n", at, n);
    VP_CHECK(n == 10 && at == n);
    vp_mmesh_free(&mm);
    free(lab);
}

static double min_quality(const vp_surface_set *S)
{
    double q = 1;
    for (int i = 0; i < S->n; i++) q = fmin(q, S->info[i].q_min_final);
    return q;
}

int main(void)
{
    const double sigma[NSHELL] = {0.33, 0.01, 0.43}, h = 2.0;
    vp_labels L;
    VP_CHECK_OK(vp_phantom_sphere(k_radii, sigma, NULL, NSHELL, h, &L));
    VP_CHECK(L.geometry != NULL);
    relabelled_voxel(&L);
    vp_surface_opts o = vp_surface_defaults();
    vp_surface_set mid, fit;
    VP_CHECK_OK(vp_surface_set_make(L.labels, &L.grid, &L.tissues, NULL, 0, &o, &mid));
    o.geometry = L.geometry;
    VP_CHECK_OK(vp_surface_set_make(L.labels, &L.grid, &L.tissues, NULL, 0, &o, &fit));
    VP_CHECK(mid.n == NSHELL && fit.n == NSHELL);
    /* clean: no defect in any surface and no crossing between any two */
    VP_CHECK(mid.defects == 0);
    VP_CHECK(fit.defects == 0);
    for (int i = 0; i < NSHELL; i++) {
        /* the same faces: fitting moves nodes, it never changes the connectivity */
        VP_CHECK(fit.meshes[i].nt == mid.meshes[i].nt);
        VP_CHECK(fit.info[i].report.inward_components == 0);
        /* enclosed volume: nearer the sphere's (shell i: between radii i - 1 and i) than 0.3 % */
        const double ro = k_radii[i], ri = i ? k_radii[i - 1] : 0;
        const double exact = 4.0 / 3.0 * M_PI * (ro * ro * ro - ri * ri * ri);
        VP_CHECK_REL(fit.info[i].report.signed_volume_mm3, exact, 3e-3);
    }
    double rms_mid, max_mid, rms_fit, max_fit;
    node_errors(&mid, &rms_mid, &max_mid);
    node_errors(&fit, &rms_fit, &max_fit);
    printf("node distance from the spheres (mm): midpoints rms %.3f max %.3f, fitted rms %.3f max %.3f; "
           "q_min %.3f / %.3f\n",
           rms_mid, max_mid, rms_fit, max_fit, min_quality(&mid), min_quality(&fit));
    /* midpoints: up to half an edge off (rms 0.55 mm measured); fitted: the clamp to [1/4, 3/4] of
     * an edge leaves at most a quarter of the longest edge (the cube's diagonal, sqrt(3) h) where
     * the sphere passes nearer a voxel centre, plus the level sets' linear interpolation along the
     * edge (|p| - r is not linear: its error over a 3.5 mm edge at r = 40 mm is about 0.04 mm) */
    VP_CHECK(rms_mid > 0.4);
    VP_CHECK(rms_fit < 0.25);
    VP_CHECK(rms_fit < 0.45 * rms_mid);
    VP_CHECK(max_fit <= 0.25 * sqrt(3.0) * h + 0.05);
    /* the clamp keeps the triangles no worse than q = 0.1 (0.102 measured) */
    VP_CHECK(min_quality(&fit) >= 0.09);
    vp_surface_set_free(&mid);
    vp_surface_set_free(&fit);
    vp_labels_free(&L);
    VP_TEST_END();
}
