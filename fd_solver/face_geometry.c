/* Face conductances from the sub-voxel geometry (vp_face_geom.h): the tissue pieces along the
 * centre-centre segment, the conducting aperture of faces that a non-conducting region cuts,
 * their series conductance, and its conductivity derivatives for the voltage responses. */
#include "vp_face_geom.h"

#include <math.h>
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

/* Field values at label voxel (i,j,k): exact where the field is sampled, else its block's
 * constant (on the same side of every level as every voxel of the block). */
static void gather(const vp_geometry *g, int i, int j, int k, float *v)
{
    for (int f = 0; f < g->n_field; f++) v[f] = vp_levelset_get(&g->field[f].ls, i, j, k);
}

static inline int tissue_conducts(const vp_face_geom *m, uint16_t t) { return t != 0 && m->sigma_of_id[t] > 0; }

/* Conducting fraction of the face from label voxel P to P + e_axis: the tissue at
 * VP_FACE_SAMPLES^2 points of its square in the plane halfway between the centres, where each
 * field of mask is the mean of its two centre planes, bilinear between the 3 x 3 voxels around
 * the face (the other fields are base's constants). */
static float aperture(const vp_face_geom *m, uint64_t mask, const float *base, const int P[3], int axis)
{
    const vp_geometry *geo = m->geo;
    const int t1 = (axis + 1) % 3, t2 = (axis + 2) % 3;
    float mid[3][3][VP_GEOM_MAX_FIELDS]; /* [u + 1][v + 1]: midplane values at tangential offsets u, v */
    for (int u = -1; u <= 1; u++)
        for (int v = -1; v <= 1; v++) {
            int a[3] = {P[0], P[1], P[2]};
            a[t1] += u, a[t2] += v;
            int b[3] = {a[0], a[1], a[2]};
            b[axis]++;
            float *out = mid[u + 1][v + 1];
            memcpy(out, base, (size_t)geo->n_field * sizeof *out);
            for (uint64_t mk = mask; mk; mk &= mk - 1) {
                int f = __builtin_ctzll(mk);
                out[f] = 0.5f * (vp_levelset_get(&geo->field[f].ls, a[0], a[1], a[2]) +
                                 vp_levelset_get(&geo->field[f].ls, b[0], b[1], b[2]));
            }
        }
    int on = 0;
    float v[VP_GEOM_MAX_FIELDS];
    memcpy(v, base, (size_t)geo->n_field * sizeof *v);
    for (int q1 = 0; q1 < VP_FACE_SAMPLES; q1++)
        for (int q2 = 0; q2 < VP_FACE_SAMPLES; q2++) {
            /* sample (s1, s2) in (-1/2, 1/2)^2: bilinear in the quadrant of the 3 x 3 that holds it */
            double s1 = (q1 + 0.5) / VP_FACE_SAMPLES - 0.5, s2 = (q2 + 0.5) / VP_FACE_SAMPLES - 0.5;
            int u = s1 < 0 ? -1 : 1, w = s2 < 0 ? -1 : 1;
            double a1 = fabs(s1), a2 = fabs(s2);
            const float *c00 = mid[1][1], *c10 = mid[1 + u][1], *c01 = mid[1][1 + w], *c11 = mid[1 + u][1 + w];
            for (uint64_t mk = mask; mk; mk &= mk - 1) {
                int f = __builtin_ctzll(mk);
                v[f] = (float)((1 - a1) * (1 - a2) * c00[f] + a1 * (1 - a2) * c10[f] + (1 - a1) * a2 * c01[f] +
                               a1 * a2 * c11[f]);
            }
            on += tissue_conducts(m, vp_geometry_tissue(geo, v));
        }
    /* a face between two conducting centres conducts: at least one sample's share */
    return (float)(on ? on : 1) / (VP_FACE_SAMPLES * VP_FACE_SAMPLES);
}

