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
 * axis (s = 0, 1; u, v = -1, 0, 1; t1, t2 the next axes cyclically), as out[s][u + 1][v + 1]:
 * read by offset from the one block that holds them all where there is one (half the faces),
 * else from each of the (at most eight) blocks they straddle, each looked up once; the same
 * values as vp_levelset_get either way. */
static inline void vp_fg_stencil(const vp_levelset *f, const int P[3], int axis, float out[2][3][3])
{
    const int t1 = (axis + 1) % 3, t2 = (axis + 2) % 3;
    int lo[3] = {P[0], P[1], P[2]}, hi[3] = {P[0], P[1], P[2]};
    hi[axis]++, lo[t1]--, hi[t1]++, lo[t2]--, hi[t2]++;
    int one = 1;
    for (int a = 0; a < 3; a++) one &= (lo[a] >> VP_LS_LOG2) == (hi[a] >> VP_LS_LOG2);
    if (one) {
        const int st[3] = {1, VP_LS_DIM, VP_LS_DIM * VP_LS_DIM};
        const int o = (P[0] & 7) + VP_LS_DIM * ((P[1] & 7) + VP_LS_DIM * (P[2] & 7));
        float c = 0.0f;
        const float *b = vp_levelset_block(f, P[0] >> VP_LS_LOG2, P[1] >> VP_LS_LOG2, P[2] >> VP_LS_LOG2, &c);
        for (int s = 0; s < 2; s++)
            for (int u = -1; u <= 1; u++)
                for (int v = -1; v <= 1; v++) out[s][u + 1][v + 1] = b ? b[o + s * st[axis] + u * st[t1] + v * st[t2]] : c;
        return;
    }
    const float *bp[8];
    float bc[8];
    unsigned got = 0; /* bit q: block q (its offset from lo's block: bit a along axis a) looked up */
    for (int s = 0; s < 2; s++)
        for (int u = -1; u <= 1; u++)
            for (int v = -1; v <= 1; v++) {
                int a[3] = {P[0], P[1], P[2]};
                a[axis] += s, a[t1] += u, a[t2] += v;
                const int b[3] = {a[0] >> VP_LS_LOG2, a[1] >> VP_LS_LOG2, a[2] >> VP_LS_LOG2};
                const int q = (b[0] - (lo[0] >> VP_LS_LOG2)) | (b[1] - (lo[1] >> VP_LS_LOG2)) << 1 |
                              (b[2] - (lo[2] >> VP_LS_LOG2)) << 2;
                if (!(got >> q & 1u)) bc[q] = 0.0f, bp[q] = vp_levelset_block(f, b[0], b[1], b[2], &bc[q]), got |= 1u << q;
                out[s][u + 1][v + 1] = bp[q] ? bp[q][(a[0] & 7) + VP_LS_DIM * ((a[1] & 7) + VP_LS_DIM * (a[2] & 7))] : bc[q];
            }
}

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
