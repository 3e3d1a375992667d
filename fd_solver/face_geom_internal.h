/* The parts of a face composition (vp_face_geom.h) that fd_solver/face_cache.c assembles in its
 * own order: the face's own pieces and aperture, the donor geometry of a cut face (moved once
 * per face, however many faces ask), and the directions from which a face may receive. */
#ifndef VP_FACE_GEOM_INTERNAL_H
#define VP_FACE_GEOM_INTERNAL_H

#include "vp_face_geom.h"

#include <string.h>

/* The field values of one voxel, each gathered on first use (bit f of have) and shared by the
 * faces that meet there. */
typedef struct {
    uint64_t have;
    float v[VP_GEOM_MAX_FIELDS];
} vp_fg_vals;

static inline uint64_t vp_fg_all(const vp_geometry *g) { return g->n_field >= 64 ? ~0ull : (1ull << g->n_field) - 1; }

_Static_assert(sizeof(vp_face_blk) == sizeof(float), "vp_fg_get copies a block's entries as its constants");

/* The dual cells' loops in an AVX2 version beside the baseline one, as fd_solver/vp_mg.h's
 * VP_MG_KERNEL ("avx2" implies no FMA: both versions give the same values) */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(VP_MG_NO_CLONES)
#define VP_FG_KERNEL __attribute__((target_clones("avx2", "default")))
#else
#define VP_FG_KERNEL
#endif

/* x's values at label voxel P of the fields of mask (the others as they are), as
 * vp_levelset_get reads them: from m's block table where it has one (vp_face_geom.blk). */
static inline const float *vp_fg_get(const vp_face_geom *m, vp_fg_vals *x, const int P[3], uint64_t mask)
{
    const vp_geometry *g = m->geo;
    uint64_t miss = mask & ~x->have;
    if (miss && m->blk) {
        const int bi = P[0] >> VP_LS_LOG2, bj = P[1] >> VP_LS_LOG2, bk = P[2] >> VP_LS_LOG2;
        if ((unsigned)bi < (unsigned)g->nb[0] && (unsigned)bj < (unsigned)g->nb[1] && (unsigned)bk < (unsigned)g->nb[2]) {
            const size_t q = (size_t)bi + (size_t)g->nb[0] * ((size_t)bj + (size_t)g->nb[1] * (size_t)bk);
            const size_t off = (size_t)(P[0] & 7) + 8 * ((size_t)(P[1] & 7) + 8 * (size_t)(P[2] & 7));
            const vp_face_blk *e = m->blk + q * (size_t)g->n_field;
            const uint64_t al = m->blk_alloc[q];
            if ((x->have | mask) == vp_fg_all(g)) { /* every field: the block's constants at once, then the
                                                       allocated fields (again, the same values, where had) */
                memcpy(x->v, e, (size_t)g->n_field * sizeof *x->v);
                miss = al & vp_fg_all(g);
            }
            for (; miss; miss &= miss - 1) {
                const int f = __builtin_ctzll(miss);
                x->v[f] = al >> f & 1 ? g->field[f].ls.val[(size_t)e[f].q * VP_LS_VOXELS + off] : e[f].c;
            }
        }
    }
    for (; miss; miss &= miss - 1) {
        const int f = __builtin_ctzll(miss);
        x->v[f] = vp_levelset_get(&g->field[f].ls, P[0], P[1], P[2]);
    }
    x->have |= mask;
    return x->v;
}

/* The 2 x 3 x 3 voxels P + s e_axis + u e_t1 + v e_t2 around the face from P along axis (s = 0,
 * 1; u, v = -1, 0, 1; t1, t2 the next axes cyclically), in the order [s][u + 1][v + 1]: the
 * (at most eight) blocks they straddle (the lowest voxel's block b0, bit a of span where they
 * reach the next block along a) and each voxel's block q and offset in it. The same for every
 * field (vp_fg_stencil), so made once per face. */
typedef struct {
    int b0[3], span;
    int table;    /* 1: m's block table holds all the blocks, block q's entry bq[q] (q & span == q) */
    size_t bq[8];
    uint8_t q[18];
    uint16_t off[18];
} vp_fg_plan;

