/* The solve: floating components left out, Dirichlet conductances on the diagonal, right-hand
 * side from the boundary conditions (projected onto the range of A on pure-current components),
 * multigrid hierarchy (reused while the Dirichlet pattern is unchanged), PCG, and the potential
 * scattered back to the caller's box (NAN outside the solve). */
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>
#include <stdint.h>
#include <time.h>

#include "vp_blocksum.h"
#include "vp_log.h"
#include "vp_mg.h"
#include "vp_union_find.h"

vp_status vp_fd_components_take(vp_fd_system *s, int32_t **root_out);

double vp_fd_cpu_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* FNV-1a of every block of VP_MG_CHUNK floats on the threads, the blocks' hashes then hashed in
 * order: the same value for any number of threads. */
static uint64_t hash_floats(const float *v, size_t n)
{
    const size_t nb = (n + VP_MG_CHUNK - 1) / VP_MG_CHUNK;
    uint64_t *hb = malloc((nb ? nb : 1) * sizeof *hb), h = 1469598103934665603ull;
#pragma omp parallel for schedule(dynamic, 1) if (hb)
    for (size_t q = 0; q < nb; q++) {
        uint64_t x = 1469598103934665603ull;
        for (size_t i = q * VP_MG_CHUNK; i < n && i < (q + 1) * VP_MG_CHUNK; i++) {
            uint32_t u;
            memcpy(&u, &v[i], 4);
            x = (x ^ u) * 1099511628211ull;
        }
        if (hb) hb[q] = x;
        else h = (h ^ x) * 1099511628211ull; /* no memory for the table: in order on one thread */
    }
    for (size_t q = 0; hb && q < nb; q++) h = (h ^ hb[q]) * 1099511628211ull;
    free(hb);
    return h ^ n;
}

int vp_fd_stencil(const vp_mg_level *L, size_t r, size_t t, size_t nb[6], float g[6])
{
    const size_t m1 = (size_t)L->n[1], m2 = (size_t)L->n[2];
    const size_t len = L->off[r + 1] - L->off[r], c = L->off[r] + t;
    const size_t j = r % m1, k = r / m1;
    const int i = L->a[r] + (int)t;
    int m = 0;
    if (t > 0) nb[m] = c - 1, g[m++] = L->g[0][c - 1];
    if (t + 1 < len) nb[m] = c + 1, g[m++] = L->g[0][c];
    const size_t nbr[4] = {j > 0 ? r - 1 : SIZE_MAX, j + 1 < m1 ? r + 1 : SIZE_MAX, k > 0 ? r - m1 : SIZE_MAX,
                           k + 1 < m2 ? r + m1 : SIZE_MAX};
    for (int q = 0; q < 4; q++) {
        if (nbr[q] == SIZE_MAX) continue;
        const size_t rn = nbr[q], ln = L->off[rn + 1] - L->off[rn];
        const int an = L->a[rn];
        if (i < an || i >= an + (int)ln) continue;
        const size_t cn = L->off[rn] + (size_t)(i - an);
        nb[m] = cn, g[m++] = q & 1 ? L->g[1 + q / 2][c] : L->g[1 + q / 2][cn]; /* + faces live on the lower cell */
    }
    return m;
}

/* The boundary conditions' part of the right-hand side, added to b: a Dirichlet term uses the
 * conductance as rounded onto the diagonal, so that the system stays consistent (with several
 * terms on one cell: their conductance-weighted mean voltage); scratch holds zeros on entry and
 * on return. */
static void rhs_terms(const vp_fd_system *s, const vp_mg_level *L, double *b, double *scratch)
{
    for (size_t q = 0; q < s->nd; q++) b[s->d_cell[q]] += s->d_g[q] * s->d_v[q];
    for (size_t q = 0; q < s->nd; q++) scratch[s->d_cell[q]] += s->d_g[q];
    for (size_t q = 0; q < s->nd; q++) {
        size_t c = s->d_cell[q];
        if (scratch[c] != 0) b[c] *= (double)L->dg[c] / scratch[c], scratch[c] = 0;
    }
    for (size_t q = 0; q < s->nc; q++) b[s->c_cell[q]] += s->c_amps[q];
}

