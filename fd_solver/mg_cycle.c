/* The multigrid cycle used as CG preconditioner: symmetric red-black Gauss-Seidel, residual
 * restriction by aggregation, coarse correction scaled by mg->scale (piecewise-constant P makes
 * the Galerkin correction too small; over-correction after Braess 1995 and Vanek 1995), and
 * gamma coarse iterations per visit (1: V-cycle, 2: W-cycle). Every step is linear and the sweep
 * order is mirrored, so z = M b with M symmetric positive definite. */
#include <math.h>
#include <string.h>

#include "vp_log.h"
#include "vp_mg.h"

static void solve_level(vp_mg *mg, int l, double *b, float *z);

/* What a post-smoothing sweep would have done on its way, in passes of their own (no sweep):
 * the residual and the added correction; CG's r . z stays NaN. */
static void post_passes(const vp_mg_level *L, const double *b, const float *z, const vp_mg_post *post)
{
    if (post->res) vp_mg_residual(L, b, z, post->res);
    if (post->add)
        for (size_t s = 1; s <= L->ncell; s++) post->add[s] += z[s];
}

/* z ~ A_l^-1 b, one cycle from z = 0, and *post (NULL: nothing) after it: on the last
 * post-smoothing sweep's pass (CG's r . z left NaN where there is no such sweep) */
static void cycle(vp_mg *mg, int l, const double *b, float *z, const vp_mg_post *post)
{
    if (post && post->bz) *post->bz = NAN;
    vp_mg_level *L = &mg->lev[l];
    L->n_visits++;
    double t0 = vp_time_now();
    if (l == mg->nlev - 1) {
        memset(z, 0, (L->ncell + 2) * sizeof *z);
        vp_mg_direct_solve(&mg->direct, b, z);
        L->t_direct += vp_time_now() - t0;
        return;
    }
    vp_mg_level *C = &mg->lev[l + 1];
    const int nu = l ? mg->nu_coarse : mg->nu;
    /* the fine level's edge links reach its passes through b (mg_links.c) */
    const int links = l == 0 && mg->link_cz;
    /* the last pre-smoothing sweep restricts its residual on the way (one pass over the level) */
    if (nu > 1) vp_mg_smooth_from_zero(L, b, z); /* (from z = 0: no link term) */
    for (int s = 1; s < nu - 1; s++) {
        if (links) vp_mg_links_before(mg, b, z, NULL, 0);
        vp_mg_smooth(L, b, z, 1);
        if (links) vp_mg_links_after(mg, b, z, NULL, NULL);
    }
    double t1 = vp_time_now();
    if (links) vp_mg_links_before(mg, b, nu == 1 ? NULL : z, NULL, 0);
    if (nu > 0) vp_mg_smooth_restrict(L, b, z, nu == 1, C, C->b);
    else {
        memset(z, 0, (L->ncell + 2) * sizeof *z);
        vp_mg_restrict_residual(L, b, z, C, C->b);
    }
    if (links) vp_mg_links_after(mg, b, z, C->b, NULL);
    double t2 = vp_time_now();
    solve_level(mg, l + 1, C->b, C->z);
    double t3 = vp_time_now();
    /* the prolongation rides on the first post-smoothing sweep's pass */
    if (!nu) vp_mg_prolong_add(L, z, C, C->z, mg->scale);
    double t4 = vp_time_now();
    for (int s = 0; s < nu; s++) {
        const vp_mg_post *o = s == nu - 1 ? post : NULL;
        if (links) vp_mg_links_before(mg, b, z, s == 0 ? C->z : NULL, mg->scale);
        if (s == 0) vp_mg_prolong_smooth(L, b, z, C, C->z, mg->scale, o);
        else vp_mg_smooth_post(L, b, z, 0, o);
        if (links) vp_mg_links_after(mg, b, z, NULL, o ? o->bz : NULL);
    }
    if (!nu && post) post_passes(L, b, z, post);
    double t5 = vp_time_now();
    L->t_smooth += (t1 - t0) + (t5 - t4);
    L->t_restrict += t2 - t1;
    L->t_prolong += t4 - t3;
}

/* gamma iterations of the cycle on level l (the coarsest is solved exactly once). Each further
 * one solves for a correction z2 from the residual, which overwrites b: the caller's b is the
 * level's own (the restriction rewrites it on every visit), so no residual vector is kept. The
 * residual b - A z (= (b - A z_before) - A (last correction)) and z += z2 ride on the visits' last
 * sweeps. The correction form matters: a cycle started from the first one's z in place (affine,
 * so the same in exact arithmetic) computes the small update at the float precision of z itself,
 * and took the 1 mm head from 21 to 25 CG iterations to 1e-10. */
static void solve_level(vp_mg *mg, int l, double *b, float *z)
{
    vp_mg_level *L = &mg->lev[l];
    const int visits = l == mg->nlev - 1 ? 1 : mg->gamma;
    for (int v = 0; v < visits; v++) {
        const vp_mg_post post = {.res = v + 1 < visits ? b : NULL, .add = v ? z : NULL};
        cycle(mg, l, b, v ? L->z2 : z, &post);
    }
}

void vp_mg_precondition(vp_mg *mg, const double *b, float *z)
{
    cycle(mg, 0, b, z, NULL);
}

double vp_mg_precondition_dot(vp_mg *mg, const double *b, float *z)
{
    double d;
    const vp_mg_post post = {.bz = &d};
    cycle(mg, 0, b, z, &post);
    if (isnan(d)) d = vp_mg_dot(mg->lev[0].ncell, b, z); /* no post-smoothing: a separate pass */
    return d;
}