static inline void vp_fg_plan_make(const vp_face_geom *m, const int P[3], int axis, vp_fg_plan *pl)
{
    const int dir[3] = {axis, (axis + 1) % 3, (axis + 2) % 3}, first[3] = {0, -1, -1}, count[3] = {2, 3, 3};
    const int st[3] = {1, VP_LS_DIM, VP_LS_DIM * VP_LS_DIM};
    int qb[3][3], ob[3][3]; /* per direction d and offset m: bit of the block (along dir[d]) and offset in it */
    pl->span = 0;
    for (int d = 0; d < 3; d++) {
        const int a = dir[d], lo = P[a] + first[d];
        pl->b0[a] = lo >> VP_LS_LOG2;
        for (int m = 0; m < count[d]; m++) {
            const int x = lo + m, q = (x >> VP_LS_LOG2) - pl->b0[a];
            qb[d][m] = q << a, ob[d][m] = (x & (VP_LS_DIM - 1)) * st[a];
            pl->span |= q << a;
        }
    }
    for (int s = 0; s < 2; s++)
        for (int u = 0; u < 3; u++)
            for (int v = 0; v < 3; v++) {
                const int n = 9 * s + 3 * u + v;
                pl->q[n] = (uint8_t)(qb[0][s] | qb[1][u] | qb[2][v]);
                pl->off[n] = (uint16_t)(ob[0][s] + ob[1][u] + ob[2][v]);
            }
    /* the blocks' table entries, the same for every field */
    const int *nb = m->geo->nb;
    pl->table = m->blk && pl->b0[0] >= 0 && pl->b0[1] >= 0 && pl->b0[2] >= 0 && pl->b0[0] + (pl->span & 1) < nb[0] &&
                pl->b0[1] + (pl->span >> 1 & 1) < nb[1] && pl->b0[2] + (pl->span >> 2 & 1) < nb[2];
    if (!pl->table) return;
    const size_t q0 = (size_t)pl->b0[0] + (size_t)nb[0] * ((size_t)pl->b0[1] + (size_t)nb[1] * (size_t)pl->b0[2]);
    for (int q = 0; q < 8; q++)
        if ((q & pl->span) == q)
            pl->bq[q] = q0 + (q & 1) + (q & 2 ? (size_t)nb[0] : 0) + (q & 4 ? (size_t)nb[0] * nb[1] : 0);
}

/* The fields that lie strictly on one side of each of their levels at every voxel of plan pl
 * (the same side in all its blocks, from m's still table; 0 without one): none of them varies
 * there, whatever its 18 values, so a stencil need not read them. */
static inline uint64_t vp_fg_still(const vp_face_geom *m, const vp_fg_plan *pl)
{
    if (!m->blk_still || !pl->table) return 0;
    uint64_t still = m->blk_still[pl->bq[0]], diff = 0;
    const uint64_t s0 = m->blk_side[pl->bq[0]];
    for (int q = 1; q < 8; q++)
        if ((q & pl->span) == q) still &= m->blk_still[pl->bq[q]], diff |= m->blk_side[pl->bq[q]] ^ s0;
    for (; diff; diff &= diff - 1) still &= ~(1ull << m->blk_bit_field[__builtin_ctzll(diff)]);
    return still;
}

/* Field f's block (bi,bj,bk) as vp_levelset_block gives it, from m's block table where it has
 * one (vp_face_geom.blk). */
static inline const float *vp_fg_block(const vp_face_geom *m, int f, int bi, int bj, int bk, float *c)
{
    const vp_geometry *g = m->geo;
    if (m->blk && (unsigned)bi < (unsigned)g->nb[0] && (unsigned)bj < (unsigned)g->nb[1] && (unsigned)bk < (unsigned)g->nb[2]) {
        const size_t q = (size_t)bi + (size_t)g->nb[0] * ((size_t)bj + (size_t)g->nb[1] * (size_t)bk);
        const vp_face_blk *e = &m->blk[q * (size_t)g->n_field + (size_t)f];
        if (m->blk_alloc[q] >> f & 1) return g->field[f].ls.val + (size_t)e->q * VP_LS_VOXELS;
        *c = e->c;
        return NULL;
    }
    return vp_levelset_block(&g->field[f].ls, bi, bj, bk, c);
}

/* Field f at plan pl's 18 voxels into out (that order): each block looked up once, every voxel
 * then read by its block and offset; the same values as vp_levelset_get. */