typedef struct {
    const vp_mg_level *L;
    const vp_fd_problem *P;
    const double *b, *ax; /* b before its projection, A x */
} res_job;

/* |b - A x|^2 over the solved cells lo + 1 .. hi, b projected as the solve has it */
static void res_block(void *ctx, size_t lo, size_t hi, double *acc)
{
    const res_job *j = ctx;
    const vp_fd_problem *P = j->P;
    double rr = 0;
    for (size_t c = lo + 1; c <= hi; c++) {
        if (j->L->dg[c] < 0) continue;
        double r = j->b[c] - (P->part && P->part[c] >= 0 ? P->bmean[P->part[c]] : 0) - j->ax[c];
        rr += r * r;
    }
    *acc = rr;
}

/* |b|^2 over cells lo + 1 .. hi */
static void norm_block(void *ctx, size_t lo, size_t hi, double *acc)
{
    const double *b = ctx;
    double bb = 0;
    for (size_t c = lo + 1; c <= hi; c++) bb += b[c] * b[c];
    *acc = bb;
}

/* ||b - A x|| / bnorm from scratch: the residual CG's recursion tracks drifts from the true one
 * by rounding, so the solve reports both. work: n + 2 doubles (overwritten). */
static double true_residual(const vp_fd_system *s, const vp_mg_level *L, const double *x, const vp_fd_problem *P,
                            double *work)
{
    const size_t n = L->ncell;
    double *b = vp_calloc_huge(n + 2, sizeof *b);
    if (!b || !(P->bnorm > 0)) {
        free(b);
        return NAN;
    }
#pragma omp parallel for schedule(static)
    for (size_t c = 0; c < n + 2; c++) work[c] = 0;
    rhs_terms(s, L, b, work);
    if (vp_mg_apply_double(L, x, work)) {
        free(b);
        return NAN;
    }
    const res_job j = {.L = L, .P = P, .b = b, .ax = work};
    double rr;
    vp_blocksum(n, VP_MG_CHUNK, 1, n > VP_MG_PAR_MIN, res_block, (void *)&j, &rr);
    free(b);
    return sqrt(rr) / P->bnorm;
}

void vp_fd_problem_free(vp_fd_problem *P)
{
    free(P->b), free(P->part), free(P->part_count);
    memset(P, 0, sizeof *P);
}

/* The components of a split system's owned cells (vp_fd_problem_dist), through their faces with
 * g > 0 to owned cells: root[c] as vp_fd_components_roots gives it, -1 for cells not owned (a
 * component that leaves the rank's cells is joined to the rest by the caller's merge). */
static vp_status own_roots(const vp_fd_system *s, const uint8_t *own, int32_t **root_out)
{
    const vp_mg_level *L = &s->fine;
    const size_t n = L->ncell;
    int32_t *p = vp_malloc_huge((n + 2) * sizeof *p);
    if (!p) return vp_error_set(VP_ERR_MEM, "solver: out of memory labelling components");
    for (size_t c = 0; c < n + 2; c++) p[c] = (int32_t)c;
    for (size_t r = 0; r < L->nrow; r++)
        for (size_t t = 0, len = L->off[r + 1] - L->off[r]; t < len; t++) {
            const size_t c = L->off[r] + t;
            if (!own[c] || !(s->sigma[c] > 0)) continue;
            size_t nb[6];
            float g[6];
            const int m = vp_fd_stencil(L, r, t, nb, g);
            for (int q = 0; q < m; q++)
                if (g[q] > 0 && own[nb[q]]) vp_uf_union(p, (int32_t)c, (int32_t)nb[q]);
        }
    for (size_t c = 0; c < n + 2; c++) {
        const int32_t x = vp_uf_find(p, (int32_t)c);
        p[c] = c && c <= n && own[c] && s->sigma[c] > 0 ? x : -1;
    }
    *root_out = p;
    return VP_OK;
}

