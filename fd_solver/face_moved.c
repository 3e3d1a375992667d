/* The tangential conductance that the series value of a cut face leaves out, and the body that
 * air takes out of the system at the body surface, moved onto the parallel face one cell over
 * on the conducting side (vp_face_geom.h, docs/solver.md "Sub-voxel interfaces"). Everything
 * here is geometry: normal directions and volume fractions of dual cells, which tissues conduct
 * counts, their conductivities do not (vp_face_geom_g forms the conductance from it). */
#include <math.h>
#include <string.h>

#include "face_geom_internal.h"

/* The dual cell of a face (centre P to centre P + e_axis, half a voxel either side across): the
 * values of the fields of mask at its 2 x 3 x 3 voxels; the other fields are va's constants. */
typedef struct {
    uint64_t mask;
    uint64_t vary; /* the fields of mask whose 18 values are not all on one side of each of their levels */
    int axis;
    float col[VP_GEOM_MAX_FIELDS][2][3][3]; /* [f][side][u + 1][v + 1], u along axis + 1, v along axis + 2 */
} dual_cell;

/* The dual cell of the face from label voxel P along axis (va, vb: the values at P and
 * P + e_axis), and which of its fields vary there. */
VP_FG_KERNEL static void dual_gather(const vp_face_geom *m, uint64_t mask, const int P[3], int axis, const float *va,
                                     const float *vb, dual_cell *dc)
{
    const vp_geometry *geo = m->geo;
    dc->mask = mask, dc->axis = axis, dc->vary = 0;
    vp_fg_plan pl;
    vp_fg_plan_make(m, P, axis, &pl);
    /* (a field that keeps its sides throughout does not vary, and only varying fields' values are read) */
    for (uint64_t mk = mask & ~vp_fg_still(m, &pl); mk; mk &= mk - 1) {
        const int f = __builtin_ctzll(mk);
        float *st = &dc->col[f][0][0][0];
        vp_fg_stencil(m, f, &pl, st);
        st[4] = va[f], st[13] = vb[f]; /* the face's own centres ([s][1][1]): known already (the same values) */
        dc->vary |= vp_fg_values_vary(&geo->field[f], st, 18) ? 1ull << f : 0; /* (while the values are at hand) */
    }
}

#define DUAL_NQ (VP_FACE_VSAMPLES * VP_FACE_VSAMPLES)   /* sample columns across the dual cell */
#define DUAL_NS (VP_FACE_VSAMPLES * DUAL_NQ)            /* samples in it */

/* The values of the dual cell's field f at its samples, in sample order (q0 along the axis from
 * P, then q1, q2 across): bilinear across on each side at (s1, s2) in [-1/2, 1/2]^2, then linear
 * along the axis. One field at a time over all samples (the across values once per column):
 * the loops over the varying fields per sample cost more than the arithmetic. */
VP_FG_KERNEL static void dual_samples(const dual_cell *dc, int f, float *out)
{
    double x[DUAL_NQ][2];
    for (int q1 = 0; q1 < VP_FACE_VSAMPLES; q1++)
        for (int q2 = 0; q2 < VP_FACE_VSAMPLES; q2++) {
            const double s1 = (q1 + 0.5) / VP_FACE_VSAMPLES - 0.5, s2 = (q2 + 0.5) / VP_FACE_VSAMPLES - 0.5;
            const int u = s1 < 0 ? 0 : 2, w = s2 < 0 ? 0 : 2;
            const double a1 = fabs(s1), a2 = fabs(s2);
            const double w00 = (1 - a1) * (1 - a2), w10 = a1 * (1 - a2), w01 = (1 - a1) * a2, w11 = a1 * a2;
            for (int sd = 0; sd < 2; sd++)
                x[q1 * VP_FACE_VSAMPLES + q2][sd] = w00 * dc->col[f][sd][1][1] + w10 * dc->col[f][sd][u][1] +
                                                    w01 * dc->col[f][sd][1][w] + w11 * dc->col[f][sd][u][w];
        }
    for (int q0 = 0; q0 < VP_FACE_VSAMPLES; q0++) {
        const double s0 = (q0 + 0.5) / VP_FACE_VSAMPLES;
        for (int q = 0; q < DUAL_NQ; q++) out[q0 * DUAL_NQ + q] = (float)((1 - s0) * x[q][0] + s0 * x[q][1]);
    }
}

