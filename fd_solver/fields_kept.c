/* |E| kept by the metrics pass for the field writer (vp_solve_output_prepare, vp_solve.h): the
 * metrics pass computes J and E of every row of the domain, and the writer of the default
 * outputs (phi and |E|) would compute the same rows once more for |E| alone. Kept, |E| costs one
 * float a cell of the field box, allocated when the metrics pass starts (after the solve, from
 * the memory the solve's work arrays left in the heap), and the writer reads it back row by
 * row; the rows the metrics pass skips (no cell of a tissue) stay for the writer to compute. */
#include "vp_metrics_box.h"
#include "vp_memory.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

struct vp_kept_fields {
    int lo[3], n[3]; /* the field box: domain cells lo .. lo + n - 1 */
    float *mage;     /* n[0] n[1] n[2] values, x fastest; NULL until the metrics pass */
    uint8_t *done;   /* per row (j, k) of the box: filled by the metrics pass */
};

void vp_field_mage(const float *E, int n, float *out)
{
    for (int i = 0; i < n; i++) {
        const float *e = E + 3 * (size_t)i;
        out[i] = sqrtf(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
    }
}

vp_status vp_solve_kept_want(vp_solution *sol, const int lo[3], const int n[3])
{
    vp_solve_kept_free(sol->kept);
    if (!(sol->kept = calloc(1, sizeof *sol->kept))) return vp_error_set(VP_ERR_MEM, "fields: out of memory");
    memcpy(sol->kept->lo, lo, sizeof sol->kept->lo);
    memcpy(sol->kept->n, n, sizeof sol->kept->n);
    return VP_OK;
}

vp_status vp_solve_kept_alloc(vp_solution *sol)
{
    vp_kept_fields *k = sol->kept;
    if (!k) return VP_OK;
    free(k->mage), free(k->done);
    const size_t nrow = (size_t)k->n[1] * (size_t)k->n[2];
    k->mage = vp_malloc_huge(nrow * (size_t)k->n[0] * sizeof *k->mage);
    k->done = calloc(nrow ? nrow : 1, 1);
    if (k->mage && k->done) return VP_OK;
    free(k->mage), free(k->done);
    k->mage = NULL, k->done = NULL;
    return vp_error_set(VP_ERR_MEM, "fields: out of memory for |E| on %dx%dx%d cells", k->n[0], k->n[1], k->n[2]);
}

void vp_solve_kept_put(const vp_solution *sol, int j, int k, int i0, int i1, const float *E)
{
    const vp_kept_fields *kf = sol->kept;
    if (!kf || !kf->mage || i0 > kf->lo[0] || i1 < kf->lo[0] + kf->n[0]) return;
    const int jj = j - kf->lo[1], kk = k - kf->lo[2];
    if (jj < 0 || kk < 0 || jj >= kf->n[1] || kk >= kf->n[2]) return;
    const size_t r = (size_t)jj + (size_t)kf->n[1] * (size_t)kk;
    vp_field_mage(E + 3 * (size_t)(kf->lo[0] - i0), kf->n[0], kf->mage + r * (size_t)kf->n[0]);
    kf->done[r] = 1;
}

const float *vp_solve_kept_row(const vp_solution *sol, const int lo[3], const int n[3], int j, int k)
{
    const vp_kept_fields *kf = sol->kept;
    if (!kf || !kf->mage || memcmp(kf->lo, lo, sizeof kf->lo) || memcmp(kf->n, n, sizeof kf->n)) return NULL;
    const int jj = j - kf->lo[1], kk = k - kf->lo[2];
    if (jj < 0 || kk < 0 || jj >= kf->n[1] || kk >= kf->n[2]) return NULL;
    const size_t r = (size_t)jj + (size_t)kf->n[1] * (size_t)kk;
    return kf->done[r] ? kf->mage + r * (size_t)kf->n[0] : NULL;
}

void vp_solve_kept_free(vp_kept_fields *k)
{
    if (!k) return;
    free(k->mage), free(k->done);
    free(k);
}