/* Roots (root[c]: a cell whose entry is its own, -1 off the components) to component numbers in
 * place: 0 .. *ncomp - 1 in the storage order of the roots, -1 kept. In blocks on the threads:
 * the roots counted per block, their numbers in order from the blocks' offsets, stored in the
 * roots' own entries as -2 - number (the other cells still read them there), then copied to
 * the other cells and decoded. */
static vp_status number_components(size_t n, int32_t *root, size_t *ncomp)
{
    const size_t nb = (n + 2 + VP_MG_CHUNK - 1) / VP_MG_CHUNK;
    size_t *first = malloc((nb + 1) * sizeof *first);
    if (!first) return vp_error_set(VP_ERR_MEM, "solver: out of memory numbering components");
    first[0] = 0;
#pragma omp parallel for schedule(dynamic, 1)
    for (size_t q = 0; q < nb; q++) {
        size_t m = 0;
        for (size_t c = q * VP_MG_CHUNK; c < n + 2 && c < (q + 1) * VP_MG_CHUNK; c++) m += root[c] == (int32_t)c;
        first[q + 1] = m;
    }
    for (size_t q = 0; q < nb; q++) first[q + 1] += first[q];
#pragma omp parallel for schedule(dynamic, 1)
    for (size_t q = 0; q < nb; q++) {
        size_t m = first[q];
        for (size_t c = q * VP_MG_CHUNK; c < n + 2 && c < (q + 1) * VP_MG_CHUNK; c++)
            if (root[c] == (int32_t)c) root[c] = -2 - (int32_t)m++;
    }
#pragma omp parallel for schedule(dynamic, VP_MG_CHUNK)
    for (size_t c = 0; c < n + 2; c++)
        if (root[c] >= 0) root[c] = root[root[c]];
#pragma omp parallel for schedule(dynamic, VP_MG_CHUNK)
    for (size_t c = 0; c < n + 2; c++)
        if (root[c] <= -2) root[c] = -2 - root[c];
    *ncomp = first[nb];
    free(first);
    return VP_OK;
}

/* ci[q].count += the cells of component q (comp[c], -1 off them): per-thread tables, as many
 * threads as keep them within 8 bytes a cell, added up after (integers: the same in any order). */
static vp_status count_components(size_t n, const int32_t *comp, vp_fd_comp *ci, size_t ncomp)
{
    int nt = omp_get_max_threads();
    if ((size_t)nt * ncomp > n) nt = 1;
    size_t *cnt = calloc((size_t)nt * ncomp + 1, sizeof *cnt);
    if (!cnt) return vp_error_set(VP_ERR_MEM, "solver: out of memory counting components");
#pragma omp parallel num_threads(nt)
    {
        size_t *my = cnt + (size_t)omp_get_thread_num() * ncomp;
#pragma omp for schedule(dynamic, VP_MG_CHUNK)
        for (size_t c = 1; c <= n; c++)
            if (comp[c] >= 0) my[comp[c]]++;
    }
    for (int t = 0; t < nt; t++)
        for (size_t q = 0; q < ncomp; q++) ci[q].count += cnt[(size_t)t * ncomp + q];
    free(cnt);
    return VP_OK;
}

/* The edge links between two cells in the solve without a Dirichlet term (dg 0 there: the BCs'
 * terms stay apart from the links', as rhs_terms needs); (1 + VP_MG_LINK_DAMP) g of each in dg,
 * the smoother's diagonal (mg_links.c), VP_MG_LINK_DAMP g of it taken off again in CG's operator
 * (the PETSc backend's rows take the operator's diagonal: petsc_links.c). Split over ranks, a link's other cell may be a halo cell:
 * its dg as its owner has it comes from d->halo (collective), and only owned cells' dg take the
 * link. */