/* Of a face whose segment crosses a level of the fields of cross (all in dc's mask), for a
 * conductor towards its upper centre Q: the step (t, sign) across the face towards the
 * conducting side, from the gradients across the dual cell of the crossing fields (each turned
 * to point towards the conductor, summed): t the tangential axis where the normal leans most.
 * Returns 0 where none has one (an interface normal to the axis: no current along the layer
 * crosses the face). With the conductor towards P every turned gradient flips: the same t, the
 * other sign. */
static int cut_normal(const vp_face_geom *m, const dual_cell *dc, uint64_t cross, int *t, int *sign)
{
    const double *sp = m->dom->grid.spacing_mm;
    const int axis = dc->axis, t1 = (axis + 1) % 3, t2 = (axis + 2) % 3;
    double gs[3] = {0, 0, 0};
    int ncross = 0;
    for (uint64_t mk = cross; mk; mk &= mk - 1) {
        int f = __builtin_ctzll(mk);
        const float(*c0)[3] = dc->col[f][0], (*c1)[3] = dc->col[f][1];
        double g[3];
        g[0] = (c1[1][1] - c0[1][1]) / sp[axis];
        g[1] = (c0[2][1] - c0[0][1] + c1[2][1] - c1[0][1]) / (4 * sp[t1]);
        g[2] = (c0[1][2] - c0[1][0] + c1[1][2] - c1[1][0]) / (4 * sp[t2]);
        double gg = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
        if (!(gg > 0) || g[0] == 0) continue;
        double o = (g[0] > 0 ? 1 : -1) / sqrt(gg); /* along the axis the conductor lies towards Q */
        for (int e = 0; e < 3; e++) gs[e] += o * g[e];
        ncross++;
    }
    if (!ncross) return 0;
    const int big = fabs(gs[2]) > fabs(gs[1]);
    if (gs[1 + big] == 0) return 0;
    *t = big ? t2 : t1, *sign = gs[1 + big] > 0 ? 1 : -1;
    return 1;
}

/* The conducting tissues of a dual cell and their volume fractions (VP_FACE_VSAMPLES^3 points)
 * into w, as fractions of all the cell's samples (rel_all) or of its conducting ones. Returns
 * the count of w. */
