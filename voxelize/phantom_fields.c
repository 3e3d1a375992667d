/* Narrow-band sampling of a continuous phantom field into 8^3 blocks: the block centre decides
 * (far from every level: one constant), the blocks near a level are sampled voxel by voxel. */
#include "phantom_fields.h"

#include <math.h>
#include <stdlib.h>

vp_status ph_field_add(vp_geometry *g, const vp_grid *grid, const char *name, const double lo_mm[3],
                       const double hi_mm[3], float outside, const float *levels, int nlevel, double lipschitz,
                       ph_field_fn fn, const void *ctx, int *index)
{
    int lo[3], hi[3];
    double hmax = 0;
    for (int a = 0; a < 3; a++) {
        lo[a] = (int)floor((lo_mm[a] - grid->origin_mm[a]) / grid->spacing_mm[a]) - 1;
        hi[a] = (int)ceil((hi_mm[a] - grid->origin_mm[a]) / grid->spacing_mm[a]) + 1;
        if (grid->spacing_mm[a] > hmax) hmax = grid->spacing_mm[a];
    }
    int f;
    vp_status st = vp_geometry_add_field(g, name, lo, hi, outside, &f);
    if (st) return st;
    vp_levelset *ls = &g->field[f].ls;
    const size_t nb = (size_t)ls->bn[0] * ls->bn[1] * ls->bn[2];
    const double reach = lipschitz * 0.5 * (VP_LS_DIM - 1) * sqrt(3.0) * hmax + g->band_mm;
    const double reach_q = lipschitz * 0.5 * (VP_LS_DIM / 2 - 1) * sqrt(3.0) * hmax + g->band_mm;
    uint8_t *need = malloc(nb ? nb : 1);
    if (!need) return vp_error_set(VP_ERR_MEM, "phantom: out of memory for field '%s'", name);
    /* 1. each block's centre value: a constant, or a block to sample */
#pragma omp parallel for schedule(dynamic, 64)
    for (size_t t = 0; t < nb; t++) {
        int bi = ls->blo[0] + (int)(t % (size_t)ls->bn[0]);
        int bj = ls->blo[1] + (int)((t / (size_t)ls->bn[0]) % (size_t)ls->bn[1]);
        int bk = ls->blo[2] + (int)(t / ((size_t)ls->bn[0] * ls->bn[1]));
        double p[3];
        vp_grid_to_world(grid, bi * VP_LS_DIM + 3.5, bj * VP_LS_DIM + 3.5, bk * VP_LS_DIM + 3.5, p);
        double v = fn(p, ctx);
        int near = 0;
        for (int l = 0; l < nlevel; l++) near |= fabs(v - levels[l]) <= reach;
        /* a level crossing the block is caught by the corners even where the field is steeper
         * than the Lipschitz bound says (first-order ellipsoid distances deep inside) */
        for (int q = 0; q < 8 && !near; q++) {
            double pc[3];
            vp_grid_to_world(grid, bi * VP_LS_DIM + (VP_LS_DIM - 1) * (q & 1), bj * VP_LS_DIM + (VP_LS_DIM - 1) * (q >> 1 & 1),
                             bk * VP_LS_DIM + (VP_LS_DIM - 1) * (q >> 2), pc);
            double vc = fn(pc, ctx);
            for (int l = 0; l < nlevel; l++) near |= (vc > levels[l]) != (v > levels[l]) || fabs(vc - levels[l]) <= g->band_mm;
        }
        /* near: test the eight 4^3 quarters, whose reach is half as long, before sampling */
        for (int q = 0; q < 8 && near == 1; q++) {
            double pq[3];
            vp_grid_to_world(grid, bi * VP_LS_DIM + 1.5 + 4 * (q & 1), bj * VP_LS_DIM + 1.5 + 4 * (q >> 1 & 1),
                             bk * VP_LS_DIM + 1.5 + 4 * (q >> 2), pq);
            double vq = fn(pq, ctx);
            for (int l = 0; l < nlevel; l++) near |= (fabs(vq - levels[l]) <= reach_q) << 1;
        }
        need[t] = (uint8_t)(near >> 1);
        ls->cval[t] = (float)v; /* a far block: every voxel is on the centre's side of every level */
    }
    /* 2. allocate (the block pool is not thread-safe), 3. sample */
    for (size_t t = 0; t < nb; t++) {
        if (!need[t]) continue;
        int bi = ls->blo[0] + (int)(t % (size_t)ls->bn[0]);
        int bj = ls->blo[1] + (int)((t / (size_t)ls->bn[0]) % (size_t)ls->bn[1]);
        int bk = ls->blo[2] + (int)(t / ((size_t)ls->bn[0] * ls->bn[1]));
        if (!vp_levelset_alloc_block(ls, bi, bj, bk)) {
            free(need);
            return vp_error_set(VP_ERR_MEM, "phantom: out of memory for field '%s'", name);
        }
    }
    st = vp_levelset_pack(ls); /* the pool grew by doubling: give the rest back */
    if (st) {
        free(need);
        return st;
    }
#pragma omp parallel for schedule(dynamic, 4)
    for (size_t t = 0; t < nb; t++) {
        if (!need[t]) continue;
        int bi = ls->blo[0] + (int)(t % (size_t)ls->bn[0]);
        int bj = ls->blo[1] + (int)((t / (size_t)ls->bn[0]) % (size_t)ls->bn[1]);
        int bk = ls->blo[2] + (int)(t / ((size_t)ls->bn[0] * ls->bn[1]));
        float *b = ls->val + (size_t)ls->idx[t] * VP_LS_VOXELS;
        for (int k = 0; k < VP_LS_DIM; k++)
            for (int j = 0; j < VP_LS_DIM; j++)
                for (int i = 0; i < VP_LS_DIM; i++) {
                    double p[3];
                    vp_grid_to_world(grid, bi * VP_LS_DIM + i, bj * VP_LS_DIM + j, bk * VP_LS_DIM + k, p);
                    b[i + VP_LS_DIM * (j + VP_LS_DIM * k)] = (float)fn(p, ctx);
                }
    }
    free(need);
    *index = f;
    return VP_OK;
}