static vp_status links_on(vp_fd_system *s, const vp_fd_problem_dist *d)
{
    vp_mg_level *L = s ? &s->fine : NULL;
    const float *dg = L ? L->dg : NULL;
    float *dh = NULL;
    if (d && d->halo) {
        const size_t n = L && L->nlink ? L->ncell + 2 : 0;
        vp_status rc = n && !(dh = vp_malloc_huge(n * sizeof *dh)) ? vp_error_set(VP_ERR_MEM, "solver: out of memory for the links")
                                                                    : VP_OK;
        if (dh) memcpy(dh, L->dg, n * sizeof *dh);
        const vp_status rh = d->halo(d->ctx, dg, dh); /* (every rank: collective) */
        if (rc || (rc = rh)) return free(dh), rc;
        if (dh) dg = dh;
    }
    for (size_t q = 0; L && q < L->nlink; q++) {
        const size_t a = L->link_a[q], c = L->link_c[q];
        L->link_g[q] = dg[a] == 0 && dg[c] == 0 ? s->link_base[q] : 0.0f;
    }
    for (size_t q = 0; L && q < L->nlinkcell; q++) L->link_dg0[q] = L->dg[L->link_cell[4 * q]];
    for (size_t q = 0; L && q < L->nlink; q++) {
        const size_t a = L->link_a[q], c = L->link_c[q];
        if (!d || d->own[a]) L->dg[a] += (float)(1 + VP_MG_LINK_DAMP) * L->link_g[q];
        if (!d || d->own[c]) L->dg[c] += (float)(1 + VP_MG_LINK_DAMP) * L->link_g[q];
    }
    free(dh);
    return VP_OK;
}

vp_status vp_fd_problem_setup(vp_fd_system *s, vp_fd_problem *P)
{
    return vp_fd_problem_setup_dist(s, NULL, P);
}

