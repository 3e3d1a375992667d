/* Face conductances from the sub-voxel geometry (vp_face_geom.h): the tissue pieces along the
 * centre-centre segment, the conducting aperture of faces that a non-conducting region cuts,
 * their series conductance plus the tangential conductance moved in from cut neighbours
 * (fd_solver/face_moved.c), and the conductivity derivatives of both for the voltage
 * responses. */
#include "face_geom_internal.h"
#include "face_layers.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void vp_face_geom_init(vp_face_geom *m, const vp_geometry *geo, const vp_domain *dom, const float *sigma_of_id)
{
    memset(m, 0, sizeof *m);
    m->geo = geo;
    m->dom = dom;
    m->sigma_of_id = sigma_of_id;
    const vp_grid *g = &dom->grid;
    for (int a = 0; a < 3; a++) m->Aoh[a] = vp_face_area_m2(g, a) / (g->spacing_mm[a] * 1e-3);
}

void vp_face_geom_one_table(vp_face_geom *m)
{
    vp_face_comp one;
    for (int t = 0; t < VP_FG_ONE_TISSUES; t++)
        for (int a = 0; a < 3; a++) {
            vp_face_comp_one(&one, (uint16_t)t);
            m->g_one[t][a] = vp_face_geom_g(m, a, &one, m->sigma_of_id);
            uint16_t tis[VP_GEOM_MAX_PIECES];
            double sdg[VP_GEOM_MAX_PIECES];
            m->sdg_one[t][a] = vp_face_geom_sdg(m, a, &one, tis, sdg) == 1 ? sdg[0] : NAN;
        }
}

/* Conducting fraction of the face from label voxel P to P + e_axis: the tissue at
 * VP_FACE_SAMPLES^2 points of its square in the plane halfway between the centres, where each
 * field of mask is the mean of its two centre planes, bilinear between the 3 x 3 voxels around
 * the face (the other fields are base's constants). */
static float aperture(const vp_face_geom *m, uint64_t mask, const float *base, const int P[3], int axis)
{
    const vp_geometry *geo = m->geo;
    float mid[3][3][VP_GEOM_MAX_FIELDS]; /* [u + 1][v + 1]: midplane values at tangential offsets u, v */
    memcpy(mid[1][1], base, (size_t)geo->n_field * sizeof mid[1][1][0]); /* the others: mask's fields only */
    vp_fg_plan pl;
    vp_fg_plan_make(m, P, axis, &pl);
    /* a field that keeps its sides at all 18 voxels keeps them at the midplane (means of values
     * strictly on one side are): it does not vary, and base's value is on the same sides as the
     * mean that would stand for it */
    mask &= ~vp_fg_still(m, &pl);
    /* only the fields that change side across the face need interpolating (a convex combination
     * of values on one side of a level stays there); with none, one tissue fills the face */
    uint64_t vary = 0;
    for (uint64_t mk = mask; mk; mk &= mk - 1) {
        const int f = __builtin_ctzll(mk);
        float st[18], md[9]; /* [s][u + 1][v + 1], [u + 1][v + 1] */
        vp_fg_stencil(m, f, &pl, st);
        for (int q = 0; q < 9; q++) mid[q / 3][q % 3][f] = md[q] = 0.5f * (st[q] + st[9 + q]);
        vary |= vp_fg_values_vary(&geo->field[f], md, 9) ? 1ull << f : 0;
    }
    int on = 0;
    float v[VP_GEOM_MAX_FIELDS];
    memcpy(v, mid[1][1], (size_t)geo->n_field * sizeof *v);
    if (!vary) on = vp_fg_conducts(m, vp_geometry_tissue(geo, v)) ? VP_FACE_SAMPLES * VP_FACE_SAMPLES : 0;
    /* the varying fields' values at every sample (sample (s1, s2) in (-1/2, 1/2)^2, bilinear in
     * the quadrant of the 3 x 3 that holds it), field by field, and the samples' memo keys */
    enum { NA = VP_FACE_SAMPLES * VP_FACE_SAMPLES };
    float val[VP_GEOM_MAX_FIELDS][NA];
    int fv[VP_GEOM_MAX_FIELDS], nv = 0, npair = 0;
    vp_fg_key key[NA] = {0};
    for (uint64_t mk = vary; mk; mk &= mk - 1) {
        const int f = fv[nv] = __builtin_ctzll(mk);
        for (int q1 = 0; q1 < VP_FACE_SAMPLES; q1++)
            for (int q2 = 0; q2 < VP_FACE_SAMPLES; q2++) {
                double s1 = (q1 + 0.5) / VP_FACE_SAMPLES - 0.5, s2 = (q2 + 0.5) / VP_FACE_SAMPLES - 0.5;
                int u = s1 < 0 ? -1 : 1, w = s2 < 0 ? -1 : 1;
                double a1 = fabs(s1), a2 = fabs(s2);
                val[nv][q1 * VP_FACE_SAMPLES + q2] =
                    (float)((1 - a1) * (1 - a2) * mid[1][1][f] + a1 * (1 - a2) * mid[1 + u][1][f] +
                            (1 - a1) * a2 * mid[1][1 + w][f] + a1 * a2 * mid[1 + u][1 + w][f]);
            }
        vp_fg_keys_add(&geo->field[f], val[nv++], NA, key, &npair);
    }
    const int keyed = npair <= VP_FG_KEY_PAIRS;
    vp_fg_memo memo;
    memo.n = 0;
    for (int sq = 0; sq < NA && vary; sq++) {
        for (int e = 0; e < nv; e++) v[fv[e]] = val[e][sq];
        on += vp_fg_conducts(m, keyed ? vp_fg_memo_tissue(geo, key[sq], v, &memo) : vp_geometry_tissue(geo, v));
    }
    /* a face between two conducting centres conducts: at least one sample's share */
    return (float)(on ? on : 1) / (VP_FACE_SAMPLES * VP_FACE_SAMPLES);
}

