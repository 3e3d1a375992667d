/* Preconditioned conjugate gradients (Hestenes & Stiefel 1952) on the fine level, with the
 * multigrid cycle (or Jacobi, for reference) as preconditioner. Storage after the memory budget:
 * x and r in double (their updates decide the attainable residual), the search direction p and
 * the preconditioned residual z in float. No q = A p is stored: one pass computes p . A p from
 * the faces (vp_mg_energy), the next computes A p in double while it updates x and r
 * (vp_mg_cg_update), which moves as many bytes as storing q and reading it back and saves its 8
 * bytes per cell.
 * Reductions in double, in blocks whose sums are added in a fixed order (vp_blocksum.h): a solve
 * gives the same result bit for bit on any number of threads. */
#include <math.h>
#include <stdlib.h>

#include "vp_blocksum.h"
#include "vp_log.h"
#include "vp_mg.h"

typedef struct {
    const double *r;
    float *z;
    const vp_cg_opts *o;
    const double *mean; /* z's mean on each part, or NULL: not projected */
} dot_job;

/* cells lo + 1 .. hi (cell indices start at 1) */
VP_MG_KERNEL static void dot_block(void *ctx, size_t lo, size_t hi, double *acc)
{
    const dot_job *d = ctx;
    const double *r = d->r;
    const float *z = d->z;
    double s = 0;
#pragma omp simd reduction(+ : s)
    for (size_t i = lo + 1; i <= hi; i++) s += r[i] * z[i];
    *acc = s;
}

double vp_mg_dot(size_t n, const double *r, const float *z)
{
    dot_job d = {.r = r, .z = (float *)z};
    double s;
    vp_blocksum(n, VP_MG_CHUNK, 1, n > VP_MG_PAR_MIN, dot_block, &d, &s);
    return s;
}

/* the sum of z over the cells of the one pure-current part (a select, not a branch: the loop
 * vectorises) */
VP_MG_KERNEL static void part_sum_block(void *ctx, size_t lo, size_t hi, double *acc)
{
    const dot_job *d = ctx;
    const int32_t *part = d->o->part;
    const float *z = d->z;
    double s = 0;
#pragma omp simd reduction(+ : s)
    for (size_t i = lo + 1; i <= hi; i++) {
        const float zi = z[i]; /* (read unconditionally: a conditional load keeps the loop scalar) */
        s += (double)(part[i] >= 0 ? zi : 0.0f);
    }
    *acc = s;
}

/* z -= its part's mean, then r . z. With one part (one body: the usual case) the mean is one
 * number and the loop vectorises; with several it is looked up per cell. (A cell outside every
 * part keeps z: z - 0 in double rounds back to it.) */
VP_MG_KERNEL static void project_block(void *ctx, size_t lo, size_t hi, double *acc)
{
    const dot_job *d = ctx;
    const int32_t *part = d->o->part;
    const double *r = d->r;
    float *z = d->z;
    double s = 0;
    if (d->o->nparts == 1) {
        const double m0 = d->mean[0];
#pragma omp simd reduction(+ : s)
        for (size_t i = lo + 1; i <= hi; i++) {
            const float v = part[i] >= 0 ? (float)(z[i] - m0) : z[i];
            z[i] = v;
            s += r[i] * v;
        }
    } else {
        for (size_t i = lo + 1; i <= hi; i++) {
            if (part[i] >= 0) z[i] = (float)(z[i] - d->mean[part[i]]);
            s += r[i] * z[i];
        }
    }
    *acc = s;
}

/* z -= its mean on each pure-current part; returns r . z after. One part (the usual case: one
 * body) takes two parallel passes; several take a serial sum first. */
static double project_dot(const vp_cg_opts *o, size_t n, const double *r, float *z)
{
    if (!o->nparts) return vp_mg_dot(n, r, z);
    const int par = n > VP_MG_PAR_MIN;
    dot_job d = {.r = r, .z = z, .o = o};
    double one = 0, *sum = &one;
    if (o->nparts == 1) {
        vp_blocksum(n, VP_MG_CHUNK, 1, par, part_sum_block, &d, &one);
    } else {
        if (!(sum = calloc((size_t)o->nparts, sizeof *sum))) return vp_mg_dot(n, r, z);
        for (size_t i = 1; i <= n; i++)
            if (o->part[i] >= 0) sum[o->part[i]] += z[i];
    }
    for (int q = 0; q < o->nparts; q++) sum[q] /= o->part_count[q];
    d.mean = sum;
    double rz;
    vp_blocksum(n, VP_MG_CHUNK, 1, par, project_block, &d, &rz);
    if (sum != &one) free(sum);
    return rz;
}

