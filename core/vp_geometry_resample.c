/* A sub-voxel geometry carried to another grid of the same space (voxphantom resample): each field
 * interpolated trilinearly from the old voxel values at the new voxel centres, block by block of
 * the new grid, with the narrow-band layout kept (a new block is allocated only where its
 * interpolation reads allocated old blocks, and kept unless its values and the voxels around it
 * lie beyond the band on one side of every level: block_constant). */
#include "vp_geometry.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Old continuous index of new voxel index x along an axis: a + b x, clamped to the old centres'
 * span [0, n - 1] (the new grid's outermost centres may lie up to half an old voxel beyond it,
 * where the old grid has no value: they take the edge's, as the labels' nearest voxel does). */
typedef struct {
    double a[3], b[3];
    int n[3];
} index_map;

/* Per axis, for the 8 voxels of a new block along it: the old voxel below (base) and the weight
 * of the one above. */
typedef struct {
    int base[3][VP_LS_DIM];
    double w[3][VP_LS_DIM];
} block_weights;

static void weights_of(const index_map *m, const int blk[3], block_weights *bw)
{
    for (int a = 0; a < 3; a++)
        for (int q = 0; q < VP_LS_DIM; q++) {
            double x = m->a[a] + m->b[a] * (blk[a] * VP_LS_DIM + q);
            x = x < 0 ? 0 : x > m->n[a] - 1 ? m->n[a] - 1 : x;
            double fl = floor(x);
            bw->base[a][q] = (int)fl;
            bw->w[a][q] = x - fl;
        }
}

/* The old blocks a new block's interpolation reads, per axis [lo, hi] in block coordinates. */
static void footprint(const block_weights *bw, int lo[3], int hi[3])
{
    for (int a = 0; a < 3; a++) {
        lo[a] = bw->base[a][0] >> VP_LS_LOG2; /* base grows with q: the map is increasing */
        hi[a] = (bw->base[a][VP_LS_DIM - 1] + 1) >> VP_LS_LOG2;
    }
}

/* Whether the new block must be allocated: its footprint holds an allocated old block, or old
 * constants on both sides of one of the field's levels (then the values cross it inside). */
static int block_needed(const vp_geom_field *F, const block_weights *bw)
{
    int lo[3], hi[3];
    footprint(bw, lo, hi);
    unsigned above = 0, below = 0; /* bit l: a constant above / below level l */
    for (int bk = lo[2]; bk <= hi[2]; bk++)
        for (int bj = lo[1]; bj <= hi[1]; bj++)
            for (int bi = lo[0]; bi <= hi[0]; bi++) {
                float c = 0.0f;
                if (vp_levelset_block(&F->ls, bi, bj, bk, &c)) return 1;
                for (int l = 0; l < F->nlevel; l++) {
                    above |= (unsigned)(c > F->level[l]) << l;
                    below |= (unsigned)(c < F->level[l]) << l;
                }
            }
    return (above & below) != 0;
}

/* Old value at voxel (i,j,k); *exact is cleared where it is a block's constant (a value that is
 * only known to lie further than the band from every level, on the constant's side). */
static inline float old_value(const vp_levelset *ls, int i, int j, int k, int *exact)
{
    float c = 0.0f;
    const float *b = vp_levelset_block(ls, i >> VP_LS_LOG2, j >> VP_LS_LOG2, k >> VP_LS_LOG2, &c);
    if (!b) {
        *exact = 0;
        return c;
    }
    return b[(i & 7) + 8 * ((j & 7) + 8 * (k & 7))];
}

/* The interpolated value at voxel (i,j,k) of a new block. *proved is lowered, where the value
 * reads a constant old voxel, to the smallest distance from a level that the interpolation of the
 * true old values keeps: the exact ones' distances and, for each constant, the band (every old
 * voxel nearer a level than the band holds its exact value), when all the voxels read lie on one
 * side of the level; 0 when they straddle it. */