static inline const float *vp_fg_plan_block(const vp_face_geom *m, int f, const vp_fg_plan *pl, int q, float *c)
{
    if (pl->table) {
        const size_t b = pl->bq[q];
        const vp_face_blk *e = &m->blk[b * (size_t)m->geo->n_field + (size_t)f];
        if (m->blk_alloc[b] >> f & 1) return m->geo->field[f].ls.val + (size_t)e->q * VP_LS_VOXELS;
        *c = e->c;
        return NULL;
    }
    return vp_fg_block(m, f, pl->b0[0] + (q & 1), pl->b0[1] + (q >> 1 & 1), pl->b0[2] + (q >> 2), c);
}

static inline void vp_fg_stencil(const vp_face_geom *m, int f, const vp_fg_plan *pl, float out[18])
{
    if (!pl->span) { /* all in one block (about half the faces) */
        float c = 0.0f;
        const float *b = vp_fg_plan_block(m, f, pl, 0, &c);
        if (b)
            for (int n = 0; n < 18; n++) out[n] = b[pl->off[n]];
        else
            for (int n = 0; n < 18; n++) out[n] = c;
        return;
    }
    const float *bp[8];
    float bc[8];
    int all = 1; /* every block allocated (most fields that vary): no choice per voxel */
    for (int q = 0; q < 8; q++)
        if ((q & pl->span) == q) bc[q] = 0.0f, bp[q] = vp_fg_plan_block(m, f, pl, q, &bc[q]), all &= bp[q] != NULL;
    if (all) {
        for (int n = 0; n < 18; n++) out[n] = bp[pl->q[n]][pl->off[n]];
        return;
    }
    for (int n = 0; n < 18; n++) {
        const int q = pl->q[n];
        out[n] = bp[q] ? bp[q][pl->off[n]] : bc[q];
    }
}

/* The tissues of a cell's samples already met (a dual cell's, a cut face's), by the side of each
 * level that its varying fields lie on (the rules compare fields with their levels and nothing
 * else, and the other fields keep one value in the cell): the rules run once per such key, not
 * per sample. */
typedef struct {
    int n;
    uint32_t sig[8]; /* (vp_fg_key) */
    uint16_t tissue[8];
} vp_fg_memo;

/* Whether a field with values x[0..n-1] in a cell changes side of one of its levels there (some
 * but not all values above it, or some but not all below it): the others keep one side at every
 * point of the cell (a convex combination of values above a level stays above it), so their
 * value at the centre P says as much as the interpolated one. Strict both ways: a value at a
 * level is on neither side. Comparisons only: the loops vectorize, where a min and max do not. */
static inline int vp_fg_values_vary(const vp_geom_field *F, const float *x, int n)
{
    for (int l = 0; l < F->nlevel; l++) {
        const float L = F->level[l];
        int na = 0, nb = 0;
        for (int q = 0; q < n; q++) na += x[q] > L, nb += x[q] < L;
        if ((na && na < n) || (nb && nb < n)) return 1;
    }
    return 0;
}

/* A cell's samples' memo keys: the (field, level) pairs of its varying fields in field order,
 * then level order; bits 2q, 2q + 1 of a sample's key say whether its value of pair q's field
 * lies above, below its level (neither: on it). Field by field over all n samples (the loops
 * over the fields per sample cost more than the comparisons): vp_fg_keys_add for each varying
 * field in order, from *npair = 0 and keys 0; the keys hold 16 pairs (*npair > 16: unkeyed; 32-bit
 * keys: the loop vectorizes, where 64-bit ones cost 10 instructions a sample). */
typedef uint32_t vp_fg_key;
#define VP_FG_KEY_PAIRS 16
static inline void vp_fg_keys_add(const vp_geom_field *F, const float *x, int n, vp_fg_key *key, int *npair)
{
    for (int l = 0; l < F->nlevel; l++, (*npair)++) {
        if (*npair >= VP_FG_KEY_PAIRS) continue;
        const float L = F->level[l];
        const int sh = 2 * *npair;
        for (int q = 0; q < n; q++) key[q] |= (vp_fg_key)((x[q] > L) | (x[q] < L) << 1) << sh;
    }
}

/* The tissue of a sample with key sig and values v, from the memo where it has the key. */
static inline uint16_t vp_fg_memo_tissue(const vp_geometry *geo, vp_fg_key sig, const float *v, vp_fg_memo *memo)
{
    for (int q = 0; q < memo->n; q++)
        if (memo->sig[q] == sig) return memo->tissue[q];
    const uint16_t t = vp_geometry_tissue(geo, v);
    if (memo->n < 8) memo->sig[memo->n] = sig, memo->tissue[memo->n++] = t;
    return t;
}