vp_status vp_fd_problem_setup_dist(vp_fd_system *s, const vp_fd_problem_dist *d, vp_fd_problem *P)
{
    memset(P, 0, sizeof *P);
    P->dist = d;
    vp_mg_level *L = s ? &s->fine : NULL;
    const size_t n = s ? L->ncell : 0;
    if (!d && s->nd == 0 && s->nc == 0)
        return vp_error_set(VP_ERR_ARG, "solver: no boundary condition (no electrode) was given");
    int32_t *root = NULL, *map = NULL, *neu = NULL;
    vp_fd_comp *ci = NULL, *gci = NULL;
    double *b = NULL, *part_count = NULL, *scratch = NULL, *red = NULL;
    size_t ncomp = 0, nglob = 0;
    vp_status rc = VP_OK;
    if (s) {
        rc = d ? own_roots(s, d->own, &root) : vp_fd_components_take(s, &root);
        if (rc) return rc;
        /* per component (numbered in place of the roots): which boundary conditions touch it */
        if ((rc = number_components(n, root, &ncomp))) goto fail;
        ci = calloc(ncomp + 1, sizeof *ci);
        b = vp_calloc_huge(n + 2, sizeof *b);
        if (!ci || !b) goto oom;
        if ((rc = count_components(n, root, ci, ncomp))) goto fail;
        for (size_t q = 0; q < s->nd; q++) ci[root[s->d_cell[q]]].has_dir = 1;
        for (size_t q = 0; q < s->nc; q++) {
            vp_fd_comp *c = &ci[root[s->c_cell[q]]];
            c->has_cur = 1;
            c->amps += s->c_amps[q];
            c->abs_amps += fabs(s->c_amps[q]);
        }
    }
    if (d) { /* the components over all ranks */
        if (!(map = malloc((ncomp + 1) * sizeof *map))) goto oom;
        if ((rc = d->merge(d->ctx, root, ncomp, ci, &nglob, &gci, map))) goto fail;
        for (size_t c = 0; s && c < n + 2; c++) root[c] = root[c] >= 0 ? map[root[c]] : -1;
        int any = 0;
        for (size_t q = 0; q < nglob; q++) any |= gci[q].has_dir | gci[q].has_cur;
        if (!any) {
            rc = vp_error_set(VP_ERR_ARG, "solver: no boundary condition (no electrode) was given");
            goto fail;
        }
    } else
        nglob = ncomp, gci = ci;
    size_t n_float = 0;
    int n_float_parts = 0, n_neumann = 0;
    for (size_t q = 0; q < nglob; q++) {
        if (!gci[q].has_dir && !gci[q].has_cur) {
            n_float += gci[q].count;
            n_float_parts++;
        } else if (!gci[q].has_dir) {
            n_neumann++;
            if (fabs(gci[q].amps) > 1e-6 * gci[q].abs_amps) {
                rc = vp_error_set(VP_ERR_ARG, "solver: the currents into a body part without a voltage "
                                  "electrode sum to %g A, not 0 (%g A injected in all)", gci[q].amps, gci[q].abs_amps);
                goto fail;
            }
        }
    }
    /* from here on root[] holds the index among pure-current components, or -1; per such part:
     * its cell count, then (bmean) the mean removed from b */
    part_count = calloc(2 * ((size_t)n_neumann + 1), sizeof *part_count);
    neu = malloc((nglob + 1) * sizeof *neu);
    if (!part_count || !neu) goto oom;
    {
        int m = 0;
        for (size_t q = 0; q < nglob; q++) {
            neu[q] = (gci[q].has_cur && !gci[q].has_dir) ? m++ : -1;
            if (neu[q] >= 0) part_count[neu[q]] = (double)gci[q].count;
        }
    }
    if (n_float_parts)
        vp_log_debug("solver: %d floating part(s) with %zu cells have no electrode and are left out", n_float_parts,
                     n_float);
    /* red: the cells in the solve, then per pure-current part the sum of b (over the ranks) */
    if (!(red = calloc((size_t)n_neumann + 1, sizeof *red))) goto oom;
    size_t nact = 0;
    if (s) {
        /* the diagonal's Dirichlet part; -1 marks cells outside the solve */
#pragma omp parallel for schedule(dynamic, VP_MG_CHUNK)
        for (size_t c = 1; c <= n; c++) {
            const vp_fd_comp *q = root[c] >= 0 ? &gci[root[c]] : NULL;
            L->dg[c] = (q && (q->has_dir || q->has_cur)) ? 0.0f : -1.0f;
        }
        L->dg[0] = L->dg[n + 1] = 0;
        double *gd = b; /* accumulate in double, then round once */
        for (size_t q = 0; q < s->nd; q++) gd[s->d_cell[q]] += s->d_g[q];
        for (size_t q = 0; q < s->nd; q++) {
            size_t c = s->d_cell[q];
            if (gd[c] != 0) L->dg[c] = (float)gd[c], gd[c] = 0;
        }
    }
    if ((rc = links_on(s, d))) goto fail;
    if (s) {
#pragma omp parallel for schedule(dynamic, VP_MG_CHUNK)
        for (size_t c = 0; c < n + 2; c++) root[c] = root[c] >= 0 ? neu[root[c]] : -1;
#pragma omp parallel for reduction(+ : nact)
        for (size_t c = 1; c <= n; c++) nact += L->dg[c] >= 0;
        L->n_active = nact;
        /* right-hand side; a Dirichlet term uses the conductance as rounded onto the diagonal, so
         * that the system stays consistent (with several terms on one cell: their
         * conductance-weighted mean voltage) */
        if (!(scratch = vp_calloc_huge(n + 2, sizeof *scratch))) goto oom;
        rhs_terms(s, L, b, scratch);
        free(scratch);
        scratch = NULL;
        for (size_t c = 1; n_neumann && c <= n; c++)
            if (root[c] >= 0) red[1 + root[c]] += b[c];
    }
    red[0] = (double)nact;
    if (d && (rc = d->sum(d->ctx, red, (size_t)n_neumann + 1))) goto fail;
    nact = (size_t)red[0];
    double *bmean = part_count + n_neumann + 1;
    if (n_neumann) {
        for (int q = 0; q < n_neumann; q++) bmean[q] = red[1 + q] / part_count[q];
#pragma omp parallel for schedule(dynamic, VP_MG_CHUNK)
        for (size_t c = 1; c <= n; c++)
            if (root[c] >= 0) b[c] -= bmean[root[c]];
    } else {
        free(root); /* not needed any more: its memory goes back before the solve */
        root = NULL;
    }
    double bb;
    vp_blocksum(n, VP_MG_CHUNK, 1, n > VP_MG_PAR_MIN, norm_block, b, &bb);
    if (d && (rc = d->sum(d->ctx, &bb, 1))) goto fail;
    if (gci != ci) free(gci);
    free(ci), free(map), free(neu), free(red);
    P->n = n;
    P->b = b;
    P->part = root;
    P->n_neumann = n_neumann;
    P->part_count = part_count;
    P->bmean = bmean;
    P->n_active = nact;
    P->n_float = n_float;
    P->n_float_parts = n_float_parts;
    P->bnorm = sqrt(bb);
    return VP_OK;
oom:
    rc = vp_error_set(VP_ERR_MEM, "solver: out of memory for %zu cells", n);
fail:
    if (gci != ci) free(gci);
    free(root), free(ci), free(b), free(part_count), free(scratch), free(map), free(neu), free(red);
    return rc;
}