static float interp(const vp_geom_field *F, const block_weights *bw, int i, int j, int k, double band, double *proved)
{
    const int q[3] = {i, j, k};
    float v[8];
    double w[8], s = 0;
    int exact[8], all_exact = 1;
    for (int c = 0; c < 8; c++) {
        const int d[3] = {c & 1, (c >> 1) & 1, c >> 2};
        w[c] = 1;
        for (int a = 0; a < 3; a++) w[c] *= d[a] ? bw->w[a][q[a]] : 1 - bw->w[a][q[a]];
        exact[c] = 1;
        v[c] = w[c] == 0 ? 0.0f /* not read (a new centre on an old one's plane) */
                         : old_value(&F->ls, bw->base[0][i] + d[0], bw->base[1][j] + d[1], bw->base[2][k] + d[2],
                                     &exact[c]);
        s += w[c] * v[c];
        all_exact &= exact[c];
    }
    for (int l = 0; !all_exact && l < F->nlevel; l++) {
        const float L = F->level[l];
        int up = 0, down = 0;
        double d = 0;
        for (int c = 0; c < 8; c++) {
            if (w[c] == 0) continue;
            up |= v[c] > L, down |= v[c] <= L;
            d += w[c] * (exact[c] ? fabs(v[c] - L) : band);
        }
        if (up && down) d = 0;
        if (d < *proved) *proved = d;
    }
    return (float)s;
}

/* Fills a new block (out: 512 values); returns the band its values prove (interp), at most band. */
static double fill_block(const vp_geom_field *F, const block_weights *bw, double band, float *out)
{
    double proved = band;
    for (int k = 0; k < VP_LS_DIM; k++)
        for (int j = 0; j < VP_LS_DIM; j++)
            for (int i = 0; i < VP_LS_DIM; i++) out[i + VP_LS_DIM * (j + VP_LS_DIM * k)] = interp(F, bw, i, j, k, band, &proved);
    return proved;
}

static void block_of(const vp_levelset *ls, size_t t, int blk[3])
{
    blk[0] = ls->blo[0] + (int)(t % (size_t)ls->bn[0]);
    blk[1] = ls->blo[1] + (int)(t / (size_t)ls->bn[0] % (size_t)ls->bn[1]);
    blk[2] = ls->blo[2] + (int)(t / ((size_t)ls->bn[0] * ls->bn[1]));
}

/* Field f of g on the new grid: its table spans the new voxels whose interpolation reads g's
 * table (beyond it every value is `outside`); need[t] set per new block. */
static vp_status add_field(vp_geometry *out, const vp_geom_field *F, const index_map *m, uint8_t **need,
                           size_t *n_need)
{
    int lo[3], hi[3];
    for (int a = 0; a < 3; a++) {
        /* old voxels [blo * 8, (blo + bn) * 8 - 1], and one more either side for the interpolation */
        double o0 = F->ls.blo[a] * VP_LS_DIM - 1, o1 = (F->ls.blo[a] + F->ls.bn[a]) * VP_LS_DIM;
        lo[a] = F->ls.bn[a] ? (int)floor((o0 - m->a[a]) / m->b[a]) : 0;
        hi[a] = F->ls.bn[a] ? (int)ceil((o1 - m->a[a]) / m->b[a]) : -1;
        /* a table at the old grid's side is read by every new voxel beyond it (the clamp) */
        if (F->ls.bn[a] && F->ls.blo[a] == 0) lo[a] = 0;
        if (F->ls.bn[a] && o1 >= m->n[a]) hi[a] = out->n[a] - 1;
    }
    int f;
    vp_status st = vp_geometry_add_field(out, F->name, lo, hi, F->ls.outside, &f);
    if (st) return st;
    vp_levelset *ls = &out->field[f].ls;
    const size_t nb = (size_t)ls->bn[0] * ls->bn[1] * ls->bn[2];
    *need = calloc(nb ? nb : 1, 1);
    if (!*need) return vp_error_set(VP_ERR_MEM, "geometry resample: out of memory for field '%s'", F->name);
    size_t count = 0;
#pragma omp parallel for schedule(dynamic, 64) reduction(+ : count)
    for (size_t t = 0; t < nb; t++) {
        int blk[3];
        block_weights bw;
        block_of(ls, t, blk);
        weights_of(m, blk, &bw);
        (*need)[t] = (uint8_t)block_needed(F, &bw);
        count += (*need)[t];
        double unused = 0;
        if (!(*need)[t]) /* constants on one side of every level: so is their interpolation */
            ls->cval[t] = interp(F, &bw, VP_LS_DIM / 2, VP_LS_DIM / 2, VP_LS_DIM / 2, 0, &unused);
    }
    *n_need = count;
    return VP_OK;
}

