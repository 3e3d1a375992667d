/* The multigrid hierarchy: Galerkin coarse levels by 2x2x2 agglomeration below the fine level
 * until the coarsest is small enough for the dense direct solve. */
#include <stdlib.h>
#include <string.h>

#include "vp_log.h"
#include "vp_mg.h"

/* The fine level's edge links on the first coarse level C, which vp_mg_coarsen made from the
 * faces and dg (the fine dg's link part summed into C's dg). A link's Galerkin term
 * g (e_A - e_C)(e_A - e_C)^T on the coarse cells A, C of its two cells: nothing where they are
 * one cell (the diagonal parts come off dg again: exactly, the link conductances being
 * multiples of one unit, fd_system.c), g on the face where they are face neighbours, and where
 * they are edge neighbours (a 19-point term C's faces cannot hold) g on each face of the two
 * L-shaped paths between them through active cells, twice that on one path where only one has
 * its middle cell active: as strong a coupling, which is all a preconditioner needs. */
static void face_add(vp_mg_level *C, const int P[3], const int Q[3], float g)
{
    int d = -1, lo[3];
    for (int e = 0; e < 3; e++) {
        lo[e] = P[e] < Q[e] ? P[e] : Q[e];
        if (P[e] != Q[e]) d = e;
    }
    const size_t x = vp_mg_level_index(C, lo[0], lo[1], lo[2]);
    if (d >= 0 && x) C->g[d][x] += g;
}

static int active(const vp_mg_level *C, const int P[3])
{
    const size_t x = vp_mg_level_index(C, P[0], P[1], P[2]);
    return x && C->dg[x] >= 0;
}

static void coarse_links(const vp_mg_level *F, vp_mg_level *C)
{
    for (size_t q = 0; q < F->nlink; q++) {
        const float g = F->link_g[q];
        if (!(g > 0)) continue;
        int A[3], B[3], n = 0, ax[3];
        vp_mg_level_ijk(F, F->link_a[q], A), vp_mg_level_ijk(F, F->link_c[q], B);
        for (int e = 0; e < 3; e++) {
            A[e] /= 2, B[e] /= 2;
            if (A[e] != B[e]) ax[n++] = e;
        }
        /* (the fine dg's (1 + VP_MG_LINK_DAMP) g at both cells off C's dg: exact, dg's link part
         * being a sum of multiples of one unit) */
        C->dg[vp_mg_level_index(C, A[0], A[1], A[2])] -= (float)(1 + VP_MG_LINK_DAMP) * g;
        C->dg[vp_mg_level_index(C, B[0], B[1], B[2])] -= (float)(1 + VP_MG_LINK_DAMP) * g;
        if (n == 1) face_add(C, A, B, g);
        if (n != 2) continue;
        int M1[3] = {A[0], A[1], A[2]}, M2[3] = {A[0], A[1], A[2]};
        M1[ax[0]] = B[ax[0]], M2[ax[1]] = B[ax[1]];
        const int u1 = active(C, M1), u2 = active(C, M2);
        const float gp = u1 && u2 ? g : 2 * g;
        if (u1) face_add(C, A, M1, gp), face_add(C, M1, B, gp);
        if (u2) face_add(C, A, M2, gp), face_add(C, M2, B, gp);
    }
}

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
        if (mg->nlev == 1) coarse_links(F, C);
        mg->nlev++;
        C->z = vp_calloc_huge(C->ncell + 2, sizeof *C->z);
        C->b = vp_calloc_huge(C->ncell + 2, sizeof *C->b);
        if (mg->gamma > 1) C->z2 = vp_calloc_huge(C->ncell + 2, sizeof *C->z2);
        if (!C->z || !C->b || (mg->gamma > 1 && !C->z2))
            return vp_error_set(VP_ERR_MEM, "solver: out of memory for multigrid vectors");
    }
    vp_status st = vp_mg_links_setup(mg);
    if (st) return st;
    vp_mg_level *Lc = &mg->lev[mg->nlev - 1];
    if (Lc->n_active > 4096)
        return vp_error_set(VP_ERR_INTERNAL, "solver: coarsest level still has %zu cells", Lc->n_active);
    return vp_mg_direct_setup(&mg->direct, Lc);
}

void vp_mg_free(vp_mg *mg)
{
    for (int l = 1; l < mg->nlev; l++) vp_mg_level_free(&mg->lev[l]);
    vp_mg_direct_free(&mg->direct);
    free(mg->link_cz), free(mg->link_save), free(mg->link_zold);
    mg->link_cz = NULL, mg->link_save = NULL, mg->link_zold = NULL;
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