void vp_fd_problem_output(const vp_fd_system *s, const vp_fd_problem *P, double *x, double *xout)
{
    const size_t n = s ? s->fine.ncell : 0;
    if (P->n_neumann) {
        double *psum = calloc((size_t)P->n_neumann, sizeof *psum);
        /* (without memory the potential keeps its constant: the outputs subtract a reference
         * anyway; split over ranks, every rank must take part in the sum) */
        if (psum || P->dist) {
            double dummy = 0;
            for (size_t c = 1; psum && c <= n; c++)
                if (P->part[c] >= 0) psum[P->part[c]] += x[c];
            if (P->dist) P->dist->sum(P->dist->ctx, psum ? psum : &dummy, psum ? (size_t)P->n_neumann : 1);
#pragma omp parallel for schedule(dynamic, VP_MG_CHUNK)
            for (size_t c = 1; c <= n; c++)
                if (psum && P->part[c] >= 0) x[c] -= psum[P->part[c]] / P->part_count[P->part[c]];
        }
        free(psum);
    }
    if (!s) return;
    const vp_mg_level *L = &s->fine;
#pragma omp parallel for schedule(dynamic, VP_MG_CHUNK)
    for (size_t c = 0; c < n + 2; c++) xout[c] = c && c <= n && L->dg[c] >= 0 ? x[c] : NAN;
}

/* The caller's deflation sets in storage indices (cells outside the solve dropped by the setup). */
static vp_status deflation_sets(const vp_fd_system *s, const vp_fd_solve_opts *o, vp_cg_deflation *D)
{
    size_t *cell = malloc((o->n_defl_cell + 1) * sizeof *cell);
    if (!cell) return vp_error_set(VP_ERR_MEM, "solver: out of memory for the deflation sets");
    for (size_t q = 0; q < o->n_defl_cell; q++) cell[q] = vp_fd_system_index(s, o->defl_cell[q]);
    vp_status rc = vp_cg_deflation_setup(D, &s->fine, cell, o->defl_set, o->n_defl_cell, o->n_defl);
    free(cell);
    return rc;
}