VP_FG_KERNEL static int dual_fractions(const vp_face_geom *m, const dual_cell *dc, const float *va, int rel_all,
                                       vp_geom_piece *w)
{
    const vp_geometry *geo = m->geo;
    float v[VP_GEOM_MAX_FIELDS];
    memcpy(v, va, (size_t)geo->n_field * sizeof *v);
    int nw = 0, on = 0;
    if (!dc->vary) { /* one tissue fills the cell */
        const uint16_t ts = vp_geometry_tissue(geo, v);
        if (!vp_fg_conducts(m, ts)) return 0;
        w[0] = (vp_geom_piece){ts, 1.0f};
        return 1;
    }
    /* the varying fields' values at every sample, and the samples' memo keys (vp_fg_keys_add) */
    float val[VP_GEOM_MAX_FIELDS][DUAL_NS];
    int fv[VP_GEOM_MAX_FIELDS], nv = 0, npair = 0;
    vp_fg_key key[DUAL_NS] = {0};
    for (uint64_t mk = dc->vary; mk; mk &= mk - 1) {
        const int f = fv[nv] = __builtin_ctzll(mk);
        const vp_geom_field *F = &geo->field[f];
        dual_samples(dc, f, val[nv]);
        vp_fg_keys_add(F, val[nv++], DUAL_NS, key, &npair);
    }
    /* the samples' tissues: one per distinct key (the key says on which side of each level of
     * the varying fields a sample lies, and the other fields are va's at every sample), keys
     * taken in order of their first sample, so that w's entries come in the same order as
     * sample by sample; unkeyed (too many pairs), every sample's own */
    const int keyed = npair <= VP_FG_KEY_PAIRS;
    vp_fg_key uk[DUAL_NS];
    int first[DUAL_NS], cnt[DUAL_NS], nu = 0;
    for (int sq = 0; sq < DUAL_NS;) { /* run by run of equal keys (most samples share the last one's) */
        const vp_fg_key kq = key[sq];
        int end = sq + 1, u = 0;
        if (keyed)
            while (end < DUAL_NS && key[end] == kq) end++;
        while (keyed && u < nu && uk[u] != kq) u++;
        if (!keyed || u == nu) uk[nu] = kq, first[nu] = sq, cnt[nu] = 0, u = nu++;
        cnt[u] += end - sq;
        sq = end;
    }
    for (int u = 0; u < nu; u++) {
        for (int e = 0; e < nv; e++) v[fv[e]] = val[e][first[u]];
        const uint16_t ts = vp_geometry_tissue(geo, v);
        if (!vp_fg_conducts(m, ts)) continue;
        int q = 0;
        while (q < nw && w[q].tissue != ts) q++;
        if (q == nw && q == VP_GEOM_MAX_PIECES) continue; /* cannot happen: a few tissues meet at a face */
        if (q == nw) w[nw++] = (vp_geom_piece){ts, 0.0f};
        w[q].len += (float)cnt[u]; /* (counts of at most 27: exact, as one by one) */
        on += cnt[u];
    }
    const float all = rel_all ? (float)(VP_FACE_VSAMPLES * VP_FACE_VSAMPLES * VP_FACE_VSAMPLES) : (float)on;
    for (int q = 0; q < nw; q++) w[q].len /= all;
    return nw;
}

/* How far along the axis donor_keys looks for the tissues beyond a cut face's two cells (a
 * layer thinner than this sees both its neighbours). */
#define BEYOND_CELLS 6

/* The labels that say whether a cut face keeps its deficit (vp_face_donor): along the axis,
 * the first tissue other than each centre's beyond it (below the lower cell, above the upper),
 * and for each conducting side qc the tissue one cell over from that side's cell in the
 * direction its deficit would move (where K's cells continue, a parallel face inside K may
 * take it; where they end, none can). Labels only: which of them conduct better is the
 * conductivities' to say (vp_face_geom_g). */
static void donor_keys(const vp_face_geom *m, int i, int j, int k, int axis, const vp_face_comp *own, vp_fg_donor *out)
{
    const vp_domain *d = m->dom;
    const vp_grid *g = &d->grid;
    const int dims[3] = {g->nx, g->ny, g->nz}, c[3] = {i, j, k};
    const size_t stride[3] = {1, (size_t)g->nx, (size_t)g->nx * g->ny}, sa = stride[axis], st = stride[out->t];
    const size_t at[2] = {vp_grid_index(g, i, j, k), vp_grid_index(g, i, j, k) + sa};
    const uint16_t l[2] = {d->labels[at[0]], d->labels[at[1]]};
    for (int side = 0; side < 2; side++) out->beyond[side] = 0, out->next[side] = l[side];
    for (int q = 0; q < own->n; q++) /* a layer between the centres: it never keeps (next[] is K itself) */
        if (own->p[q].tissue != l[0] && own->p[q].tissue != l[1]) return;
    for (int side = 0; side < 2; side++) {
        size_t x = at[side];
        for (int s = 0, a = c[axis] + side; s < BEYOND_CELLS; s++) {
            a += side ? 1 : -1;
            if (a < 0 || a >= dims[axis]) break;
            x = side ? x + sa : x - sa;
            if (d->labels[x] != l[side]) {
                out->beyond[side] = d->labels[x];
                break;
            }
        }
        /* for qc = side: the cell beside the conducting (side's) cell, towards the receiver (sign for qc = 1) */
        const int step = side ? out->sign : -out->sign, b = c[out->t] + step;
        out->next[side] = b < 0 || b >= dims[out->t] ? 0 : d->labels[step > 0 ? at[side] + st : at[side] - st];
    }
}

