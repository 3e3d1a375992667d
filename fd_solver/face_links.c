/* Edge links (face_links.h). A conductor thinner than a voxel, running obliquely to the grid,
 * holds cell centres that touch each other only through edges: the staircase of its cells has
 * no face between two of them, and the current along it must pass through the cells beside
 * each step, whose centres (and potentials) lie in the poorer conductors around it. The 4 mm
 * head's 3 mm CSF labels are 106 islands in face connectivity and one in edge connectivity;
 * without links the 4-shell sphere with the head's layers conducted like a CSF of about half
 * its conductivity (docs/validation.md).
 *
 * A link joins cells A and C = A + e_a +- e_b of tissue T whose two common face neighbours B =
 * A + e_a and B' = A +- e_b hold other tissues, each a poorer conductor than T, one of them at
 * most outside the body (air) and neither a pad. Its
 * conductance is that of T on the window between the two diagonals' crossing: the rectangle
 * from B's centre to B''s centre (length d = |BB'| = |AC|) along the edge (its length h_c),
 *     g = sigma_T * f * d * h_c / d = sigma_T * f * h_c,
 * f the fraction of the window in T, from the geometry's level sets on the line from B's
 * centre to B''s. A slab of thickness t crossing the window at 45 degrees covers f = t / d of it and
 * gets g = sigma_T t h_c / d: the slab's conductance along its staircase, one step per link. A
 * window entirely in T gets a face's sigma h: where T is thick, B or B' is T and there is no
 * link. */
#include "face_links.h"

#include <stdlib.h>
#include <string.h>

#include "vp_log.h"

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

/* The fraction of link A -> C's window in tissue t: the tissue pieces of the segment from B's
 * centre to B''s, the fields taken linear between their values at the two centres
 * (vp_geometry_compose, as a face's segment takes them). The window's other direction, along the
 * edge, is taken as uniform: two voxel reads per link, where lines spread along the edge cost
 * eight interpolations and moved the 4 mm head's V0 by 4e-5. */