static vp_status solve_impl(vp_fd_system *s, const vp_fd_solve_opts *o, double *xout, vp_fd_stats *st)
{
    double t0 = vp_time_now(), c0 = vp_fd_cpu_now();
    vp_mg_level *L = &s->fine;
    const size_t n = L->ncell;
    vp_fd_problem P;
    vp_cg_deflation defl;
    memset(&defl, 0, sizeof defl);
    vp_status rc = vp_fd_problem_setup(s, &P);
    if (rc) return rc;
    const double t_problem = vp_time_now() - t0;
    /* the iterate is the caller's x (its output, written only at the end): no array of its own,
     * one fresh array less to fault in (unless a warm start reads the same memory). vp_cg_solve
     * zeroes it (a warm start's A x0 uses it as scratch before). */
    const int own_x = o->x0 && (uintptr_t)o->x0 < (uintptr_t)(xout + n + 2) && (uintptr_t)xout < (uintptr_t)(o->x0 + n + 2);
    double *b = P.b, *x = own_x ? vp_malloc_huge((n + 2) * sizeof *x) : xout;
    if (!x) goto oom;
    const size_t nact = P.n_active;
    /* hierarchy */
    const int gamma = o->mg_gamma > 0 ? o->mg_gamma : 2;
    const double scale = o->mg_scale > 0 ? o->mg_scale : 1.6;
    const int nu = o->mg_sweeps > 0 ? o->mg_sweeps : 1;
    const int direct_max = o->mg_direct_max > 0 ? o->mg_direct_max : 400;
    uint64_t sig = hash_floats(L->dg, n + 2) ^ ((uint64_t)gamma << 56) ^ ((uint64_t)direct_max << 40);
    if (!s->mg_ready || s->mg_sig != sig) {
        if (s->mg_ready) vp_mg_free(&s->mg);
        s->mg_ready = 0;
        memset(&s->mg, 0, sizeof s->mg);
        s->mg.gamma = gamma;
        s->mg.lev[0] = *L;
        s->mg.lev[0].z = NULL, s->mg.lev[0].b = NULL, s->mg.lev[0].z2 = NULL;
        rc = vp_mg_setup(&s->mg, direct_max);
        if (rc) {
            vp_mg_free(&s->mg);
            goto fail;
        }
        s->mg_ready = 1;
        s->mg_sig = sig;
    }
    s->mg.scale = scale;
    s->mg.nu = nu;
    s->mg.nu_coarse = o->mg_sweeps_coarse > 0 ? o->mg_sweeps_coarse : 2;
    for (int l = 0; l < s->mg.nlev; l++) {
        vp_mg_level *M = &s->mg.lev[l];
        M->t_smooth = M->t_restrict = M->t_prolong = M->t_direct = 0;
        M->n_visits = 0;
    }
    double t_setup = vp_time_now() - t0, c_setup = vp_fd_cpu_now() - c0;
    const double bnorm = P.bnorm;
    if (o->n_defl > 0 && !o->jacobi && (rc = deflation_sets(s, o, &defl))) goto fail;
    vp_log_debug("solver: set-up %.3f s: the problem %.3f s, the hierarchy %.3f s; deflation %.3f s", t_setup, t_problem,
                 t_setup - t_problem, vp_time_now() - t0 - t_setup);
    vp_cg_opts co = {o->tol > 0 ? o->tol : 1e-8, o->max_iter > 0 ? o->max_iter : 200, o->verbose, !o->jacobi,
                     P.part, P.n_neumann, P.part_count, defl.m > 0 ? &defl : NULL};
    int it = 0;
    double rel = 0, t1 = vp_time_now(), c1 = vp_fd_cpu_now();
    double *x0 = NULL;
    if (o->x0 && bnorm > 0) {
        /* warm start: solve A d = b - A x0 for the correction d, to the same ||r|| <= tol ||b|| */
        x0 = vp_malloc_huge((n + 2) * sizeof *x0);
        if (!x0) goto oom;
#pragma omp parallel for schedule(static)
        for (size_t c = 0; c < n + 2; c++) x0[c] = c && c <= n && L->dg[c] >= 0 && isfinite(o->x0[c]) ? o->x0[c] : 0;
        if ((rc = vp_mg_apply_double(L, x0, x))) {
            free(x0);
            goto fail;
        }
        /* (on a pure-current part A x0 sums to zero like b after its projection: the residual stays in the range) */
#pragma omp parallel for schedule(static)
        for (size_t c = 1; c <= n; c++) b[c] -= x[c];
    }
    rc = vp_cg_solve(&s->mg, &co, b, x, &it, &rel, bnorm);
    const size_t defl_bytes = vp_cg_deflation_bytes(&defl);
    vp_cg_deflation_free(&defl);
    if (x0) {
#pragma omp parallel for schedule(static)
        for (size_t c = 0; c < n + 2; c++) x[c] += x0[c];
        free(x0);
    }
    double t_solve = vp_time_now() - t1, c_solve = vp_fd_cpu_now() - c1;
    /* (b is the CG's residual by now: the work array) */
    const double true_rel = rc ? NAN : true_residual(s, L, x, &P, b);
    if (o->verbose || vp_log_get_level() >= VP_LOG_DEBUG) vp_mg_log_timers(&s->mg);
    if (st) {
        memset(st, 0, sizeof *st);
        st->iterations = it;
        st->rel_residual = rel;
        st->true_rel_residual = true_rel;
        st->converged = rc == VP_OK;
        st->levels = s->mg.nlev;
        st->n_active = nact;
        st->n_floating = P.n_float;
        st->n_floating_parts = P.n_float_parts;
        st->setup_s = t_setup;
        st->solve_s = t_solve;
        st->cpu_setup_s = c_setup;
        st->cpu_solve_s = c_solve;
        /* persistent: fine level + sigma + coarse levels; CG: x, r (double) and p, z (float); the
         * deflation's halo */
        st->bytes = vp_mg_level_bytes(L, 0) + (n + 2) * (sizeof(float) + 2 * sizeof(double) + 2 * sizeof(float)) +
                    vp_mg_bytes(&s->mg) + defl_bytes;
        if (s->nfrac) st->bytes += s->nfrac * (sizeof *s->frac_key + sizeof *s->frac_val) + (L->nrow + 1) * sizeof *s->frow;
    }
    if (rc) goto fail;
    vp_log(o->verbose ? VP_LOG_INFO : VP_LOG_DEBUG,
           "solver: %zu cells, %d levels, %d CG iterations to relative residual %.2e (true %.2e); setup %.2f s, "
           "solve %.2f s",
           nact, s->mg.nlev, it, rel, true_rel, t_setup, t_solve);
    vp_fd_problem_output(s, &P, x, xout);
    vp_fd_problem_free(&P);
    if (own_x) free(x);
    return VP_OK;
oom:
    rc = vp_error_set(VP_ERR_MEM, "solver: out of memory for %zu cells", n);
fail:
    vp_cg_deflation_free(&defl);
    vp_fd_problem_free(&P);
    if (own_x) free(x);
    return rc;
}

