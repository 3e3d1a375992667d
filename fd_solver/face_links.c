/* Edge links (face_links.h). A conductor thinner than a voxel, running obliquely to the grid,
 * holds cell centres that touch each other only through edges: the staircase of its cells has
 * no face between two of them, and the current along it must pass through the cells beside
 * each step, whose centres (and potentials) lie in the poorer conductors around it. The 4 mm
 * head's 3 mm CSF is about a hundred islands in face connectivity and one in edge
 * connectivity; without links its shunt conducted like a CSF of half its conductivity.
 *
 * A link joins cells A and C = A + e_a +- e_b of tissue T whose two common face neighbours B =
 * A + e_a and B' = A +- e_b hold other conducting tissues, each a poorer conductor than T. Its
 * conductance is that of T on the window between the two diagonals' crossing: the rectangle
 * from B's centre to B''s centre (length d = |BB'| = |AC|) along the edge (its length h_c),
 *     g = sigma_T * f * d * h_c / d = sigma_T * f * h_c,
 * f the fraction of the window's samples (NS along BB', NU along the edge) that the geometry
 * puts in T. A slab of thickness t crossing the window at 45 degrees covers f = t / d of it and
 * gets g = sigma_T t h_c / d: the slab's conductance along its staircase, one step per link. A
 * window entirely in T gets a face's sigma h: where T is thick, B or B' is T and there is no
 * link. */
#include "face_links.h"

#include <stdlib.h>
#include <string.h>

#include "vp_log.h"

#define NS 8 /* window samples along BB' */
#define NU 4 /* and along the edge */

typedef struct {
    size_t a, c;
    float w;
    uint16_t t, tb[2];
} link_rec;

typedef struct { /* one plane's links */
    link_rec *r;
    size_t n, cap;
} plane_links;

static inline uint16_t lab_at(const vp_domain *d, const int p[3])
{
    const vp_grid *g = &d->grid;
    if (p[0] < 0 || p[1] < 0 || p[2] < 0 || p[0] >= g->nx || p[1] >= g->ny || p[2] >= g->nz) return 0;
    return d->labels[vp_grid_index(g, p[0], p[1], p[2])];
}

/* the fraction of the window of link A -> B, B' in tissue t (voxel coordinates of the geometry) */
static float window_fraction(const vp_geometry *geo, const vp_domain *dom, const int B[3], const int Bp[3], int c,
                             uint16_t t)
{
    float v[VP_GEOM_MAX_FIELDS];
    int hit = 0;
    for (int q = 0; q < NS; q++)
        for (int u = 0; u < NU; u++) {
            const double s = (q + 0.5) / NS;
            double p[3];
            for (int e = 0; e < 3; e++) p[e] = B[e] + s * (Bp[e] - B[e]) + dom->off[e];
            p[c] += (u + 0.5) / NU - 0.5;
            vp_geometry_values_at(geo, p, v);
            hit += vp_geometry_tissue(geo, v) == t;
        }
    return (float)hit / (NS * NU);
}

static int plane_add(plane_links *pl, const link_rec *r)
{
    if (pl->n == pl->cap) {
        const size_t cap = pl->cap ? 2 * pl->cap : 64;
        link_rec *q = realloc(pl->r, cap * sizeof *q);
        if (!q) return -1;
        pl->r = q, pl->cap = cap;
    }
    pl->r[pl->n++] = *r;
    return 0;
}

/* the candidate links of plane k: every edge contact of one tissue between two other conducting
 * tissues (whether a link conducts is decided by the conductivities: vp_face_links_g) */
