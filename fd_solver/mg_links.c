/* The fine level's edge links in the multigrid cycle (vp_mg.h: vp_mg_level.nlink). The smoother's
 * kernels relax the 7-point operator on dg + the faces. A link's two cells have one colour (they
 * differ by 2 in i + j + k), so within a half-sweep the link is a coupling inside the colour: it
 * is relaxed as a damped Jacobi step, z_a += (b - A z)_a / (d_a + al g) with the link's cells'
 * old values, d_a the diagonal of A and al = VP_MG_LINK_DAMP. dg holds (1 + al) g per link at
 * each of its cells (CG's operator takes al g off again), so the kernels divide by d_a + al g,
 * and the rest reaches them through b: before a pass b_a += g (al z_a + z_c) with z as the pass
 * finds it (after the prolongation that rides on it), likewise at c, and b is put back bit for
 * bit after it. Each half-sweep is then a correction with a symmetric diagonal on its colour,
 * forward and backward sweeps stay adjoint and M symmetric (test_fd_multigrid). The plain step
 * (al = 0) would leave the alternating mode of a chain of links undamped. What the passes compute on
 * the way from b' is corrected to what b gives: the restricted residual, P^T (b - A z) =
 * kernel's + P^T (G + al D_G) (z_new - z_old), and CG's r . z, b . z = kernel's - (b' - b) . z. */
#include <stdlib.h>

#include "vp_mg.h"

vp_status vp_mg_links_setup(vp_mg *mg)
{
    const vp_mg_level *F = &mg->lev[0];
    free(mg->link_cz), free(mg->link_save), free(mg->link_zold);
    mg->link_cz = NULL, mg->link_save = NULL, mg->link_zold = NULL;
    if (!F->nlink || mg->nlev < 2) return VP_OK;
    const vp_mg_level *C = &mg->lev[1];
    mg->link_cz = malloc(2 * F->nlink * sizeof *mg->link_cz);
    mg->link_save = malloc(2 * F->nlink * sizeof *mg->link_save);
    mg->link_zold = malloc(2 * F->nlink * sizeof *mg->link_zold);
    if (!mg->link_cz || !mg->link_save || !mg->link_zold)
        return vp_error_set(VP_ERR_MEM, "solver: out of memory for %zu edge links", F->nlink);
    for (size_t q = 0; q < 2 * F->nlink; q++) {
        int p[3];
        vp_mg_level_ijk(F, q & 1 ? F->link_c[q / 2] : F->link_a[q / 2], p);
        mg->link_cz[q] = vp_mg_level_index(C, p[0] / 2, p[1] / 2, p[2] / 2);
    }
    return VP_OK;
}

void vp_mg_links_before(vp_mg *mg, const double *b, const float *z, const float *zc, double scale)
{
    const vp_mg_level *L = &mg->lev[0];
    double *bw = (double *)b; /* (CG's r, put back by vp_mg_links_after before anyone reads it) */
    for (size_t q = 0; q < 2 * L->nlink; q++) {
        const size_t x = q & 1 ? L->link_c[q / 2] : L->link_a[q / 2];
        /* z as the pass finds it: with the prolongation's term as prolong_row adds it */
        mg->link_zold[q] = !z ? 0.0f : zc ? z[x] + (float)(scale * zc[mg->link_cz[q]]) : z[x];
    }
    for (size_t q = 0; q < L->nlink; q++) {
        const double g = L->link_g[q], al = VP_MG_LINK_DAMP;
        const double za = mg->link_zold[2 * q], zc = mg->link_zold[2 * q + 1];
        const size_t a = L->link_a[q], c = L->link_c[q];
        mg->link_save[2 * q] = bw[a], bw[a] += g * (al * za + zc);
        mg->link_save[2 * q + 1] = bw[c], bw[c] += g * (al * zc + za);
    }
}

void vp_mg_links_after(vp_mg *mg, const double *b, const float *z, double *bc, double *bz)
{
    const vp_mg_level *L = &mg->lev[0];
    double *bw = (double *)b;
    for (size_t q = L->nlink; q-- > 0;) /* in reverse: a cell of several links gets its b back */
        bw[L->link_c[q]] = mg->link_save[2 * q + 1], bw[L->link_a[q]] = mg->link_save[2 * q];
    for (size_t q = 0; q < L->nlink; q++) {
        const double g = L->link_g[q];
        const size_t a = L->link_a[q], c = L->link_c[q];
        const double al = VP_MG_LINK_DAMP, za = mg->link_zold[2 * q], zc = mg->link_zold[2 * q + 1];
        const double da = (double)z[a] - za, dc = (double)z[c] - zc;
        if (bc) bc[mg->link_cz[2 * q]] += g * (al * da + dc), bc[mg->link_cz[2 * q + 1]] += g * (al * dc + da);
        if (bz) *bz -= g * ((al * za + zc) * z[a] + (al * zc + za) * z[c]);
    }
}
