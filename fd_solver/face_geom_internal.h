/* The parts of a face composition (vp_face_geom.h) that fd_solver/face_cache.c assembles in its
 * own order: the face's own pieces and aperture, the donor geometry of a cut face (moved once
 * per face, however many faces ask), and the directions from which a face may receive. */
#ifndef VP_FACE_GEOM_INTERNAL_H
#define VP_FACE_GEOM_INTERNAL_H

#include "vp_face_geom.h"

/* The field values of one voxel, each gathered on first use (bit f of have) and shared by the
 * faces that meet there. */
typedef struct {
    uint64_t have;
    float v[VP_GEOM_MAX_FIELDS];
} vp_fg_vals;

static inline uint64_t vp_fg_all(const vp_geometry *g) { return g->n_field >= 64 ? ~0ull : (1ull << g->n_field) - 1; }

/* x's values at label voxel P of the fields of mask (the others as they are). */
static inline const float *vp_fg_get(const vp_geometry *g, vp_fg_vals *x, const int P[3], uint64_t mask)
{
    for (uint64_t miss = mask & ~x->have; miss; miss &= miss - 1) {
        const int f = __builtin_ctzll(miss);
        x->v[f] = vp_levelset_get(&g->field[f].ls, P[0], P[1], P[2]);
    }
    x->have |= mask;
    return x->v;
}

/* Level set f at the 2 x 3 x 3 voxels P + s e_axis + u e_t1 + v e_t2 around the face from P along
 * axis (s = 0, 1; u, v = -1, 0, 1; t1, t2 the next axes cyclically), as out[s][u + 1][v + 1]: the
 * (at most eight) blocks they straddle looked up once each, every voxel then read by its block
 * and offset; the same values as vp_levelset_get. */
static inline void vp_fg_stencil(const vp_levelset *f, const int P[3], int axis, float out[2][3][3])
{
    const int dir[3] = {axis, (axis + 1) % 3, (axis + 2) % 3}, first[3] = {0, -1, -1}, count[3] = {2, 3, 3};
    const int st[3] = {1, VP_LS_DIM, VP_LS_DIM * VP_LS_DIM};
    int b0[3], span = 0; /* the lowest voxel's block; bit a of span: the voxels reach the next block along a */
    int qb[3][3], ob[3][3]; /* per direction d and offset m: bit of the block (along dir[d]) and offset in it */
    for (int d = 0; d < 3; d++) {
        const int a = dir[d], lo = P[a] + first[d];
        b0[a] = lo >> VP_LS_LOG2;
        for (int m = 0; m < count[d]; m++) {
            const int x = lo + m, q = (x >> VP_LS_LOG2) - b0[a];
            qb[d][m] = q << a, ob[d][m] = (x & (VP_LS_DIM - 1)) * st[a];
            span |= q << a;
        }
    }
    const float *bp[8];
    float bc[8];
    for (int q = 0; q < 8; q++)
        if ((q & span) == q) bc[q] = 0.0f, bp[q] = vp_levelset_block(f, b0[0] + (q & 1), b0[1] + (q >> 1 & 1), b0[2] + (q >> 2), &bc[q]);
    for (int s = 0; s < 2; s++)
        for (int u = 0; u < 3; u++)
            for (int v = 0; v < 3; v++) {
                const int q = qb[0][s] | qb[1][u] | qb[2][v];
                out[s][u][v] = bp[q] ? bp[q][ob[0][s] + ob[1][u] + ob[2][v]] : bc[q];
            }
}

/* The tissues of a cell's samples already met (a dual cell's, a cut face's), by the side of each
 * level that its varying fields lie on (the rules compare fields with their levels and nothing
 * else, and the other fields keep one value in the cell): the rules run once per such key, not
 * per sample. */
typedef struct {
    int n;
    uint64_t sig[8];
    uint16_t tissue[8];
} vp_fg_memo;

/* The (field, level) pairs of a cell's varying fields in field order, then level order: bits
 * 2q, 2q + 1 of a sample's memo key say whether its value of pair q's field lies above, below
 * its level (neither: on it). n = -1 where they are more than a key holds. */
typedef struct {
    int n;
    int field[32];
    float level[32];
} vp_fg_keys;

static inline void vp_fg_keys_make(const vp_geometry *geo, uint64_t vary, vp_fg_keys *k)
{
    k->n = 0;
    for (uint64_t mk = vary; mk; mk &= mk - 1) {
        const int f = __builtin_ctzll(mk);
        const vp_geom_field *F = &geo->field[f];
        for (int l = 0; l < F->nlevel; l++) {
            if (k->n == 32) {
                k->n = -1;
                return;
            }
            k->field[k->n] = f, k->level[k->n++] = F->level[l];
        }
    }
}

/* The memo key of sample values v (k->n >= 0). */
static inline uint64_t vp_fg_sample_key(const vp_fg_keys *k, const float *v)
{
    uint64_t sig = 0;
    for (int q = 0; q < k->n; q++) {
        const float x = v[k->field[q]], L = k->level[q];
        sig |= (uint64_t)((x > L) | (x < L) << 1) << (2 * q);
    }
    return sig;
}

/* The tissue of a sample with key sig and values v, from the memo where it has the key. */
static inline uint16_t vp_fg_memo_tissue(const vp_geometry *geo, uint64_t sig, const float *v, vp_fg_memo *memo)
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
 * hold (or receive) the values at the face's two label voxels; ring receives its ring. */
void vp_fg_own(const vp_face_geom *m, int i, int j, int k, int axis, vp_face_comp *out, vp_fg_vals *vp, vp_fg_vals *vq,
               vp_fg_ring *ring);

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