void vp_fg_own(const vp_face_geom *m, int i, int j, int k, int axis, int uncrossed, vp_face_comp *out, vp_fg_vals *vp,
               vp_fg_vals *vq, vp_fg_ring *ring)
{
    ring->ok = 0;
    const vp_domain *d = m->dom;
    const vp_grid *g = &d->grid;
    const vp_geometry *geo = m->geo;
    const int t1 = (axis + 1) % 3, t2 = (axis + 2) % 3;
    int n[3] = {i, j, k};
    n[axis]++;
    const size_t ci = vp_grid_index(g, i, j, k), ni = vp_grid_index(g, n[0], n[1], n[2]);
    const uint16_t lc = d->labels[ci], ln = d->labels[ni];
    const int P[3] = {i + d->off[0], j + d->off[1], k + d->off[2]};
    int Q[3] = {P[0], P[1], P[2]};
    Q[axis]++;
    /* (Q lies in P's block unless P is the last voxel of its block along axis) */
    uint64_t mk = vp_geometry_mask(geo, P[0], P[1], P[2]);
    if ((P[axis] & (VP_LS_DIM - 1)) == VP_LS_DIM - 1) mk |= vp_geometry_mask(geo, Q[0], Q[1], Q[2]);
    out->aperture = 1.0f;
    out->n = 1;
    out->p[0] = (vp_geom_piece){lc, 1.0f};
    out->nd = out->nl = out->ns = 0;
    if (!mk && lc == ln) return; /* no field varies here (so no surface passes near): one tissue */
    const int pad = lc == d->pad_id || ln == d->pad_id;
    /* uncrossed, between two cells of one tissue: vp_geometry_crosses would find nothing, so the
     * centres' values need not be read */
    if (lc != ln || !uncrossed) {
        /* the fields that vary here first: most faces of the band cross nothing and are not cut */
        const float *va = vp_fg_get(m, vp, P, mk), *vb = vp_fg_get(m, vq, Q, mk);
        if (lc != ln || vp_geometry_crosses(geo, mk, va, vb)) {
            vp_fg_get(m, vp, P, vp_fg_all(geo)), vp_fg_get(m, vq, Q, vp_fg_all(geo));
            /* in one block the fields not allocated there take its constant at both centres */
            const uint64_t may = (P[axis] & (VP_LS_DIM - 1)) != VP_LS_DIM - 1 ? mk : vp_fg_all(geo);
            out->n = vp_geometry_compose_fields(geo, may, va, vb, out->p);
            if (pad) /* the air on a pad's face is the pad's saline, up to the true skin */
                for (int q = 0; q < out->n; q++)
                    if (out->p[q].tissue == 0) out->p[q].tissue = d->pad_id;
        }
    }
    if (pad) return; /* the pad fills whatever of its faces lies outside the body */
    /* a face is cut where a non-conducting cell (air, sinus; a pad conducts) touches it along an
     * edge: the ring of the eight cells beside its two, which vp_fg_receive reads again */
    int cut = 0;
    ring->ok = 1, ring->inside = 0;
    /* direction q's step (vp_fg_dir_axis, vp_fg_dir_step) as an offset, and whether it stays in
     * the grid: the same for both cells (they differ along the axis only) */
    const int c3[3] = {i, j, k}, dims[3] = {g->nx, g->ny, g->nz};
    const ptrdiff_t stride[3] = {1, g->nx, (ptrdiff_t)g->nx * g->ny};
    const ptrdiff_t step[4] = {-stride[t1], stride[t1], -stride[t2], stride[t2]};
    const int in[4] = {c3[t1] >= 1, c3[t1] + 1 < dims[t1], c3[t2] >= 1, c3[t2] + 1 < dims[t2]};
    const uint16_t *lab[2] = {d->labels + ci, d->labels + ni};
    if (in[0] & in[1] & in[2] & in[3]) { /* the whole ring in the grid (nearly every face): one
                                            loop of fixed trips, unrolled */
        ring->inside = 0xFFu;
        for (int side = 0; side < 2; side++)
            for (int q = 0; q < 4; q++) {
                const uint16_t l = ring->lab[side][q] = lab[side][step[q]];
                cut |= !(m->sigma_of_id[l] > 0);
            }
    } else {
        for (int q = 0; q < 4; q++) {
            if (!in[q]) {
                cut = 1;
                continue;
            }
            for (int side = 0; side < 2; side++) {
                const uint16_t l = ring->lab[side][q] = lab[side][step[q]];
                ring->inside |= 1u << (4 * side + q);
                cut |= !(m->sigma_of_id[l] > 0);
            }
        }
    }
    if (!cut) return;
    for (int q = 0; q < 4; q++) { /* the fields that vary anywhere around the face */
        int e[3] = {P[0], P[1], P[2]};
        e[t1] += q & 1 ? 1 : -1, e[t2] += q & 2 ? 1 : -1;
        mk |= vp_geometry_mask(geo, e[0], e[1], e[2]);
        e[axis]++;
        mk |= vp_geometry_mask(geo, e[0], e[1], e[2]);
    }
    out->aperture = aperture(m, mk, vp_fg_get(m, vp, P, vp_fg_all(geo)), P, axis);
}

