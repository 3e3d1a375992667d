/* Deflation of the CG preconditioner (vp_mg.h): the balancing Neumann-Neumann two-level form
 * (Mandel 1993; Tang, Nabben, Vuik & Erlangga 2009, "BNN"), z = P^T M P r + Q r with
 * Q = Z E^-1 Z^T, E = Z^T A Z and P = I - A Q, where the columns of Z are the indicators of a few
 * disjoint cell sets. It is symmetric positive definite whenever M is, so plain CG keeps its
 * theory. Applied as three steps: z1 = Q r; z = z1 + M (r - A z1); z += Q (r - A z). Z is
 * supported on the sets only, so A z1 and Z^T A z are needed only on the sets and their
 * neighbours (the "halo"), whose stencils are gathered once: the extra cost per iteration is
 * a few passes over those cells (CG's r . z comes from the cycle's own, corrected there). */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "vp_log.h"
#include "vp_mg.h"

static int cmp_size(const void *a, const void *b)
{
    const size_t x = *(const size_t *)a, y = *(const size_t *)b;
    return x < y ? -1 : x > y;
}

/* row of stored cell s (the last non-empty row whose first index is <= s) */
static size_t row_of(const vp_mg_level *L, size_t s)
{
    size_t lo = 0, hi = L->nrow;
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (L->off[mid] <= s) lo = mid;
        else hi = mid;
    }
    while (lo + 1 < L->nrow && L->off[lo + 1] <= s) lo++;
    return lo;
}

/* index of storage cell s among the sorted halo cells, or -1 */
static long halo_find(const vp_cg_deflation *D, size_t s)
{
    size_t lo = 0, hi = D->nh;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (D->hcell[mid] < s) lo = mid + 1;
        else hi = mid;
    }
    return lo < D->nh && D->hcell[lo] == s ? (long)lo : -1;
}

void vp_cg_deflation_free(vp_cg_deflation *D)
{
    free(D->hcell), free(D->hset), free(D->hnb), free(D->hg), free(D->hdiag);
    free(D->einv), free(D->w), free(D->saved);
    memset(D, 0, sizeof *D);
}

size_t vp_cg_deflation_bytes(const vp_cg_deflation *D)
{
    const size_t per_cell = sizeof *D->hcell + sizeof *D->hset + sizeof *D->hnb + sizeof *D->hg +
                            sizeof *D->hdiag + sizeof *D->saved;
    return D->nh * per_cell + ((size_t)D->m * D->m + 2 * (size_t)D->m) * sizeof(double);
}

/* E^-1 by Cholesky (E = Z^T A Z is symmetric positive definite: no set is a whole pure-current
 * component, whose indicator would be a null vector); 1 when E is not positive definite */
static int invert_spd(int m, const double *E, double *inv)
{
    double *L = calloc((size_t)m * m, sizeof *L);
    if (!L) return 1;
    for (int j = 0; j < m; j++) {
        double d = E[(size_t)j * m + j];
        for (int k = 0; k < j; k++) d -= L[(size_t)j * m + k] * L[(size_t)j * m + k];
        if (!(d > 0)) {
            free(L);
            return 1;
        }
        L[(size_t)j * m + j] = sqrt(d);
        for (int i = j + 1; i < m; i++) {
            double s = E[(size_t)i * m + j];
            for (int k = 0; k < j; k++) s -= L[(size_t)i * m + k] * L[(size_t)j * m + k];
            L[(size_t)i * m + j] = s / L[(size_t)j * m + j];
        }
    }
    for (int c = 0; c < m; c++) { /* column c of E^-1: L L^T x = e_c */
        double *x = inv + (size_t)c * m;
        for (int i = 0; i < m; i++) {
            double s = i == c;
            for (int k = 0; k < i; k++) s -= L[(size_t)i * m + k] * x[k];
            x[i] = s / L[(size_t)i * m + i];
        }
        for (int i = m - 1; i >= 0; i--) {
            double s = x[i];
            for (int k = i + 1; k < m; k++) s -= L[(size_t)k * m + i] * x[k];
            x[i] = s / L[(size_t)i * m + i];
        }
    }
    free(L);
    return 0;
}