static void jacobi(const vp_mg_level *L, const float *invd, const double *r, float *z)
{
#pragma omp parallel for schedule(static)
    for (size_t i = 1; i <= L->ncell; i++) z[i] = (float)(invd[i] * r[i]);
}

/* z = M r; returns r . z (from the cycle's last sweep when no projection follows) */
static double precondition(vp_mg *mg, const vp_cg_opts *o, const float *invd, double *r, float *z)
{
    const size_t n = mg->lev[0].ncell;
    const int defl = o->use_mg && o->defl && o->defl->m > 0;
    if (o->use_mg && !o->nparts) return defl ? vp_cg_deflation_apply(o->defl, mg, r, z) : vp_mg_precondition_dot(mg, r, z);
    if (defl) vp_cg_deflation_apply(o->defl, mg, r, z);
    else if (o->use_mg) vp_mg_precondition(mg, r, z);
    else jacobi(&mg->lev[0], invd, r, z);
    return project_dot(o, n, r, z);
}

vp_status vp_cg_solve(vp_mg *mg, const vp_cg_opts *o, double *r, double *x, int *it, double *rel, double bnorm)
{
    const vp_mg_level *L = &mg->lev[0];
    const size_t n = L->ncell;
    float *z = vp_calloc_huge(n + 2, sizeof *z);
    float *p = vp_calloc_huge(n + 2, sizeof *p), *invd = NULL;
    if (!z || !p) {
        free(z);
        free(p);
        return vp_error_set(VP_ERR_MEM, "solver: out of memory for CG vectors (%zu cells)", n);
    }
    *it = 0;
    *rel = 0;
    if (!o->use_mg) {
        invd = calloc(n + 2, sizeof *invd);
        if (!invd) {
            free(z), free(p);
            return vp_error_set(VP_ERR_MEM, "solver: out of memory for CG vectors (%zu cells)", n);
        }
#pragma omp parallel for schedule(dynamic, 16)
        for (size_t r0 = 0; r0 < L->nrow; r0++) {
            vp_mg_seg seg[9];
            int ns = vp_mg_row_segments(L, r0, p, seg);
            for (int k = 0; k < ns; k++)
                for (long t = 0; t < seg[k].hi - seg[k].lo; t++) {
                    double d, od;
                    vp_mg_seg_cell(&seg[k], t, &d, &od);
                    invd[seg[k].s + t] = (seg[k].dg[t] >= 0 && d > 0) ? (float)(1.0 / d) : 0.0f;
                }
        }
    }
#pragma omp parallel for schedule(static)
    for (size_t i = 0; i < n + 2; i++) x[i] = 0;
    vp_status st = VP_OK;
    if (bnorm == 0) goto done;
    const int lvl = o->verbose ? VP_LOG_INFO : VP_LOG_DEBUG;
    double rz = precondition(mg, o, invd, r, z);
#pragma omp parallel for schedule(static)
    for (size_t i = 0; i < n + 2; i++) p[i] = z[i];
    double relres = 1;
    for (int k = 1; k <= o->max_iter; k++) {
        /* (p . A p only sets the step: its float terms perturb alpha as little as p's own rounding) */
        double pq = vp_mg_energy(L, p);
        /* both curvatures must be positive: p'Ap for the system, r'z for the preconditioner */
        if (!(pq > 0) || !(rz > 0) || !isfinite(rz)) {
            st = vp_error_set(VP_ERR_NUMERIC, "solver: CG breakdown at iteration %d (p'Ap = %g, r'z = %g): the "
                              "system or the preconditioner is not positive definite", k, pq, rz);
            goto done;
        }
        const double alpha = rz / pq;
        const double rr = vp_mg_cg_update(L, p, alpha, x, r);
        relres = sqrt(rr) / bnorm;
        *it = k;
        *rel = relres;
        vp_log(lvl, "solver: CG iteration %d, relative residual %.3e", k, relres);
        if (relres <= o->tol) goto done;
        double rz1 = precondition(mg, o, invd, r, z);
        const double beta = rz1 / rz;
        rz = rz1;
#pragma omp parallel for schedule(dynamic, VP_MG_CHUNK)
        for (size_t i = 1; i <= n; i++) p[i] = (float)(z[i] + beta * p[i]);
    }
    st = vp_error_set(VP_ERR_NUMERIC, "solver: no convergence: relative residual %.3e after %d CG iterations "
                      "(tolerance %.1e); raise --max-iter or check the conductivities", relres, o->max_iter, o->tol);
done:
    free(z);
    free(p);
    free(invd);
    return st;
}