/* Allocates the needed blocks of field f and fills them; *band is lowered to what they prove. */
static vp_status fill_field(vp_geometry *out, int f, const vp_geom_field *F, const index_map *m, const uint8_t *need,
                            size_t n_need, double *band)
{
    vp_levelset *ls = &out->field[f].ls;
    const size_t nb = (size_t)ls->bn[0] * ls->bn[1] * ls->bn[2];
    vp_status st = vp_levelset_reserve(ls, n_need);
    for (size_t t = 0; t < nb && !st; t++) {
        int blk[3];
        block_of(ls, t, blk);
        if (need[t] && !vp_levelset_alloc_block(ls, blk[0], blk[1], blk[2]))
            st = vp_error_set(VP_ERR_MEM, "geometry resample: out of memory for field '%s'", F->name);
    }
    if (st) return st;
    double proved = *band;
#pragma omp parallel for schedule(dynamic, 4) reduction(min : proved)
    for (size_t t = 0; t < nb; t++) {
        if (!need[t]) continue;
        int blk[3];
        block_weights bw;
        block_of(ls, t, blk);
        weights_of(m, blk, &bw);
        double p = fill_block(F, &bw, *band, ls->val + (size_t)ls->idx[t] * VP_LS_VOXELS);
        if (p < proved) proved = p;
    }
    *band = proved;
    return VP_OK;
}

/* Whether block blk of ls (values b) may be one constant: every value further than band from
 * each level of F, all on one side of it, and the voxels around the block (one deep) on that side
 * too. The band alone is what a constant says (vp_levelset.h); the ring keeps every value that
 * the solver reads where a level crosses exact: it composes a crossing from the two centres of
 * a segment and takes the crossing field's gradient over the 2 x 3 x 3 voxels around the face
 * (fd_solver/face_moved.c), all of them next to a voxel on either side, and the proved band
 * (about 2.2 mm, 2 -> 1 mm) is less than a voxel times the steepest slope of the phantom's
 * fields (2.5 near their levels, voxelize/phantom_head_geometry.c): trimmed to the band alone,
 * a block beside a crossing took its constant there and V0 moved in the 7th digit. */
static int block_constant(const vp_levelset *ls, const vp_geom_field *F, const int blk[3], const float *b, double band)
{
    unsigned above = 0; /* bit l: the block lies above level l (else below) */
    for (int l = 0; l < F->nlevel; l++) {
        const double L = F->level[l];
        const int up = b[0] > L;
        for (int q = 0; q < VP_LS_VOXELS; q++)
            if (!(up ? b[q] > L + band : b[q] < L - band)) return 0; /* within the band, across it or NaN */
        above |= (unsigned)up << l;
    }
    const int o[3] = {blk[0] * VP_LS_DIM, blk[1] * VP_LS_DIM, blk[2] * VP_LS_DIM};
    for (int k = -1; k <= VP_LS_DIM; k++)
        for (int j = -1; j <= VP_LS_DIM; j++)
            for (int i = -1; i <= VP_LS_DIM; i++) {
                const int inner = i >= 0 && i < VP_LS_DIM && j >= 0 && j < VP_LS_DIM && k >= 0 && k < VP_LS_DIM;
                if (inner) {
                    i = VP_LS_DIM - 1; /* the block's own values are tested: on to the ring */
                    continue;
                }
                const float v = vp_levelset_get(ls, o[0] + i, o[1] + j, o[2] + k);
                for (int l = 0; l < F->nlevel; l++)
                    if (!(above >> l & 1 ? v > F->level[l] : v < F->level[l])) return 0;
            }
    return 1;
}

/* Gives back the blocks of field f that may be constants (block_constant; band: the final one,
 * proved by every field's fill), each set to its value at the voxel the constants of add_field
 * take: refining allocates every new block whose footprint reads an allocated old one, and most
 * of those lie far from the levels, where a native band holds constants. Such a constant says
 * what the band does: the true value (the interpolation of the old true values) lies on its
 * side, further than the band: the exact values are the ones tested, and a value that reads an
 * old constant keeps at least the proved band on its side (interp). Beyond the band the values
 * decide no tissue and no crossing, so the labels stay. */
