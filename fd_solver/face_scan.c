/* The row scan of the face cache's build (face_scan.h). */
#include "face_scan.h"

#include <stdlib.h>
#include <string.h>


/* Whether all n values of x lie strictly on one side of each of F's levels (comparisons only:
 * the loops vectorize). */
static int values_still(const vp_geom_field *F, const float *x, int n)
{
    for (int l = 0; l < F->nlevel; l++) {
        const float L = F->level[l];
        int above = 1, below = 1;
        for (int q = 0; q < n; q++) above &= x[q] > L, below &= x[q] < L;
        if (!above && !below) return 0;
    }
    return 1;
}

/* The side bits of a field's value v. */
static inline uint64_t side_of(const vp_geom_field *F, int bit, float v)
{
    uint64_t s = 0;
    for (int l = 0; l < F->nlevel; l++) s |= (uint64_t)(v > F->level[l]) << (bit + l);
    return s;
}

/* (face_scan.h) */
void vp_fs_side_bits_make(const vp_geometry *geo, vp_fs_side_bits *sb)
{
    int b = 0;
    sb->alloc = sb->cside = sb->still = sb->sside = NULL;
    sb->blk = NULL;
    sb->bit[0] = 0; /* (no fields: every signature 0) */
    for (int f = 0; f < geo->n_field; f++) sb->bit[f] = b, b += geo->field[f].nlevel;
    if (b > 64) {
        sb->bit[0] = -1;
        return;
    }
    const size_t nb = (size_t)geo->nb[0] * geo->nb[1] * geo->nb[2];
    sb->alloc = malloc((nb ? nb : 1) * sizeof *sb->alloc), sb->cside = malloc((nb ? nb : 1) * sizeof *sb->cside);
    if (!sb->alloc || !sb->cside) {
        free(sb->alloc), free(sb->cside), sb->alloc = sb->cside = NULL;
        return;
    }
    /* 4 bytes per field and block (about 10 MB for the 1 mm head's 21 fields), held while the cache is built */
    sb->blk = geo->n_field ? malloc((nb ? nb : 1) * (size_t)geo->n_field * sizeof *sb->blk) : NULL;
    sb->still = sb->blk ? malloc((nb ? nb : 1) * sizeof *sb->still) : NULL;
    sb->sside = sb->still ? malloc((nb ? nb : 1) * sizeof *sb->sside) : NULL;
    if (!sb->sside) free(sb->blk), free(sb->still), sb->blk = NULL, sb->still = NULL;
#pragma omp parallel for schedule(dynamic, 4096)
    for (size_t q = 0; q < nb; q++) {
        const int bi = (int)(q % (size_t)geo->nb[0]), bj = (int)(q / geo->nb[0] % (size_t)geo->nb[1]),
                  bk = (int)(q / ((size_t)geo->nb[0] * geo->nb[1]));
        uint64_t al = 0, cs = 0, still = 0, ss = 0;
        for (int f = 0; f < geo->n_field; f++) {
            float cv = 0.0f;
            const vp_geom_field *F = &geo->field[f];
            const vp_levelset *ls = &F->ls;
            const float *b = vp_levelset_block(ls, bi, bj, bk, &cv);
            if (b) al |= 1ull << f;
            else cs |= side_of(F, sb->bit[f], cv);
            if (sb->still && (b ? values_still(F, b, VP_LS_VOXELS) : values_still(F, &cv, 1)))
                still |= 1ull << f, ss |= side_of(F, sb->bit[f], b ? b[0] : cv);
            vp_face_blk *e = sb->blk ? &sb->blk[q * (size_t)geo->n_field + (size_t)f] : NULL;
            if (e && b) e->q = (int32_t)((b - ls->val) / VP_LS_VOXELS);
            else if (e) e->c = cv;
        }
        sb->alloc[q] = al, sb->cside[q] = cs;
        if (sb->still) sb->still[q] = still, sb->sside[q] = ss;
    }
}