vp_status vp_cg_deflation_setup(vp_cg_deflation *D, const vp_mg_level *L, const size_t *cell, const int32_t *set,
                                size_t nc, int m)
{
    memset(D, 0, sizeof *D);
    if (m <= 0 || nc == 0) return VP_OK;
    /* halo = the set cells and their stencil neighbours, sorted and unique */
    size_t cap = 7 * nc, nh = 0;
    size_t *h = malloc(cap * sizeof *h);
    if (!h) return vp_error_set(VP_ERR_MEM, "solver: out of memory for the deflation sets");
    for (size_t q = 0; q < nc; q++) {
        if (cell[q] == 0 || cell[q] > L->ncell || L->dg[cell[q]] < 0) continue; /* outside the solve */
        size_t nb[6];
        float g[6];
        const size_t r = row_of(L, cell[q]);
        const int k = vp_fd_stencil(L, r, cell[q] - L->off[r], nb, g);
        h[nh++] = cell[q];
        for (int t = 0; t < k; t++)
            if (g[t] > 0) h[nh++] = nb[t];
    }
    qsort(h, nh, sizeof *h, cmp_size);
    size_t u = 0;
    for (size_t q = 0; q < nh; q++)
        if (u == 0 || h[q] != h[u - 1]) h[u++] = h[q];
    D->nh = u;
    D->hcell = h;
    if (u > INT32_MAX) { /* (halo indices are int32) */
        vp_cg_deflation_free(D);
        return vp_error_set(VP_ERR_MEM, "solver: %zu cells in the deflation sets' halo", u);
    }
    D->m = m;
    D->hset = malloc(u * sizeof *D->hset);
    D->hnb = malloc(u * sizeof *D->hnb);
    D->hg = malloc(u * sizeof *D->hg);
    D->hdiag = malloc(u * sizeof *D->hdiag);
    D->saved = malloc(u * sizeof *D->saved);
    D->einv = malloc((size_t)m * m * sizeof *D->einv);
    D->w = malloc(2 * (size_t)m * sizeof *D->w);
    double *E = calloc((size_t)m * m, sizeof *E);
    if (!D->hset || !D->hnb || !D->hg || !D->hdiag || !D->saved || !D->einv || !D->w || !E) {
        free(E);
        vp_cg_deflation_free(D);
        return vp_error_set(VP_ERR_MEM, "solver: out of memory for the deflation sets");
    }
    for (size_t q = 0; q < u; q++) D->hset[q] = -1;
    for (size_t q = 0; q < nc; q++) {
        const long i = halo_find(D, cell[q]);
        if (i >= 0) D->hset[i] = set[q];
    }
    for (size_t q = 0; q < u; q++) {
        size_t nb[6];
        float g[6];
        const size_t r = row_of(L, h[q]);
        const int k = vp_fd_stencil(L, r, h[q] - L->off[r], nb, g);
        double diag = L->dg[h[q]] > 0 ? L->dg[h[q]] : 0;
        for (int t = 0; t < 6; t++) {
            D->hg[q][t] = t < k ? g[t] : 0;
            D->hnb[q][t] = -1;
            if (t < k) {
                diag += g[t];
                const long i = g[t] > 0 ? halo_find(D, nb[t]) : -1;
                D->hnb[q][t] = (int32_t)i;
            }
        }
        D->hdiag[q] = diag;
        /* E_sp = sum over the cells of set s of (A z_p) */
        const int s = D->hset[q];
        if (s < 0) continue;
        E[(size_t)s * m + s] += diag;
        for (int t = 0; t < 6; t++)
            if (D->hnb[q][t] >= 0 && D->hset[D->hnb[q][t]] >= 0) E[(size_t)s * m + D->hset[D->hnb[q][t]]] -= D->hg[q][t];
    }
    for (int t = 0; t < m; t++) /* a set with no cell in the solve: its column of Z is 0 */
        if (E[(size_t)t * m + t] == 0) E[(size_t)t * m + t] = 1;
    const int bad = invert_spd(m, E, D->einv);
    free(E);
    if (bad) {
        vp_cg_deflation_free(D);
        return vp_error_set(VP_ERR_NUMERIC, "solver: the deflation sets' coarse operator is not positive definite");
    }
    return VP_OK;
}

/* a = E^-1 (per-set sums of v over the set cells) */
static void coarse_solve(const vp_cg_deflation *D, const double *v, double *a)
{
    double *w = D->w + D->m;
    for (int s = 0; s < D->m; s++) w[s] = 0;
    for (size_t q = 0; q < D->nh; q++)
        if (D->hset[q] >= 0) w[D->hset[q]] += v[q];
    for (int i = 0; i < D->m; i++) {
        double s = 0;
        for (int j = 0; j < D->m; j++) s += D->einv[(size_t)i * D->m + j] * w[j];
        a[i] = s;
    }
}

double vp_cg_deflation_apply(vp_cg_deflation *D, vp_mg *mg, double *r, float *z)
{
    double *a = D->w;
    /* z1 = Q r, and r - A z1 on the halo (z1 is a[set] on the set cells, 0 elsewhere) */
    for (size_t q = 0; q < D->nh; q++) D->saved[q] = r[D->hcell[q]];
    coarse_solve(D, D->saved, a);
    for (size_t q = 0; q < D->nh; q++) {
        double az = D->hset[q] >= 0 ? D->hdiag[q] * a[D->hset[q]] : 0;
        for (int t = 0; t < 6; t++)
            if (D->hnb[q][t] >= 0 && D->hset[D->hnb[q][t]] >= 0) az -= D->hg[q][t] * a[D->hset[D->hnb[q][t]]];
        r[D->hcell[q]] -= az;
    }
    /* r . z of the final z and the restored r: the cycle's own dot (its last sweep's pass) with
     * the halo's terms replaced, the only cells where r or z differ from what the cycle saw */
    double rz = vp_mg_precondition_dot(mg, r, z);
    for (size_t q = 0; q < D->nh; q++) {
        rz -= r[D->hcell[q]] * (double)z[D->hcell[q]];
        r[D->hcell[q]] = D->saved[q];
        if (D->hset[q] >= 0) z[D->hcell[q]] = (float)(z[D->hcell[q]] + a[D->hset[q]]);
    }
    /* z += Q (r - A z): the residual of z on the set cells (saved[] now holds it) */
    for (size_t q = 0; q < D->nh; q++) {
        if (D->hset[q] < 0) continue;
        double az = D->hdiag[q] * z[D->hcell[q]];
        for (int t = 0; t < 6; t++)
            if (D->hnb[q][t] >= 0) az -= D->hg[q][t] * z[D->hcell[D->hnb[q][t]]];
        D->saved[q] = r[D->hcell[q]] - az;
    }
    coarse_solve(D, D->saved, a);
    for (size_t q = 0; q < D->nh; q++) {
        if (D->hset[q] >= 0) z[D->hcell[q]] = (float)(z[D->hcell[q]] + a[D->hset[q]]);
        rz += r[D->hcell[q]] * (double)z[D->hcell[q]];
    }
    return rz;
}