static int plane_build(const vp_geometry *geo, const vp_domain *dom, const float *sig, int k, plane_links *pl)
{
    const vp_grid *g = &dom->grid;
    const double h[3] = {g->spacing_mm[0] * 1e-3, g->spacing_mm[1] * 1e-3, g->spacing_mm[2] * 1e-3};
    for (int j = 0; j < g->ny; j++) {
        const uint16_t *row = dom->labels + vp_grid_index(g, 0, j, k);
        for (int i = 0; i < g->nx; i++) {
            const uint16_t t = row[i];
            if (!(sig[t] > 0) || t == dom->pad_id) continue;
            for (int a = 0; a < 2; a++)
                for (int b = a + 1; b < 3; b++)
                    for (int s = -1; s <= 1; s += 2) {
                        int B[3] = {i, j, k}, Bp[3] = {i, j, k}, C[3] = {i, j, k};
                        B[a]++, Bp[b] += s, C[a]++, C[b] += s;
                        if (lab_at(dom, C) != t) continue;
                        const uint16_t t1 = lab_at(dom, B), t2 = lab_at(dom, Bp);
                        /* (at most one side outside the body: else the link could join two bodies) */
                        if (t1 == t || t2 == t || t1 == dom->pad_id || t2 == dom->pad_id || !(sig[t1] > 0 || sig[t2] > 0))
                            continue;
                        const int c = 3 - a - b;
                        const float f = window_fraction(geo, dom, B, Bp, c, t);
                        if (!(f > 0)) continue;
                        const size_t xa = vp_grid_index(g, i, j, k), xc = vp_grid_index(g, C[0], C[1], C[2]);
                        const link_rec r = {xa < xc ? xa : xc, xa < xc ? xc : xa, (float)(f * h[c]), t, {t1, t2}};
                        if (plane_add(pl, &r)) return -1;
                    }
        }
    }
    return 0;
}

vp_status vp_face_links_build(const vp_geometry *geo, const vp_domain *dom, const float *sigma_of_id, vp_face_links *out)
{
    memset(out, 0, sizeof *out);
    const int nz = dom->grid.nz;
    plane_links *pl = calloc((size_t)(nz > 0 ? nz : 1), sizeof *pl);
    if (!pl) return vp_error_set(VP_ERR_MEM, "solve: out of memory for the edge links");
    const double t0 = vp_time_now();
    int fail = 0;
#pragma omp parallel for schedule(dynamic, 1) reduction(| : fail)
    for (int k = 0; k < nz; k++) fail |= plane_build(geo, dom, sigma_of_id, k, &pl[k]);
    size_t n = 0;
    for (int k = 0; k < nz; k++) n += pl[k].n;
    vp_status st = VP_OK;
    if (fail || (n && (!(out->a = malloc(n * sizeof *out->a)) || !(out->c = malloc(n * sizeof *out->c)) ||
                       !(out->w = malloc(n * sizeof *out->w)) || !(out->t = malloc(n * sizeof *out->t)) ||
                       !(out->tb = malloc(2 * n * sizeof *out->tb))))) {
        vp_face_links_free(out);
        st = vp_error_set(VP_ERR_MEM, "solve: out of memory for the edge links");
    } else {
        for (int k = 0; k < nz; k++) /* in plane order: the same list on any number of threads */
            for (size_t q = 0; q < pl[k].n; q++) {
                const link_rec *r = &pl[k].r[q];
                out->a[out->n] = r->a, out->c[out->n] = r->c, out->w[out->n] = r->w, out->t[out->n] = r->t;
                out->tb[2 * out->n] = r->tb[0], out->tb[2 * out->n + 1] = r->tb[1];
                out->n++;
            }
    }
    for (int k = 0; k < nz; k++) free(pl[k].r);
    free(pl);
    vp_log_debug("solve: %zu edge links (candidates) in %.3f s", out->n, vp_time_now() - t0);
    return st;
}

void vp_face_links_g(const vp_face_links *l, const float *sig, float *g)
{
    for (size_t q = 0; q < l->n; q++) {
        const float st = sig[l->t[q]], s1 = sig[l->tb[2 * q]], s2 = sig[l->tb[2 * q + 1]];
        /* T the better conductor on both sides, one of them conducting */
        g[q] = st > s1 && st > s2 && (s1 > 0 || s2 > 0) ? st * l->w[q] : 0.0f;
    }
}

void vp_face_links_free(vp_face_links *l)
{
    free(l->a), free(l->c), free(l->w), free(l->t), free(l->tb);
    memset(l, 0, sizeof *l);
}