void vp_face_geom_compose(const vp_face_geom *m, int i, int j, int k, int axis, vp_face_comp *out)
{
    if (m->cache && vp_face_cache_get(m->cache, i, j, k, axis, out)) return;
    if (m->geo->released) {
        /* a face its cache lacks after the geometry's values were released
         * (vp_solution.release_geometry): a bug of the caller, stopped here rather than composed
         * from values that are gone */
        fprintf(stderr, "voxphantom: internal error: face (%d,%d,%d) axis %d composed after its geometry was released\n",
                i, j, k, axis);
        abort();
    }
    vp_fg_vals vp = {0}, vq = {0};
    vp_fg_ring ring;
    vp_fg_own(m, i, j, k, axis, 0, out, &vp, &vq, &ring);
    const unsigned cand = vp_fg_receive(m, i, j, k, axis, out, &ring);
    for (int q = 0; q < 4; q++) {
        if (!(cand >> q & 1)) continue;
        int c[3] = {i, j, k};
        c[vp_fg_dir_axis(axis, q)] += vp_fg_dir_step(q);
        vp_fg_vals cp = {0}, cq = {0};
        vp_face_comp C;
        vp_fg_ring cr;
        vp_fg_own(m, c[0], c[1], c[2], axis, 0, &C, &cp, &cq, &cr);
        vp_fg_donor dg;
        vp_fg_donor_make(m, c[0], c[1], c[2], axis, &C, &cp, &cq, &dg);
        const int qc = vp_fg_donor_qc(&dg, axis, q);
        if (qc < 0) continue;
        vp_geom_piece *sp = out->store + 2 * VP_GEOM_MAX_PIECES * out->nd, *sw = sp + VP_GEOM_MAX_PIECES;
        memcpy(sp, C.p, (size_t)C.n * sizeof *sp);
        memcpy(sw, dg.w, (size_t)dg.nw * sizeof *sw);
        int cn[3] = {c[0], c[1], c[2]};
        cn[axis]++;
        const vp_grid *g = &m->dom->grid;
        out->d[out->nd++] = (vp_face_donor){sp,
                                            sw,
                                            dg.coef,
                                            m->dom->labels[vp_grid_index(g, c[0], c[1], c[2])],
                                            m->dom->labels[vp_grid_index(g, cn[0], cn[1], cn[2])],
                                            {dg.beyond[0], dg.beyond[1]},
                                            {dg.next[0], dg.next[1]},
                                            (uint8_t)C.n,
                                            (uint8_t)dg.nw,
                                            (uint8_t)qc,
                                            0 /* (a receiver's donor: keeping is not asked) */};
    }
    out->ns = 0;
    const vp_grid *g = &m->dom->grid;
    int cn[3] = {i, j, k};
    cn[axis]++;
    const uint16_t l0 = m->dom->labels[vp_grid_index(g, i, j, k)];
    const uint16_t l1 = m->dom->labels[vp_grid_index(g, cn[0], cn[1], cn[2])];
    if (out->n > 1 && l0 != l1) { /* a cut face between two tissues: its own deficit, which it may keep */
        vp_fg_donor dg;
        vp_fg_donor_make(m, i, j, k, axis, out, &vp, &vq, &dg);
        if (!dg.valid) return;
        memcpy(out->self_w, dg.w, (size_t)dg.nw * sizeof *out->self_w);
        out->self = (vp_face_donor){out->p,          out->self_w, dg.coef, l0, l1, {dg.beyond[0], dg.beyond[1]},
                                    {dg.next[0], dg.next[1]}, (uint8_t)out->n, (uint8_t)dg.nw, VP_DONOR_SELF,
                                    (uint8_t)vp_fg_linked(m, i, j, k, axis)};
        out->ns = 1;
    }
}