/* (face_scan.h) */
void vp_fs_row_side(const vp_face_geom *m, const vp_fs_side_bits *sb, int a, int n, int j, int k, uint64_t *out)
{
    const vp_geometry *geo = m->geo;
    const int *off = m->dom->off, J = j + off[1], K = k + off[2];
    const int bj = J >> VP_LS_LOG2, bk = K >> VP_LS_LOG2;
    for (int x = 0; x < n;) {
        const int I = a + x + off[0], bi = I >> VP_LS_LOG2;
        const int run = 8 - (I & 7) < n - x ? 8 - (I & 7) : n - x;
        const int in = sb->alloc && (unsigned)bi < (unsigned)geo->nb[0] && (unsigned)bj < (unsigned)geo->nb[1] &&
                       (unsigned)bk < (unsigned)geo->nb[2];
        const size_t q = in ? (size_t)bi + (size_t)geo->nb[0] * ((size_t)bj + (size_t)geo->nb[1] * bk) : 0;
        /* the fields that keep their sides throughout the block (sb->still) as the constant ones */
        const uint64_t cs = in ? sb->cside[q] | (sb->still ? sb->sside[q] : 0) : 0;
        for (int y = 0; y < run; y++) out[x + y] = cs;
        for (uint64_t mk = in ? sb->alloc[q] & ~(sb->still ? sb->still[q] : 0) : vp_fg_all(geo); mk; mk &= mk - 1) {
            const int f = __builtin_ctzll(mk);
            const vp_geom_field *F = &geo->field[f];
            float cv = 0.0f;
            const float *b = vp_levelset_block(&F->ls, bi, bj, bk, &cv);
            if (!b) {
                const uint64_t s = side_of(F, sb->bit[f], cv);
                for (int y = 0; y < run; y++) out[x + y] |= s;
                continue;
            }
            const float *v = b + (I & 7) + VP_LS_DIM * ((J & 7) + VP_LS_DIM * (K & 7));
            for (int l = 0; l < F->nlevel; l++) {
                const float L = F->level[l];
                const int sh = sb->bit[f] + l;
                for (int y = 0; y < run; y++) out[x + y] |= (uint64_t)(v[y] > L) << sh;
            }
        }
        x += run;
    }
}

/* (face_scan.h) */
void vp_fs_plain_row(const vp_domain *d, const uint8_t *cond, int a, int len, int j, int k, uint8_t *out)
{
    const vp_grid *g = &d->grid;
    const ptrdiff_t sy = g->nx, sz = (ptrdiff_t)g->nx * g->ny, st[3] = {1, sy, sz};
    const uint16_t *row = d->labels + vp_grid_index(g, a, j, k);
    const int okj = j >= 1 && j + 1 < g->ny, okk = k >= 1 && k + 1 < g->nz;
    /* per axis: whether the row's cells can have one (the axis's + neighbour and the ring's
     * tangential steps inside the grid), the ring's four offsets, and the cells i allowed: i + 1 <
     * nx along x, 1 <= i <= nx - 2 where x is tangential */
    const int row_ok[3] = {okj && okk, j + 1 < g->ny && okk, k + 1 < g->nz && okj};
    const ptrdiff_t ring[3][4] = {{-sy, sy, -sz, sz}, {-sz, sz, -1, 1}, {-1, 1, -sy, sy}};
    const int ilo[3] = {0, 1, 1}, ihi[3] = {g->nx - 2, g->nx - 2, g->nx - 2};
    memset(out, 0, (size_t)len);
    for (int axis = 0; axis < 3; axis++) {
        if (!row_ok[axis]) continue;
        const ptrdiff_t sa = st[axis], *e = ring[axis];
        const int t0 = ilo[axis] - a > 0 ? ilo[axis] - a : 0, t1 = ihi[axis] - a + 1 < len ? ihi[axis] - a + 1 : len;
        const uint8_t bit = (uint8_t)(1u << axis);
        /* first the faces whose ring is the cell's own tissue (nearly all plain faces): label
         * comparisons only, which vectorize; then the others, looking up whether the ring conducts */
        for (int t = t0; t < t1; t++) {
            const uint16_t l = row[t];
            const int ok = (row[t + sa] == l) & (row[t + e[0]] == l) & (row[t + e[0] + sa] == l) &
                           (row[t + e[1]] == l) & (row[t + e[1] + sa] == l) & (row[t + e[2]] == l) &
                           (row[t + e[2] + sa] == l) & (row[t + e[3]] == l) & (row[t + e[3] + sa] == l) & (l != 0);
            out[t] |= (uint8_t)(ok << axis);
        }
        for (int t = t0; t < t1; t++) {
            if (out[t] & bit) continue;
            const uint16_t *p = row + t;
            int ok = p[0] == p[sa];
            for (int q = 0; q < 4; q++) {
                const uint16_t *x = p + e[q];
                ok &= (x[0] == x[sa]) & cond[x[0]];
            }
            out[t] |= ok ? bit : 0;
        }
    }
}

