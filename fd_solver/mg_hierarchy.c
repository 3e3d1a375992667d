/* The multigrid hierarchy: Galerkin coarse levels by 2x2x2 agglomeration below the fine level
 * until the coarsest is small enough for the dense direct solve. */
#include <stdlib.h>
#include <string.h>

#include "vp_log.h"
#include "vp_mg.h"

vp_status vp_mg_setup(vp_mg *mg, int direct_max)
{
    mg->nlev = 1;
    for (;;) {
        vp_mg_level *F = &mg->lev[mg->nlev - 1];
        if (F->n_active <= (size_t)direct_max || mg->nlev == VP_MG_MAX_LEVELS ||
            (F->n[0] == 1 && F->n[1] == 1 && F->n[2] == 1))
            break;
        vp_mg_level *C = &mg->lev[mg->nlev];
        vp_status st = vp_mg_coarsen(F, C);
        if (st) return st;
        mg->nlev++;
        C->z = vp_calloc_huge(C->ncell + 2, sizeof *C->z);
        C->b = vp_calloc_huge(C->ncell + 2, sizeof *C->b);
        if (mg->gamma > 1) C->z2 = vp_calloc_huge(C->ncell + 2, sizeof *C->z2);
        if (!C->z || !C->b || (mg->gamma > 1 && !C->z2))
            return vp_error_set(VP_ERR_MEM, "solver: out of memory for multigrid vectors");
    }
    vp_mg_level *Lc = &mg->lev[mg->nlev - 1];
    if (Lc->n_active > 4096)
        return vp_error_set(VP_ERR_INTERNAL, "solver: coarsest level still has %zu cells", Lc->n_active);
    return vp_mg_direct_setup(&mg->direct, Lc);
}

void vp_mg_free(vp_mg *mg)
{
    for (int l = 1; l < mg->nlev; l++) vp_mg_level_free(&mg->lev[l]);
    vp_mg_direct_free(&mg->direct);
    memset(&mg->lev[0], 0, sizeof mg->lev[0]);
    mg->nlev = 0;
}

size_t vp_mg_bytes(const vp_mg *mg)
{
    size_t b = (size_t)mg->direct.m * (size_t)mg->direct.m * sizeof(double);
    for (int l = 1; l < mg->nlev; l++) b += vp_mg_level_bytes(&mg->lev[l], 1);
    return b;
}

void vp_mg_log_timers(const vp_mg *mg)
{
    for (int l = 0; l < mg->nlev; l++) {
        const vp_mg_level *L = &mg->lev[l];
        vp_log_debug("solver: level %d %dx%dx%d, %zu active of %zu stored: %ld visits, smooth %.3f s, "
                     "restrict %.3f s, prolong %.3f s, direct %.3f s",
                     l, L->n[0], L->n[1], L->n[2], L->n_active, L->ncell, L->n_visits, L->t_smooth, L->t_restrict,
                     L->t_prolong, L->t_direct);
    }
}