/* series resistance factor sum len / sigma (INFINITY when a piece does not conduct) */
static double pieces_r(const vp_face_comp *c, const float *sig)
{
    double r = 0;
    for (int q = 0; q < c->n; q++) {
        float s = sig[c->p[q].tissue];
        if (!(s > 0)) return INFINITY;
        r += c->p[q].len / s;
    }
    return r;
}

/* Whether cut face x keeps its deficit with conductivities sig (vp_face_donor): its conductor
 * K ends there in the receiving direction, its pieces are its two centres' tissues, and its
 * other tissue X, along the axis, is neither a resistive layer between better conductors nor
 * the worse of K's two neighbours. Kept on x, D ties X's centre to K across X's piece of the
 * segment; X is then the side whose centre lies nearer the layer in resistance, and no
 * resistive layer that the current must cross is bridged. */
static inline float key_sigma(const float *sig, uint16_t t) { return t ? sig[t] : 0.0f; } /* 0: none */

static int donor_keeps(const vp_face_donor *x, const float *sig)
{
    const float s0 = sig[x->l0], s1 = sig[x->l1];
    const int qc = s1 > s0; /* K: the upper centre's tissue */
    if (x->linked >> qc & 1) return 0; /* K goes on through an edge link, which carries D */
    const float sk = qc ? s1 : s0, sx = qc ? s0 : s1;
    /* K goes on: a parallel face inside it may take D (next[] is K itself where a third
     * tissue's piece lies between the centres) */
    if (key_sigma(sig, x->next[qc]) >= sk) return 0;
    /* beyond X (away from K) and beyond K (away from X) */
    return !(key_sigma(sig, x->beyond[qc ? 0 : 1]) > sx) && !(key_sigma(sig, x->beyond[qc ? 1 : 0]) > sx);
}