/* A cut face C gives F = C + sign e_t the tangential conductance that its series connection
 * leaves out, when its conducting side lies that way:
 *     D = aperture A/h (sum_t w_t sigma_t - 1 / sum_p (len_p / sigma_p)),
 * its dual cell's mean less the series value. Under a field along the layer the flux through a
 * face is A/h times that mean whatever the angle between the layer and the axis; under a field
 * across it, the series value. The part moved lies inside the better conductor K, where the
 * field runs along the layer (its normal part is J_n / sigma_K, the contrast times smaller than
 * on the resistive side), so it takes the whole deficit: the tensor (Kottke) weight 1 - n_a^2
 * of an isotropic field lost 14-25% of a 1.5-voxel tilted layer's tangential conductance
 * (test_fd_slabs_tangential) and left the brain field of the 4-shell spheres 5-8% strong at
 * 2 mm (docs/validation.md). Kept on C itself it would tie C's resistive-side cell to the
 * conductor and thin the resistive layer; one cell over it lies inside the conducting layer, so
 * the layer carries its full tangential current and the normal resistance stays the series one. */
void vp_fg_donor_make(const vp_face_geom *m, int i, int j, int k, int axis, const vp_face_comp *own, vp_fg_vals *vp,
                      vp_fg_vals *vq, vp_fg_donor *out)
{
    out->valid = 0, out->nw = 0;
    const vp_domain *d = m->dom;
    const vp_geometry *geo = m->geo;
    const int P[3] = {i + d->off[0], j + d->off[1], k + d->off[2]};
    int Q[3] = {P[0], P[1], P[2]};
    Q[axis]++;
    const uint64_t mk = vp_geometry_mask(geo, P[0], P[1], P[2]) | vp_geometry_mask(geo, Q[0], Q[1], Q[2]);
    if (own->n < 2 || !mk) return;
    for (int q = 0; q < own->n; q++)
        if (!vp_fg_conducts(m, own->p[q].tissue)) return; /* no series value to add to */
    const float *va = vp_fg_get(m, vp, P, vp_fg_all(geo)), *vb = vp_fg_get(m, vq, Q, mk);
    uint64_t cross = 0; /* the fields that cross a level between the centres give the normal */
    for (uint64_t f = mk; f; f &= f - 1) {
        int x = __builtin_ctzll(f);
        const vp_geom_field *F = &geo->field[x];
        for (int l = 0; l < F->nlevel; l++)
            if ((va[x] > F->level[l]) != (vb[x] > F->level[l])) cross |= 1ull << x;
    }
    if (!cross) return;
    dual_cell dc;
    dual_gather(m, mk, P, axis, va, vb, &dc);
    if (!cut_normal(m, &dc, cross, &out->t, &out->sign)) return;
    out->nw = dual_fractions(m, &dc, va, 0, out->w);
    out->coef = (float)(own->aperture * m->Aoh[axis]);
    out->valid = out->nw > 0 && out->coef > 0;
    if (out->valid) donor_keys(m, i, j, k, axis, own, out);
}

/* Face C of cell c along axis, outside the system because one of its cells does not conduct
 * (air, at the body surface), gives F = C + sign e_t the conductance of the body inside its dual
 * cell, A/h sum_t w_t sigma_t (w_t the volume fraction of conducting tissue t, sampled as in
 * cut_cell), when the body lies on F's side: the cut cells of F's own aperture reach half a
 * voxel beyond its centres, and without this the body between there and the surface (up to
 * half a voxel) would carry no tangential current. Adds to F's lin. */
