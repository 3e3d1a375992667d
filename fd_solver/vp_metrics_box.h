/* The metrics of a solution box by box, for a solve distributed over MPI ranks (the PETSc
 * backend): each rank accumulates the cells it owns and the sums, counts and order statistics are
 * reduced over the ranks. The native solver runs the same code on one box, the whole grid, with
 * nothing to reduce (fd_solver/metrics.c, fields.c), so both backends have one definition of
 * every metric.
 *
 * What a rank must hold for its owned box lo .. hi - 1 (domain grid cells):
 *   - labels (and the regions layer, when the volume has one) on the box the arrays cover,
 *     alo .. alo + an - 1, which holds the owned box (vp_metrics_box below);
 *   - for the fields callback, J and E of every owned cell: the potential and the face
 *     conductances of the owned box and of a one-cell halo around it (the one-cell stencil of
 *     vp_field_rows_get), with the electrode faces of its cells;
 *   - for the power pass (vp_solve_power_box), the potential and face conductances of the owned
 *     box and the one-cell halo on its + sides (every face is counted once, by its lower cell),
 *     the electrode faces of its cells and the sigma of every tissue.
 * The PETSc backend's owned boxes are the DMDA's parts (vp_petsc_own_box); its system and
 * potential are those of the owned box widened by VP_SV_MAXW + 3 cells (fd_solver/solve_petsc_out.c),
 * the labels the whole domain's (alo 0, an the grid) or, with the label file read by box, the
 * rank's box of the domain that system was built from (vp_solve_domain_view, solve_part.h). */
#ifndef VP_METRICS_BOX_H
#define VP_METRICS_BOX_H

#include "vp_solve.h"

#ifdef __cplusplus
extern "C" {
#endif

/* How the boxes' partial results meet: sum adds x over every box in place (NULL: one box);
 * kth returns the k-th smallest (0-based) of the values of all boxes, x holding this box's n
 * values (NULL: one box, x is sorted by the caller). */
typedef struct {
    void (*sum)(void *ctx, double *x, size_t n);
    float (*kth)(void *ctx, float *x, size_t n, size_t k);
    void *ctx;
} vp_metrics_reduce;

/* One rank's part of the domain grid for the metrics. */
typedef struct {
    int lo[3], hi[3];        /* the owned cells, hi exclusive */
    int alo[3], an[3];       /* the cells the arrays cover (x fastest), a box holding lo .. hi - 1 */
    const uint16_t *labels;  /* the domain's labels on that box */
    const uint16_t *regions; /* the regions layer on that box, or NULL */
    vp_field_row_fn fields;  /* J, E of owned cells of a row, in domain grid coordinates */
    const void *fields_ctx;
} vp_metrics_box;

/* The tissue and region rows and the grey-matter |E| percentiles of sol (after the power pass)
 * from box b, reduced by red (collective when red reduces). */
VP_INTERNAL vp_status vp_solve_metrics_box(vp_solution *sol, const vp_labels *v, const vp_metrics_box *b,
                                      const vp_metrics_reduce *red);
/* The power pass (vp_solve_power) over the stored cells of lo .. hi - 1 and the electrode faces
 * of those cells, reduced by red. */
VP_INTERNAL vp_status vp_solve_power_box(vp_solution *sol, const int lo[3], const int hi[3], const vp_metrics_reduce *red);

/* |E| kept for the field writer (fd_solver/fields_kept.c, vp_solve_output_prepare): want records
 * the field box (lo .. lo + n - 1), alloc makes its array when the metrics pass starts (nothing
 * without want), put stores |E| of row (j, k) from E of its cells i0 .. i1 - 1, row gives the
 * kept |E| of the box's row (j, k) on the field box lo, n, or NULL where it was not kept (another
 * box, a row the metrics pass skipped). */
VP_INTERNAL vp_status vp_solve_kept_want(vp_solution *sol, const int lo[3], const int n[3]);
VP_INTERNAL vp_status vp_solve_kept_alloc(vp_solution *sol);
VP_INTERNAL void vp_solve_kept_put(const vp_solution *sol, int j, int k, int i0, int i1, const float *E);
VP_INTERNAL const float *vp_solve_kept_row(const vp_solution *sol, const int lo[3], const int n[3], int j, int k);
VP_INTERNAL void vp_solve_kept_free(vp_kept_fields *k);
/* |E| of n cells from their E (3 floats each): the writer's and the kept |E| alike. */
VP_INTERNAL void vp_field_mage(const float *E, int n, float *out);
/* on: vp_field_rows_get takes every cell through its general code, without the common-cell path
 * (tests compare the two; fd_solver/fields.c) */
VP_INTERNAL void vp_field_rows_general_only(vp_field_rows *fr, int on);

#ifdef __cplusplus
}
#endif
#endif