/* Whether cut face x holds a layer between its centres that gives with sig (a third tissue
 * conducting better than both centres': vp_face_layer_gives, on one side or the other). Its
 * tangential conductance then goes to the faces beside the nearer centre (face_layers.h), and
 * x's deficit, most of which is that layer's, is not moved or kept as well. */
static int donor_layered(const vp_face_donor *x, const float *sig)
{
    for (int q = 0; q < x->n; q++) {
        const uint16_t t = x->p[q].tissue;
        if (t != x->l0 && t != x->l1 && vp_face_layer_better(sig[t], sig[x->l0], sig[x->l1])) return 1;
    }
    return 0;
}

/* The deficit donor x gives to face c with conductivities sig (0 where it gives nothing); x
 * may be c's own (qc = VP_DONOR_SELF). layered: vp_face_geom.layered. */
static double donor_g(const vp_face_comp *c, const vp_face_donor *x, const float *sig, int layered, double *r_out)
{
    const float s0 = sig[x->l0], s1 = sig[x->l1];
    /* a face that may take D lies inside a tissue as good as K, so next[qc] is that tissue and
     * x does not keep D: each deficit goes to one face at most */
    const int gives = x->qc == VP_DONOR_SELF ? donor_keeps(x, sig)
                                              : (s1 > s0) == (x->qc != 0) && sig[c->p[0].tissue] >= fmaxf(s0, s1);
    if (!gives || (layered && donor_layered(x, sig))) return 0;
    double r = 0, mean = 0;
    for (int q = 0; q < x->n; q++) r += x->p[q].len / sig[x->p[q].tissue];
    for (int q = 0; q < x->nw; q++) mean += x->w[q].len * sig[x->w[q].tissue];
    const double D = x->coef * (mean - 1 / r);
    *r_out = r;
    return D > 0 ? D : 0;
}

double vp_face_geom_g(const vp_face_geom *m, int axis, const vp_face_comp *c, const float *sigma_of_id)
{
    double r = pieces_r(c, sigma_of_id);
    if (!(isfinite(r) && r > 0)) return 0;
    double gv = c->aperture * m->Aoh[axis] / r, lin = 0, rd;
    for (int q = 0; q < c->nd; q++) gv += donor_g(c, &c->d[q], sigma_of_id, m->layered, &rd);
    if (c->ns) gv += donor_g(c, &c->self, sigma_of_id, m->layered, &rd);
    for (int q = 0; q < c->nl; q++) lin += c->lin[q].len * sigma_of_id[c->lin[q].tissue];
    return gv + m->Aoh[axis] * lin;
}

/* Adds v to tissue t's entry of (tissue, sdg, *nt). */
static void sdg_add(uint16_t *tissue, double *sdg, int *nt, uint16_t t, double v)
{
    int s = 0;
    while (s < *nt && tissue[s] != t) s++;
    if (s == *nt) {
        if (s == VP_GEOM_MAX_PIECES) return; /* cannot happen: a few tissues meet at a face */
        tissue[s] = t, sdg[s] = 0, (*nt)++;
    }
    sdg[s] += v;
}