static float window_fraction(const vp_geometry *geo, const vp_domain *dom, const int B[3], const int Bp[3], uint16_t t)
{
    float va[VP_GEOM_MAX_FIELDS], vb[VP_GEOM_MAX_FIELDS];
    vp_geom_piece pc[VP_GEOM_MAX_PIECES];
    vp_geometry_values(geo, B[0] + dom->off[0], B[1] + dom->off[1], B[2] + dom->off[2], va);
    vp_geometry_values(geo, Bp[0] + dom->off[0], Bp[1] + dom->off[1], Bp[2] + dom->off[2], vb);
    const int n = vp_geometry_compose(geo, va, vb, pc);
    double f = 0;
    for (int m = 0; m < n; m++) f += pc[m].tissue == t ? pc[m].len : 0;
    return (float)f;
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

/* Candidate (i, j, k) -> C = (i, j, k) + e_a + s e_b: C of A's tissue t, the two cells beside the
 * edge of other tissues, not pads, at least one of them conducting (one outside the body at most:
 * else the link could join two bodies); whether it conducts is for the conductivities to say
 * (vp_face_links_g). */
static int try_link(const vp_geometry *geo, const vp_domain *dom, const float *sig, const int A[3], int a, int b, int s,
                    plane_links *pl)
{
    const vp_grid *g = &dom->grid;
    int B[3] = {A[0], A[1], A[2]}, Bp[3] = {A[0], A[1], A[2]}, C[3] = {A[0], A[1], A[2]};
    B[a]++, Bp[b] += s, C[a]++, C[b] += s;
    const uint16_t t = lab_at(dom, A), t1 = lab_at(dom, B), t2 = lab_at(dom, Bp);
    if (!(sig[t] > 0) || t == dom->pad_id || t1 == dom->pad_id || t2 == dom->pad_id || !(sig[t1] > 0 || sig[t2] > 0))
        return 0;
    const int c = 3 - a - b;
    const float f = window_fraction(geo, dom, B, Bp, t);
    if (!(f > 0)) return 0;
    const double h = g->spacing_mm[c] * 1e-3;
    const size_t xa = vp_grid_index(g, A[0], A[1], A[2]), xc = vp_grid_index(g, C[0], C[1], C[2]);
    const link_rec r = {xa < xc ? xa : xc, xa < xc ? xc : xa, (float)(f * h), t, {t1, t2}};
    return plane_add(pl, &r);
}

/* The cells of a row whose edge neighbour agrees with them while both cells beside the edge
 * differ: hit[i] for A = r0[i], B = rb0[i], B' = r1[i], C = rc[i] (a loop of plain comparisons,
 * vectorised; nearly every cell fails it). Returns whether any did. */
static int row_hits(const uint16_t *r0, const uint16_t *rb0, const uint16_t *r1, const uint16_t *rc, int n,
                    uint8_t *hit)
{
    unsigned any = 0;
    for (int i = 0; i < n; i++) {
        const unsigned h = (r0[i] == rc[i]) & (r0[i] != rb0[i]) & (r0[i] != r1[i]) & (r0[i] != 0);
        hit[i] = (uint8_t)h, any |= h;
    }
    return (int)any;
}

/* The candidate links of plane k; hit: nx bytes of scratch. */
static int plane_build(const vp_geometry *geo, const vp_domain *dom, const float *sig, int k, plane_links *pl,
                       uint8_t *hit)
{
    const vp_grid *g = &dom->grid;
    const int nx = g->nx;
    for (int j = 0; j < g->ny; j++) {
        const uint16_t *r00 = dom->labels + vp_grid_index(g, 0, j, k);
        for (int q = 0; q < 6; q++) { /* (a, b, s): (x, y, -+), (x, z, -+), (y, z, -+) */
            const int a = q < 4 ? 0 : 1, b = q < 2 ? 1 : 2, s = q & 1 ? 1 : -1;
            int nb[3] = {0, j, k};
            nb[b] += s; /* the row of B' */
            if (nb[1] < 0 || nb[1] >= g->ny || nb[2] < 0 || nb[2] >= g->nz || (a == 1 && j + 1 >= g->ny)) continue;
            const uint16_t *r1 = dom->labels + vp_grid_index(g, 0, nb[1], nb[2]);
            int any, n;
            if (a == 0) { /* B = A + x in A's row, C = B' + x */
                n = nx - 1;
                any = row_hits(r00, r00 + 1, r1, r1 + 1, n, hit);
            } else { /* a = y, b = z: B in row (j + 1, k), C in (j + 1, k + s) */
                n = nx;
                any = row_hits(r00, dom->labels + vp_grid_index(g, 0, j + 1, k), r1,
                               dom->labels + vp_grid_index(g, 0, j + 1, nb[2]), n, hit);
            }
            for (int i = 0; any && i < n; i++)
                if (hit[i]) {
                    const int A[3] = {i, j, k};
                    if (try_link(geo, dom, sig, A, a, b, s, pl)) return -1;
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
#pragma omp parallel reduction(| : fail)
    {
        uint8_t *hit = malloc((size_t)dom->grid.nx + 1);
        fail = !hit;
#pragma omp for schedule(dynamic, 1)
        for (int k = 0; k < nz; k++)
            if (hit) fail |= plane_build(geo, dom, sigma_of_id, k, &pl[k], hit);
        free(hit);
    }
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

static int cmp_u64(const void *a, const void *b)
{
    const uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return (x > y) - (x < y);
}

vp_status vp_face_links_faces(const vp_face_links *l, const float *g_link, const vp_domain *dom, uint64_t **keys, size_t *n)
{
    *keys = NULL, *n = 0;
    if (!l->n) return VP_OK;
    uint64_t *k = malloc(4 * l->n * sizeof *k);
    if (!k) return vp_error_set(VP_ERR_MEM, "solve: out of memory for the edge links");
    const vp_grid *g = &dom->grid;
    const size_t nx = (size_t)g->nx, nxy = nx * (size_t)g->ny;
    size_t m = 0;
    for (size_t q = 0; q < l->n; q++) {
        if (!(g_link[q] > 0)) continue;
        const size_t x[2] = {l->a[q], l->c[q]};
        const long d[3] = {(long)(x[1] % nx) - (long)(x[0] % nx), (long)(x[1] / nx % (size_t)g->ny) - (long)(x[0] / nx % (size_t)g->ny),
                           (long)(x[1] / nxy) - (long)(x[0] / nxy)};
        const size_t stride[3] = {1, nx, nxy};
        for (int e = 0; e < 3; e++) {
            if (!d[e]) continue;
            /* cell a's face towards c along e, and cell c's face back towards a along e */
            for (int s = 0; s < 2; s++) {
                const long step = s ? -d[e] : d[e];
                const size_t cell = x[s], other = step > 0 ? cell + stride[e] : cell - stride[e];
                const size_t lower = step > 0 ? cell : other;
                k[m++] = (3 * (uint64_t)lower + (uint64_t)e) << 1 | (uint64_t)(step < 0); /* the link's cell upper? */
            }
        }
    }
    qsort(k, m, sizeof *k, cmp_u64);
    if (!m) free(k), k = NULL;
    *keys = k, *n = m;
    return VP_OK;
}

void vp_face_links_free(vp_face_links *l)
{
    free(l->a), free(l->c), free(l->w), free(l->t), free(l->tb);
    memset(l, 0, sizeof *l);
}