static vp_status trim_field(vp_levelset *ls, const vp_geom_field *F, double band)
{
    const size_t nb = (size_t)ls->bn[0] * ls->bn[1] * ls->bn[2];
    const int mid = VP_LS_DIM / 2 + VP_LS_DIM * (VP_LS_DIM / 2 + VP_LS_DIM * (VP_LS_DIM / 2));
    uint8_t *trim = calloc(nb ? nb : 1, 1);
    if (!trim) return vp_error_set(VP_ERR_MEM, "geometry resample: out of memory for field '%s'", F->name);
    /* decided first, applied after: a block's ring reads its neighbours' values */
#pragma omp parallel for schedule(dynamic, 64)
    for (size_t t = 0; t < nb; t++) {
        if (ls->idx[t] < 0) continue;
        int blk[3];
        block_of(ls, t, blk);
        trim[t] = (uint8_t)block_constant(ls, F, blk, ls->val + (size_t)ls->idx[t] * VP_LS_VOXELS, band);
    }
    for (size_t t = 0; t < nb; t++) {
        if (!trim[t]) continue;
        int blk[3];
        block_of(ls, t, blk);
        vp_levelset_set_const(ls, blk[0], blk[1], blk[2], ls->val[(size_t)ls->idx[t] * VP_LS_VOXELS + mid]);
    }
    free(trim);
    return vp_levelset_pack(ls);
}

vp_status vp_geometry_resample(const vp_geometry *g, const vp_grid *gi, const vp_grid *go, double max_bytes,
                               vp_geometry **out)
{
    *out = NULL;
    if (g->released) return vp_error_set(VP_ERR_ARG, "geometry resample: the geometry's values were released");
    index_map m;
    for (int a = 0; a < 3; a++) {
        m.b[a] = go->spacing_mm[a] / gi->spacing_mm[a];
        m.a[a] = (go->origin_mm[a] - gi->origin_mm[a]) / gi->spacing_mm[a];
    }
    m.n[0] = gi->nx, m.n[1] = gi->ny, m.n[2] = gi->nz;
    /* the new blocks cover the old allocated ones, so refining needs at least about the old
     * blocks' bytes times the cube of the ratio: a grid far too fine is refused before the
     * exact count (one pass over its blocks per field) */
    double least = 0;
    for (int f = 0; f < g->n_field; f++)
        least += (double)g->field[f].ls.n_alloc * VP_LS_VOXELS * sizeof(float) / (m.b[0] * m.b[1] * m.b[2]);
    if (max_bytes > 0 && least > max_bytes)
        return vp_error_set(VP_ERR_MEM,
                            "geometry resample: the level sets at %g x %g x %g mm would take about %.3g GB, more than "
                            "the %.3g GB allowed",
                            go->spacing_mm[0], go->spacing_mm[1], go->spacing_mm[2], least / 1e9, max_bytes / 1e9);
    vp_geometry *r = calloc(1, sizeof *r);
    uint8_t **need = calloc((size_t)g->n_field + 1, sizeof *need);
    size_t *n_need = calloc((size_t)g->n_field + 1, sizeof *n_need);
    const int n[3] = {go->nx, go->ny, go->nz};
    vp_status st = !r || !need || !n_need ? vp_error_set(VP_ERR_MEM, "geometry resample: out of memory")
                                          : vp_geometry_init(r, n, g->band_mm);
    for (int f = 0; f < g->n_field && !st; f++) st = add_field(r, &g->field[f], &m, &need[f], &n_need[f]);
    double bytes = 0;
    for (int f = 0; f < g->n_field && !st; f++) bytes += (double)n_need[f] * VP_LS_VOXELS * sizeof(float);
    if (!st && max_bytes > 0 && bytes > max_bytes)
        st = vp_error_set(VP_ERR_MEM,
                          "geometry resample: the level sets at %g x %g x %g mm would take %.3g GB, more than the "
                          "%.3g GB allowed",
                          go->spacing_mm[0], go->spacing_mm[1], go->spacing_mm[2], bytes / 1e9, max_bytes / 1e9);
    double band = g->band_mm;
    for (int f = 0; f < g->n_field && !st; f++) st = fill_field(r, f, &g->field[f], &m, need[f], n_need[f], &band);
    for (int q = 0; q < g->n_rule && !st; q++) st = vp_geometry_add_rule(r, g->rule[q].tissue, g->rule[q].ncond, g->rule[q].cond);
    if (!st && !(band > 0))
        st = vp_error_set(VP_ERR_FORMAT, "geometry resample: a level crosses between old values of which one is a "
                                         "block's constant: the geometry's band does not hold");
    for (int f = 0; f < g->n_field && !st; f++) st = trim_field(&r->field[f].ls, &g->field[f], band);
    if (!st) {
        r->band_mm = band;
        r->n_shell = g->n_shell;
        memcpy(r->shell, g->shell, sizeof r->shell);
        st = vp_geometry_finish(r, NULL);
    }
    for (int f = 0; need && f < g->n_field; f++) free(need[f]);
    free(need), free(n_need);
    if (st && r) vp_geometry_free(r);
    if (st) free(r);
    else *out = r;
    return st;
}