int vp_face_geom_sdg(const vp_face_geom *m, int axis, const vp_face_comp *c, uint16_t *tissue, double *sdg)
{
    /* g = a A/h / R with R = sum_p len_p / sigma_p: sigma_t dg/dsigma_t =
     * a A/h (sum_{p of t} len_p / sigma_t) / R^2, which sums to g over t; a donor's
     * D = coef (sum_t w_t sigma_t - 1/R_C) likewise gives coef w_t sigma_t and
     * -coef (len_p / sigma_p) / R_C^2, and the body beside air A/h w_t sigma_t */
    const float *sig = m->sigma_of_id;
    double r = pieces_r(c, sig);
    if (!(isfinite(r) && r > 0)) return 0;
    if (c->n == 1 && c->nd == 0 && c->ns == 0 && c->nl == 0) {
        /* nine faces in ten of a power pass: one piece, nothing moved onto it; the general
         * loops' one term, in their order of operations (the same bits) */
        tissue[0] = c->p[0].tissue;
        sdg[0] = 0.0 + c->aperture * m->Aoh[axis] * (c->p[0].len / sig[c->p[0].tissue]) / (r * r);
        return 1;
    }
    int nt = 0;
    for (int q = 0; q < c->n; q++) {
        uint16_t t = c->p[q].tissue;
        sdg_add(tissue, sdg, &nt, t, c->aperture * m->Aoh[axis] * (c->p[q].len / sig[t]) / (r * r));
    }
    for (int q = 0; q < c->nd + c->ns; q++) {
        const vp_face_donor *x = q < c->nd ? &c->d[q] : &c->self;
        double rd;
        if (!(donor_g(c, x, sig, m->layered, &rd) > 0)) continue;
        for (int p = 0; p < x->nw; p++) sdg_add(tissue, sdg, &nt, x->w[p].tissue, x->coef * x->w[p].len * sig[x->w[p].tissue]);
        for (int p = 0; p < x->n; p++)
            sdg_add(tissue, sdg, &nt, x->p[p].tissue, -x->coef * (x->p[p].len / sig[x->p[p].tissue]) / (rd * rd));
    }
    for (int q = 0; q < c->nl; q++)
        sdg_add(tissue, sdg, &nt, c->lin[q].tissue, m->Aoh[axis] * c->lin[q].len * sig[c->lin[q].tissue]);
    return nt;
}

/* The conductance that the layers between the centres give a face along axis, from its
 * candidates e[0 .. n-1] (face_layers.h), and each tissue's share of sigma dg/dsigma into
 * (tissue, sdg, *nt) when tissue is not NULL: sigma_t's +len_t sigma_t A/h / 2, the side's own
 * -len_t sigma_xs A/h / 2 (the layer's piece no longer counted as that tissue). */
static double layers_g(const vp_face_geom *m, int axis, const vp_face_layer *e, size_t n, uint16_t *tissue, double *sdg,
                       int *nt)
{
    const float *sig = m->sigma_of_id;
    double g = 0;
    for (size_t q = 0; q < n; q++) {
        if (!vp_face_layer_gives(&e[q], sig)) continue;
        const double w = 0.5 * e[q].len_t * m->Aoh[axis];
        g += w * (sig[e[q].t] - sig[e[q].xs]);
        if (tissue) sdg_add(tissue, sdg, nt, e[q].t, w * sig[e[q].t]), sdg_add(tissue, sdg, nt, e[q].xs, -w * sig[e[q].xs]);
    }
    return g;
}

double vp_face_geom_face_g(const void *ctx, int i, int j, int k, int axis)
{
    const vp_face_geom *m = ctx;
    uint16_t t;
    double g;
    /* a face of one tissue: its conductance from the table, without composing it */
    if (m->cache && vp_face_cache_one(m->cache, i, j, k, axis, &t) && t < VP_FG_ONE_TISSUES) {
        g = m->g_one[t][axis];
    } else {
        vp_face_comp c;
        vp_face_geom_compose(m, i, j, k, axis, &c);
        g = vp_face_geom_g(m, axis, &c, m->sigma_of_id);
    }
    const vp_face_layer *e;
    const size_t n = m->nlayers && g > 0 ? vp_face_layers_find(m->layers, m->nlayers, vp_face_key(m, i, j, k, axis), &e) : 0;
    return n ? g + layers_g(m, axis, e, n, NULL, NULL, NULL) : g;
}