static void take_surface(const vp_face_geom *m, const int c[3], int axis, int t, int sign, vp_face_comp *F)
{
    const vp_domain *d = m->dom;
    const vp_geometry *geo = m->geo;
    const int P[3] = {c[0] + d->off[0], c[1] + d->off[1], c[2] + d->off[2]};
    int Q[3] = {P[0], P[1], P[2]};
    Q[axis]++;
    const uint64_t mk = vp_geometry_mask(geo, P[0], P[1], P[2]) | vp_geometry_mask(geo, Q[0], Q[1], Q[2]);
    if (!mk) return;
    /* the body side: the tangential step whose two cells beside C's conduct most (the first
     * such step in a tie), from the labels alone, so that one face gets C's body */
    const vp_grid *g = &d->grid;
    const int dims[3] = {g->nx, g->ny, g->nz};
    int best = -1, bq = -1;
    for (int q = 0; q < 4; q++) {
        const int tq = vp_fg_dir_axis(axis, q), sq = vp_fg_dir_step(q);
        int cnt = 0;
        for (int side = 0; side < 2; side++) {
            int e[3] = {c[0], c[1], c[2]};
            e[axis] += side, e[tq] += sq;
            if (e[tq] >= 0 && e[tq] < dims[tq] && vp_fg_conducts(m, d->labels[vp_grid_index(g, e[0], e[1], e[2])]))
                cnt++;
        }
        if (cnt > best) best = cnt, bq = q;
    }
    if (best <= 0 || vp_fg_dir_axis(axis, bq) != t || vp_fg_dir_step(bq) != sign) return;
    vp_fg_vals xa, xb; /* only have needs clearing: the values are 264 bytes each */
    xa.have = xb.have = 0;
    const float *va = vp_fg_get(m, &xa, P, vp_fg_all(geo)), *vb = vp_fg_get(m, &xb, Q, mk);
    dual_cell dc;
    dual_gather(m, mk, P, axis, va, vb, &dc);
    vp_geom_piece w[VP_GEOM_MAX_PIECES];
    const int nw = dual_fractions(m, &dc, va, 1, w);
    for (int q = 0; q < nw; q++) {
        int x = 0;
        while (x < F->nl && F->lin[x].tissue != w[q].tissue) x++;
        if (x == F->nl) {
            if (x == VP_GEOM_MAX_PIECES) continue; /* cannot happen: a few tissues meet at a face */
            F->lin[F->nl++] = (vp_geom_piece){w[q].tissue, 0.0f};
        }
        F->lin[x].len += w[q].len;
    }
}

unsigned vp_fg_receive(const vp_face_geom *m, int i, int j, int k, int axis, vp_face_comp *out, const vp_fg_ring *ring)
{
    out->nl = 0;
    /* a face inside one conducting tissue near a surface takes what its cut neighbours leave out;
     * its composition read the ring wherever a field varies near it and no pad is its cell */
    if (!ring->ok || out->n != 1 || !vp_fg_conducts(m, out->p[0].tissue)) return 0;
    const vp_domain *d = m->dom;
    const int P[3] = {i + d->off[0], j + d->off[1], k + d->off[2]};
    int Q[3] = {P[0], P[1], P[2]};
    Q[axis]++;
    if (!(vp_geometry_mask(m->geo, P[0], P[1], P[2]) | vp_geometry_mask(m->geo, Q[0], Q[1], Q[2]))) return 0;
    unsigned cand = 0;
    for (int q = 0; q < 4; q++) {
        if ((ring->inside >> q & 0x11u) != 0x11u) continue; /* C's cells beyond the domain */
        const int t = vp_fg_dir_axis(axis, q), s = vp_fg_dir_step(q);
        const uint16_t l0 = ring->lab[0][q], l1 = ring->lab[1][q];
        if ((!vp_fg_conducts(m, l0) || !vp_fg_conducts(m, l1)) && l0 != d->pad_id && l1 != d->pad_id) {
            int c[3] = {i, j, k};
            c[t] += s;
            take_surface(m, c, axis, t, -s, out);
            continue;
        }
        /* C cuts an interface between its two centres' tissues (thin layers crossed by a face
         * between two cells of one tissue keep their series faces); whether this face lies in
         * the better conducting of them is the conductivities' to say (vp_face_geom_g) */
        if (l0 != l1 && vp_fg_conducts(m, l0) && vp_fg_conducts(m, l1)) cand |= 1u << q;
    }
    return cand;
}