void vp_face_geom_compose(const vp_face_geom *m, int i, int j, int k, int axis, vp_face_comp *out)
{
    if (m->cache && vp_face_cache_get(m->cache, i, j, k, axis, out)) return;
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
    uint64_t mk = vp_geometry_mask(geo, P[0], P[1], P[2]) | vp_geometry_mask(geo, Q[0], Q[1], Q[2]);
    out->aperture = 1.0f;
    out->n = 1;
    out->p[0] = (vp_geom_piece){lc, 1.0f};
    if (!mk && lc == ln) return; /* no field varies here (so no surface passes near): one tissue */
    float va[VP_GEOM_MAX_FIELDS], vb[VP_GEOM_MAX_FIELDS];
    gather(geo, P[0], P[1], P[2], va);
    gather(geo, Q[0], Q[1], Q[2], vb);
    const int pad = lc == d->pad_id || ln == d->pad_id;
    if (lc != ln || vp_geometry_crosses(geo, mk, va, vb)) {
        out->n = vp_geometry_compose(geo, va, vb, out->p);
        if (pad) /* the air on a pad's face is the pad's saline, up to the true skin */
            for (int q = 0; q < out->n; q++)
                if (out->p[q].tissue == 0) out->p[q].tissue = d->pad_id;
    }
    if (pad) return; /* the pad fills whatever of its faces lies outside the body */
    /* a face is cut where a non-conducting cell (air, sinus; a pad conducts) touches it along an edge */
    int cut = 0;
    for (int side = 0; side < 2 && !cut; side++)
        for (int q = 0; q < 4 && !cut; q++) {
            int e[3] = {side ? n[0] : i, side ? n[1] : j, side ? n[2] : k};
            e[q < 2 ? t1 : t2] += q & 1 ? 1 : -1;
            cut = e[0] < 0 || e[1] < 0 || e[2] < 0 || e[0] >= g->nx || e[1] >= g->ny || e[2] >= g->nz ||
                  !(m->sigma_of_id[d->labels[vp_grid_index(g, e[0], e[1], e[2])]] > 0);
        }
    if (!cut) return;
    for (int q = 0; q < 4; q++) { /* the fields that vary anywhere around the face */
        int e[3] = {P[0], P[1], P[2]};
        e[t1] += q & 1 ? 1 : -1, e[t2] += q & 2 ? 1 : -1;
        mk |= vp_geometry_mask(geo, e[0], e[1], e[2]);
        e[axis]++;
        mk |= vp_geometry_mask(geo, e[0], e[1], e[2]);
    }
    out->aperture = aperture(m, mk, va, P, axis);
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

double vp_face_geom_g(const vp_face_geom *m, int axis, const vp_face_comp *c, const float *sigma_of_id)
{
    double r = pieces_r(c, sigma_of_id);
    return isfinite(r) && r > 0 ? c->aperture * m->Aoh[axis] / r : 0;
}

int vp_face_geom_sdg(const vp_face_geom *m, int axis, const vp_face_comp *c, uint16_t *tissue, double *sdg)
{
    /* g = a A/h / R with R = sum_p len_p / sigma_p: sigma_t dg/dsigma_t =
     * a A/h (sum_{p of t} len_p / sigma_t) / R^2, which sums to g over t */
    double r = pieces_r(c, m->sigma_of_id);
    if (!(isfinite(r) && r > 0)) return 0;
    int nt = 0;
    for (int q = 0; q < c->n; q++) {
        uint16_t t = c->p[q].tissue;
        double v = c->aperture * m->Aoh[axis] * (c->p[q].len / m->sigma_of_id[t]) / (r * r);
        int s = 0;
        while (s < nt && tissue[s] != t) s++;
        if (s == nt) tissue[nt] = t, sdg[nt++] = 0;
        sdg[s] += v;
    }
    return nt;
}

double vp_face_geom_face_g(const void *ctx, int i, int j, int k, int axis)
{
    const vp_face_geom *m = ctx;
    vp_face_comp c;
    vp_face_geom_compose(m, i, j, k, axis, &c);
    return vp_face_geom_g(m, axis, &c, m->sigma_of_id);
}