void vp_face_geom_row(const vp_face_geom *m, int j, int k, vp_face_row *r)
{
    vp_face_cache_row(m->cache, j, k, r);
    r->j = j, r->k = k; /* (also without a cache) */
    r->ly = NULL, r->nly = r->ly_at = 0;
    if (!m->nlayers) return;
    /* the keys of the row's faces: 3 * (its cells' indices) + axis */
    const vp_grid *g = &m->dom->grid;
    const vp_face_layer *a, *b;
    r->key0 = vp_face_key(m, 0, j, k, 0);
    vp_face_layers_find(m->layers, m->nlayers, r->key0, &a);
    vp_face_layers_find(m->layers, m->nlayers, r->key0 + 3 * (uint64_t)g->nx, &b);
    r->ly = a, r->nly = (size_t)(b - a);
}

/* The face from cell (i, r's row) along axis: 1 where the cache keeps it as one piece of tissue
 * *t (c untouched), else 0 with its composition in c (the cache's, or afresh where the cache does
 * not hold it, as vp_face_geom_compose gives it). */
static int row_comp(const vp_face_geom *m, vp_face_row *r, int i, int axis, uint16_t *t, vp_face_comp *c)
{
    const int got = vp_face_row_get(r, i, axis, t, c);
    if (got == 1) return 1;
    if (!got) vp_face_geom_compose(m, i, r->j, r->k, axis, c);
    return 0;
}

/* vp_face_geom_face_g of the face from cell (i, r's row) along axis: row_g_any for any face, row_g
 * with a face of one tissue from the table inline (the composition's large frame stays out of it). */
static __attribute__((noinline)) double row_g_any(const vp_face_geom *m, vp_face_row *r, int i, int axis)
{
    uint16_t t;
    vp_face_comp c;
    if (row_comp(m, r, i, axis, &t, &c)) vp_face_comp_one(&c, t);
    return vp_face_geom_g(m, axis, &c, m->sigma_of_id);
}

static inline double row_g(const vp_face_geom *m, vp_face_row *r, int i, int axis)
{
    uint16_t t;
    if (vp_face_row_one(r, i, axis, &t) && t < VP_FG_ONE_TISSUES) return m->g_one[t][axis]; /* (r's cache is m's) */
    return row_g_any(m, r, i, axis);
}

int vp_face_geom_row_sdg_any(const vp_face_geom *m, vp_face_row *r, int i, int axis, uint16_t *tissue, double *sdg)
{
    uint16_t t;
    vp_face_comp c;
    if (row_comp(m, r, i, axis, &t, &c)) vp_face_comp_one(&c, t); /* (the table's value, where it has one) */
    int nt = vp_face_geom_sdg(m, axis, &c, tissue, sdg);
    const vp_face_layer *e;
    const size_t n = nt ? vp_face_row_layers(r, i, axis, &e) : 0; /* (a face outside the system, nt = 0, takes none) */
    if (n) layers_g(m, axis, e, n, tissue, sdg, &nt);
    return nt;
}

void vp_face_geom_face_row(const void *ctx, int i0, int n, int j, int k, const uint8_t *want, float *const g[3])
{
    const vp_face_geom *m = ctx;
    vp_face_row r;
    vp_face_geom_row(m, j, k, &r);
    if (!r.nly) { /* (most rows: no layer candidate, the plain loop) */
        for (int x = 0; x < n; x++)
            for (int d = 0; d < 3; d++)
                if (want[x] >> d & 1) g[d][x] = (float)row_g(m, &r, i0 + x, d);
        return;
    }
    for (int x = 0; x < n; x++)
        for (int d = 0; d < 3; d++)
            if (want[x] >> d & 1) {
                double v = row_g(m, &r, i0 + x, d);
                const vp_face_layer *e;
                const size_t nl = v > 0 ? vp_face_row_layers(&r, i0 + x, d, &e) : 0;
                if (nl) v += layers_g(m, d, e, nl, NULL, NULL, NULL);
                g[d][x] = (float)v;
            }
}
