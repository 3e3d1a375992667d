/* Exact solve on the coarsest level: dense LDL^T of its (few hundred) active cells. On each
 * connected component without a Dirichlet term (pure Neumann, singular) one cell is grounded:
 * its row and column are removed and its value set to 0, which leaves an SPD block and gives a
 * symmetric generalised inverse, so the cycle stays symmetric on singular problems too (deciding
 * by pivot size instead fails under 1e4 conductivity contrast, where the rounding left in the
 * last pivot exceeds any safe threshold). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "vp_mg.h"


vp_status vp_mg_direct_setup(vp_mg_direct *D, const vp_mg_level *L)
{
    memset(D, 0, sizeof *D);
    int m = (int)L->n_active;
    D->m = m;
    int *map = malloc((L->ncell + 2) * sizeof *map);
    D->cell = malloc(((size_t)m + 1) * sizeof *D->cell);
    D->L = calloc((size_t)m * (size_t)m + 1, sizeof *D->L);
    D->dinv = malloc(((size_t)m + 1) * sizeof *D->dinv);
    D->work = malloc(((size_t)m + 1) * sizeof *D->work);
    double *orig = malloc(((size_t)m + 1) * sizeof *orig);
    if (!map || !D->cell || !D->L || !D->dinv || !D->work || !orig) {
        free(map);
        free(orig);
        return vp_error_set(VP_ERR_MEM, "solver: out of memory for the coarsest level (%d cells)", m);
    }
    int q = 0;
    for (size_t s = 1; s <= L->ncell; s++) {
        map[s] = -1;
        if (L->dg[s] >= 0) {
            map[s] = q;
            D->cell[q++] = s;
        }
    }
    double *A = D->L;
    for (int p = 0; p < m; p++) {
        size_t s = D->cell[p];
        int ijk[3];
        vp_mg_level_ijk(L, s, ijk);
        A[(size_t)p * m + p] += L->dg[s];
        for (int d = 0; d < 3; d++) {
            double g = L->g[d][s];
            if (g == 0) continue;
            int nb[3] = {ijk[0], ijk[1], ijk[2]};
            nb[d]++;
            size_t sn = vp_mg_level_index(L, nb[0], nb[1], nb[2]);
            if (!sn || map[sn] < 0) continue;
            int pn = map[sn];
            A[(size_t)p * m + p] += g;
            A[(size_t)pn * m + pn] += g;
            A[(size_t)p * m + pn] -= g;
            A[(size_t)pn * m + p] -= g;
        }
    }
    /* components of the coarse graph; ground the last cell of each one without dg > 0 */
    int *par = map; /* reuse: map is not needed any more */
    for (int p = 0; p < m; p++) par[p] = p;
    for (int p = 0; p < m; p++)
        for (int q2 = 0; q2 < p; q2++)
            if (A[(size_t)p * m + q2] != 0) {
                int x = p, y = q2;
                while (par[x] != x) x = par[x] = par[par[x]];
                while (par[y] != y) y = par[y] = par[par[y]];
                if (x != y) par[x > y ? x : y] = x > y ? y : x;
            }
    char *hasdir = calloc((size_t)m + 1, 1);
    int *last = malloc(((size_t)m + 1) * sizeof *last);
    if (!hasdir || !last) {
        free(hasdir), free(last), free(map), free(orig);
        return vp_error_set(VP_ERR_MEM, "solver: out of memory for the coarsest level (%d cells)", m);
    }
    for (int p = 0; p < m; p++) {
        int x = p;
        while (par[x] != x) x = par[x];
        par[p] = x;
        if (L->dg[D->cell[p]] > 0) hasdir[x] = 1;
        last[x] = p;
    }
    for (int p = 0; p < m; p++) {
        orig[p] = 0;
        if (par[p] == p && !hasdir[p]) {
            int g0 = last[p];
            for (int q2 = 0; q2 < m; q2++) A[(size_t)g0 * m + q2] = A[(size_t)q2 * m + g0] = 0;
            A[(size_t)g0 * m + g0] = 1;
            orig[g0] = 1; /* marks a grounded cell */
        }
    }
    free(hasdir);
    free(last);
    /* right-looking LDL^T on the lower triangle (the matrix is symmetric, so row i below the
     * diagonal is all that is read); work holds column j before it is scaled */
    double *col = D->work;
    for (int j = 0; j < m; j++) {
        double d = A[(size_t)j * m + j];
        if (orig[j] != 0 || !(d > 0)) { /* grounded, or (should not happen) not positive */
            D->dinv[j] = 0;
            for (int i = j + 1; i < m; i++) A[(size_t)i * m + j] = 0;
        } else {
            D->dinv[j] = 1 / d;
            for (int i = j + 1; i < m; i++) col[i] = A[(size_t)i * m + j];
            for (int i = j + 1; i < m; i++) {
                if (col[i] == 0) continue;
                double f = col[i] / d, *Ai = A + (size_t)i * m;
                for (int k = j + 1; k <= i; k++) Ai[k] -= f * col[k];
                Ai[j] = f;
            }
        }
        A[(size_t)j * m + j] = 1;
    }
    free(map);
    free(orig);
    return VP_OK;
}

void vp_mg_direct_solve(const vp_mg_direct *D, const double *b, float *z);

void vp_mg_direct_solve(const vp_mg_direct *D, const double *b, float *z)
{
    const int m = D->m;
    double *y = D->work;
    for (int i = 0; i < m; i++) {
        const double *Li = D->L + (size_t)i * m;
        double s = b[D->cell[i]];
        for (int k = 0; k < i; k++) s -= Li[k] * y[k];
        y[i] = s;
    }
    for (int i = 0; i < m; i++) y[i] *= D->dinv[i];
    for (int i = m - 1; i >= 0; i--) {
        const double *Li = D->L + (size_t)i * m;
        double xi = y[i];
        for (int k = 0; k < i; k++) y[k] -= Li[k] * xi;
        z[D->cell[i]] = (float)xi;
    }
}

void vp_mg_direct_free(vp_mg_direct *D)
{
    free(D->cell);
    free(D->L);
    free(D->dinv);
    free(D->work);
    memset(D, 0, sizeof *D);
}