vp_status vp_fd_solve_x(vp_fd_system *s, const vp_fd_solve_opts *o, double *x, vp_fd_stats *st)
{
    vp_fd_solve_opts def;
    if (!o) {
        vp_fd_solve_opts_default(&def);
        o = &def;
    }
    int saved = omp_get_max_threads();
    if (o->n_threads > 0) omp_set_num_threads(o->n_threads);
    vp_status rc = solve_impl(s, o, x, st);
    if (o->n_threads > 0) omp_set_num_threads(saved);
    return rc;
}

vp_status vp_fd_solve(vp_fd_system *s, const vp_fd_solve_opts *o, double *phi, vp_fd_stats *st)
{
    const vp_mg_level *L = &s->fine;
    double *x = vp_malloc_huge((L->ncell + 2) * sizeof *x);
    if (!x) return vp_error_set(VP_ERR_MEM, "solver: out of memory for %zu cells", L->ncell);
    vp_status rc = vp_fd_solve_x(s, o, x, st);
    if (rc) {
        free(x);
        return rc;
    }
    const size_t n0 = (size_t)s->nfull[0], n1 = (size_t)s->nfull[1], total = n0 * n1 * (size_t)s->nfull[2];
#pragma omp parallel for schedule(static)
    for (size_t c = 0; c < total; c++) phi[c] = NAN;
    const size_t m1 = (size_t)L->n[1];
#pragma omp parallel for schedule(dynamic, 16)
    for (size_t r = 0; r < L->nrow; r++) {
        size_t len = L->off[r + 1] - L->off[r];
        size_t f0 = (size_t)s->lo[0] + (size_t)L->a[r] + n0 * ((size_t)s->lo[1] + r % m1 + n1 * ((size_t)s->lo[2] + r / m1));
        memcpy(phi + f0, x + L->off[r], len * sizeof *phi);
    }
    free(x);
    return VP_OK;
}