/* m->g_one for m's conductivities (a table of every tissue id: vp_face_geom_use_cache's). */
void vp_face_geom_one_table(vp_face_geom *m);

static inline int vp_fg_conducts(const vp_face_geom *m, uint16_t t) { return t != 0 && m->sigma_of_id[t] > 0; }

/* The labels of the eight cells beside a face's two along its tangential axes, lab[side][q] for
 * the cell (side 0) or its + neighbour (side 1) stepped as direction q (vp_fg_dir_axis,
 * vp_fg_dir_step); bit 4 side + q of inside where that cell lies in the domain. ok = 0 where the
 * face's composition did not need them (then it cannot receive). */
typedef struct {
    int ok;
    unsigned inside;
    uint16_t lab[2][4];
} vp_fg_ring;

/* Pieces and aperture of the face from domain cell (i,j,k) along axis (no donors); vp and vq
 * hold (or receive) the values at the face's two label voxels; ring receives its ring.
 * uncrossed: the caller knows that no field crosses a level between the two centres (their
 * side signatures agree: face_cache.c), so a face between two cells of one tissue is one piece
 * of it without reading the centres' values. */
void vp_fg_own(const vp_face_geom *m, int i, int j, int k, int axis, int uncrossed, vp_face_comp *out, vp_fg_vals *vp,
               vp_fg_vals *vq, vp_fg_ring *ring);

/* What a cut face between two conducting tissues gives away, for conductivities under which its
 * upper centre's tissue is the better conductor (qc = 1): the receiving direction (tangential
 * axis t, step sign towards the conductor; the other way for qc = 0), coef and its dual cell's
 * conducting volume fractions. valid = 0 where it gives nothing whatever the conductivities. */
typedef struct {
    int valid, t, sign;
    float coef;
    int nw;
    vp_geom_piece w[VP_GEOM_MAX_PIECES];
    uint16_t beyond[2], next[2]; /* as vp_face_donor's */
} vp_fg_donor;

/* Donor geometry of the face from domain cell (i,j,k) along axis, own its vp_fg_own
 * composition (vp, vq as there). */
void vp_fg_donor_make(const vp_face_geom *m, int i, int j, int k, int axis, const vp_face_comp *own, vp_fg_vals *vp,
                      vp_fg_vals *vq, vp_fg_donor *out);
/* The sides (bit 0: lower cell, 1: upper) of the face from domain cell (i,j,k) along axis whose
 * tissue an edge link carries round one of the face's edges (vp_face_geom.linked). */
static inline unsigned vp_fg_linked(const vp_face_geom *m, int i, int j, int k, int axis)
{
    if (!m->nlinked) return 0;
    const uint64_t key = (3 * (uint64_t)vp_grid_index(&m->dom->grid, i, j, k) + (uint64_t)axis) << 1;
    size_t lo = 0, hi = m->nlinked;
    while (lo < hi) {
        const size_t mid = lo + (hi - lo) / 2;
        if (m->linked[mid] < key) lo = mid + 1;
        else hi = mid;
    }
    unsigned s = 0;
    for (; lo < m->nlinked && m->linked[lo] >> 1 == key >> 1; lo++) s |= 1u << (m->linked[lo] & 1);
    return s;
}

/* The receiver's tangential directions q = 0..3: axis t = (axis + 1 + q / 2) % 3, step s = +1
 * for odd q, else -1; the donor candidate is the parallel face one cell over, at cell + s e_t. */
static inline int vp_fg_dir_axis(int axis, int q) { return (axis + 1 + (q >> 1)) % 3; }
static inline int vp_fg_dir_step(int q) { return q & 1 ? 1 : -1; }
/* qc under which donor dg, in direction q of a face along axis, gives to it; -1 for never. */
static inline int vp_fg_donor_qc(const vp_fg_donor *dg, int axis, int q)
{
    if (!dg->valid || dg->t != vp_fg_dir_axis(axis, q)) return -1;
    return dg->sign == -vp_fg_dir_step(q); /* the donor steps back towards this face */
}
/* Of a face with its own composition in out: the body beside it that air takes out of the
 * system into out->lin (out->nl), and the directions whose parallel face is a cut face between
 * two tissues that may give to it (bit q). Both empty where the face cannot receive. ring: the
 * face's own, from vp_fg_own. */
unsigned vp_fg_receive(const vp_face_geom *m, int i, int j, int k, int axis, vp_face_comp *out, const vp_fg_ring *ring);

#endif
