/* Mesh healing, the steps the study did by hand in MeshLab and ANSYS (ch. 3): merge duplicate
 * nodes, drop degenerate and duplicate faces, drop small components (fins on non-manifold edges
 * fall off with them), open up the remaining non-manifold edges, fill holes, split non-manifold
 * nodes, orient each component consistently and outward (ray parity, 2.3.8). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_topology.h"
#include "vp_surface.h"
#include "vp_union_find.h"
#include "vp_vec3.h"

vp_heal_opts vp_heal_defaults(void)
{
    vp_heal_opts o = {1e-6, 0.01, 1};
    return o;
}

/* Keeps faces with keep[f] != 0 (order preserved). */
static void keep_faces(vp_mesh *m, const uint8_t *keep)
{
    int32_t w = 0;
    for (int32_t f = 0; f < m->nt; f++) {
        if (!keep[f]) continue;
        memmove(m->t + 3 * (size_t)w, m->t + 3 * (size_t)f, sizeof(int32_t) * 3);
        if (m->tissue) m->tissue[w] = m->tissue[f];
        w++;
    }
    m->nt = w;
}

/* Merges nodes that fall in the same tol-sized cell, and the two ends of the shortest edge of
 * every zero-area face (so that the face becomes degenerate and is dropped). The merged nodes'
 * union-find (core/vp_union_find.h) links a's set under b's root, not the smaller one: the root is
 * the node kept, at its own position. */
static vp_status merge_nodes(vp_mesh *m, double tol, int64_t *merged)
{
    int32_t *par = malloc(sizeof(int32_t) * (size_t)(m->np ? m->np : 1));
    uint64_t *key = malloc(sizeof(uint64_t) * (size_t)(m->np ? m->np : 1));
    int64_t *idx = malloc(sizeof(int64_t) * (size_t)(m->np ? m->np : 1));
    if (!par || !key || !idx) {
        free(par), free(key), free(idx);
        return vp_error_set(VP_ERR_MEM, "heal: out of memory");
    }
    for (int32_t v = 0; v < m->np; v++) {
        par[v] = v;
        uint64_t h = 1469598103934665603ull;
        for (int a = 0; a < 3; a++) {
            int64_t q = (int64_t)floor(m->P[3 * (size_t)v + a] / tol + 0.5);
            h = (h ^ (uint64_t)q) * 1099511628211ull;
            h ^= h >> 29;
        }
        key[v] = h, idx[v] = v;
    }
    vp_status s = vp_sort_keys(key, idx, (size_t)m->np);
    for (int32_t i = 1; !s && i < m->np; i++)
        if (key[i] == key[i - 1]) {
            int32_t a = (int32_t)idx[i], b = (int32_t)idx[i - 1];
            int same = 1;
            for (int k = 0; k < 3; k++)
                same &= floor(m->P[3 * (size_t)a + k] / tol + 0.5) == floor(m->P[3 * (size_t)b + k] / tol + 0.5);
            if (same) par[vp_uf_find(par, a)] = vp_uf_find(par, b);
        }
    free(key), free(idx);
    for (int32_t f = 0; !s && f < m->nt; f++) {
        int32_t *t = m->t + 3 * (size_t)f;
        double *p[3] = {m->P + 3 * (size_t)t[0], m->P + 3 * (size_t)t[1], m->P + 3 * (size_t)t[2]};
        double e[3], n[3];
        vp_v3_normal(p[0], p[1], p[2], n);
        for (int k = 0; k < 3; k++) {
            double d2 = 0;
            for (int a = 0; a < 3; a++) d2 += (p[(k + 1) % 3][a] - p[k][a]) * (p[(k + 1) % 3][a] - p[k][a]);
            e[k] = d2;
        }
        double emax = fmax(e[0], fmax(e[1], e[2]));
        if (sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) > 1e-12 * emax) continue;
        int k = e[0] <= e[1] && e[0] <= e[2] ? 0 : e[1] <= e[2] ? 1 : 2;
        int32_t a = vp_uf_find(par, t[k]), b = vp_uf_find(par, t[(k + 1) % 3]);
        if (a != b) par[a] = b;
    }
    for (int32_t v = 0; v < m->np; v++) {
        int32_t r = vp_uf_find(par, v);
        if (r != v) (*merged)++;
    }
    for (size_t i = 0; i < 3 * (size_t)m->nt; i++) m->t[i] = vp_uf_find(par, m->t[i]);
    free(par);
    return s;
}

static vp_status drop_bad_faces(vp_mesh *m, int64_t *degenerate, int64_t *duplicate)
{
    uint8_t *keep = malloc((size_t)(m->nt ? m->nt : 1));
    uint64_t *key = malloc(sizeof(uint64_t) * (size_t)(m->nt ? m->nt : 1));
    int64_t *val = malloc(sizeof(int64_t) * (size_t)(m->nt ? m->nt : 1));
    if (!keep || !key || !val) {
        free(keep), free(key), free(val);
        return vp_error_set(VP_ERR_MEM, "heal: out of memory");
    }
    for (int32_t f = 0; f < m->nt; f++) {
        int32_t *t = m->t + 3 * (size_t)f;
        keep[f] = !(t[0] == t[1] || t[1] == t[2] || t[0] == t[2]);
        if (!keep[f]) (*degenerate)++;
        int32_t s3[3] = {t[0], t[1], t[2]};
        for (int i = 0; i < 2; i++)
            for (int j = 0; j < 2 - i; j++)
                if (s3[j] > s3[j + 1]) {
                    int32_t x = s3[j];
                    s3[j] = s3[j + 1], s3[j + 1] = x;
                }
        key[f] = ((uint64_t)(uint32_t)s3[0] << 32) | (uint32_t)s3[1];
        val[f] = ((int64_t)s3[2] << 32) | f;
    }
    vp_status s = vp_sort_keys(key, val, (size_t)m->nt);
    for (int32_t i = 0; !s && i < m->nt;) {
        int32_t j = i;
        while (j < m->nt && key[j] == key[i]) j++;
        for (int32_t a = i; a < j; a++)
            for (int32_t b = i; b < a; b++)
                if ((val[a] >> 32) == (val[b] >> 32) && keep[val[b] & 0xffffffff] && keep[val[a] & 0xffffffff]) {
                    int32_t fa = (int32_t)(val[a] & 0xffffffff), fb = (int32_t)(val[b] & 0xffffffff);
                    keep[fa > fb ? fa : fb] = 0;
                    (*duplicate)++;
                }
        i = j;
    }
    keep_faces(m, keep);
    free(keep), free(key), free(val);
    return s;
}

static vp_status drop_small_components(vp_mesh *m, double frac, int64_t *dropped)
{
    vp_topo T;
    vp_status s = vp_topo_build(m, &T);
    if (s) return s;
    int32_t *comp;
    int nc;
    s = vp_topo_components(m, &T, &comp, &nc);
    vp_topo_free(&T);
    if (s) return s;
    int64_t *size = calloc((size_t)nc + 1, sizeof(int64_t));
    uint8_t *keep = malloc((size_t)(m->nt ? m->nt : 1));
    if (!size || !keep) {
        free(size), free(keep), free(comp);
        return vp_error_set(VP_ERR_MEM, "heal: out of memory");
    }
    int64_t big = 0;
    for (int32_t f = 0; f < m->nt; f++) size[comp[f]]++;
    for (int c = 0; c < nc; c++) big = size[c] > big ? size[c] : big;
    for (int32_t f = 0; f < m->nt; f++) {
        keep[f] = size[comp[f]] >= 4 && size[comp[f]] >= frac * big;
        if (!keep[f]) (*dropped)++;
    }
    keep_faces(m, keep);
    free(size), free(keep), free(comp);
    return VP_OK;
}

static vp_status open_nonmanifold_edges(vp_mesh *m, int64_t *removed)
{
    vp_topo T;
    vp_status s = vp_topo_build(m, &T);
    if (s) return s;
    if (T.n_nonmanifold) {
        uint8_t *keep = malloc((size_t)m->nt);
        if (!keep) s = vp_error_set(VP_ERR_MEM, "heal: out of memory");
        for (int32_t f = 0; !s && f < m->nt; f++) {
            keep[f] = 1;
            for (int k = 0; k < 3; k++)
                if (T.adj[3 * (size_t)f + k] == -2) keep[f] = 0;
            if (!keep[f]) (*removed)++;
        }
        if (!s) keep_faces(m, keep);
        free(keep);
    }
    vp_topo_free(&T);
    return s;
}

static vp_status push_face(vp_mesh *m, int32_t *cap, int32_t a, int32_t b, int32_t c, uint16_t tissue)
{
    if (m->nt == *cap) {
        int32_t n = *cap * 2 + 64;
        int32_t *t = realloc(m->t, sizeof(int32_t) * 3 * (size_t)n);
        if (!t) return vp_error_set(VP_ERR_MEM, "heal: out of memory");
        m->t = t;
        if (m->tissue) {
            uint16_t *ti = realloc(m->tissue, sizeof(uint16_t) * (size_t)n);
            if (!ti) return vp_error_set(VP_ERR_MEM, "heal: out of memory");
            m->tissue = ti;
        }
        *cap = n;
    }
    int32_t *t = m->t + 3 * (size_t)m->nt;
    t[0] = a, t[1] = b, t[2] = c;
    if (m->tissue) m->tissue[m->nt] = tissue;
    m->nt++;
    return VP_OK;
}

static vp_status push_node(vp_mesh *m, int32_t *cap, const double *x)
{
    if (m->np == *cap) {
        int32_t n = *cap * 2 + 64;
        double *P = realloc(m->P, sizeof(double) * 3 * (size_t)n);
        if (!P) return vp_error_set(VP_ERR_MEM, "heal: out of memory");
        m->P = P, *cap = n;
    }
    memcpy(m->P + 3 * (size_t)m->np++, x, sizeof(double) * 3);
    return VP_OK;
}

/* Fills every boundary loop: one triangle for three edges, else a fan around the loop's centroid. */
static vp_status fill_holes(vp_mesh *m, int64_t *holes)
{
    vp_topo T;
    vp_status s = vp_topo_build(m, &T);
    if (s || !T.n_boundary) {
        vp_topo_free(&T);
        return s;
    }
    /* outgoing boundary half-edge per node (CSR) */
    int32_t nt0 = m->nt;
    int32_t *start = calloc((size_t)m->np + 1, sizeof(int32_t)), *he = malloc(sizeof(int32_t) * (size_t)T.n_boundary);
    uint8_t *used = calloc((size_t)T.n_boundary, 1);
    int32_t *loop = malloc(sizeof(int32_t) * (size_t)(T.n_boundary + 1));
    if (!start || !he || !used || !loop) s = vp_error_set(VP_ERR_MEM, "heal: out of memory");
    for (size_t h = 0; !s && h < 3 * (size_t)nt0; h++)
        if (T.adj[h] == -1) start[m->t[h] + 1]++;
    for (int32_t v = 0; !s && v < m->np; v++) start[v + 1] += start[v];
    int32_t *fillp = s ? NULL : malloc(sizeof(int32_t) * (size_t)(m->np ? m->np : 1));
    if (!s && !fillp) s = vp_error_set(VP_ERR_MEM, "heal: out of memory");
    if (!s) memcpy(fillp, start, sizeof(int32_t) * (size_t)m->np);
    for (size_t h = 0; !s && h < 3 * (size_t)nt0; h++)
        if (T.adj[h] == -1) he[fillp[m->t[h]]++] = (int32_t)h;
    free(fillp);
    int32_t capt = m->nt, capp = m->np;
    for (int64_t b = 0; !s && b < T.n_boundary; b++) {
        if (used[b]) continue;
        int n = 0, ok = 1;
        int64_t cur = b;
        int32_t first = m->t[he[b]];
        for (;;) {
            used[cur] = 1;
            int32_t h = he[cur];
            loop[n++] = m->t[h];
            int32_t nxt = m->t[3 * (h / 3) + (h % 3 + 1) % 3];
            if (nxt == first) break;
            int64_t found = -1;
            for (int32_t q = start[nxt]; q < start[nxt + 1]; q++)
                if (!used[q]) {
                    found = q;
                    break;
                }
            if (found < 0 || n > T.n_boundary) {
                ok = 0;
                break;
            }
            cur = found;
        }
        if (!ok || n < 3) continue;
        uint16_t tissue = m->tissue ? m->tissue[he[b] / 3] : 0;
        (*holes)++;
        if (n == 3) {
            s = push_face(m, &capt, loop[0], loop[2], loop[1], tissue);
            continue;
        }
        double c[3] = {0, 0, 0};
        for (int q = 0; q < n; q++)
            for (int a = 0; a < 3; a++) c[a] += m->P[3 * (size_t)loop[q] + a] / n;
        s = push_node(m, &capp, c);
        int32_t ci = m->np - 1;
        for (int q = 0; q < n && !s; q++) s = push_face(m, &capt, loop[(q + 1) % n], loop[q], ci, tissue);
    }
    free(start), free(he), free(used), free(loop);
    vp_topo_free(&T);
    return s;
}

static vp_status split_nonmanifold_nodes(vp_mesh *m, int64_t *split)
{
    int32_t *start, *list;
    vp_status s = vp_node_faces(m, &start, &list);
    if (s) return s;
    int32_t maxdeg = 1;
    for (int32_t v = 0; v < m->np; v++) maxdeg = start[v + 1] - start[v] > maxdeg ? start[v + 1] - start[v] : maxdeg;
    int32_t *par = malloc(sizeof(int32_t) * (size_t)maxdeg), *newid = malloc(sizeof(int32_t) * (size_t)maxdeg);
    if (!par || !newid) s = vp_error_set(VP_ERR_MEM, "heal: out of memory");
    int32_t capp = m->np, np0 = m->np;
    for (int32_t v = 0; !s && v < np0; v++) {
        int nf = start[v + 1] - start[v];
        const int32_t *fl = list + start[v];
        if (nf < 2 || vp_node_fans(m, v, fl, nf, par) < 2) continue;
        vp_node_fans(m, v, fl, nf, par); /* par now holds the fans' union-find */
        int32_t root0 = -1;
        for (int i = 0; i < nf; i++) newid[i] = -1;
        for (int i = 0; i < nf && !s; i++) {
            int32_t r = vp_uf_find(par, (int32_t)i);
            if (root0 < 0) root0 = r;
            if (r == root0) continue;
            if (newid[r] < 0) {
                double x[3];
                memcpy(x, m->P + 3 * (size_t)v, sizeof x);
                s = push_node(m, &capp, x);
                newid[r] = m->np - 1;
                (*split)++;
            }
            int32_t *t = m->t + 3 * (size_t)fl[i];
            for (int k = 0; k < 3; k++)
                if (t[k] == v) t[k] = newid[r];
        }
    }
    free(par), free(newid), free(start), free(list);
    return s;
}

static void flip(vp_mesh *m, int32_t f)
{
    int32_t *t = m->t + 3 * (size_t)f, x = t[1];
    t[1] = t[2], t[2] = x;
}

/* 1 when face t runs a -> b, 0 when it runs b -> a. */
static int runs(const int32_t *t, int32_t a, int32_t b)
{
    for (int j = 0; j < 3; j++)
        if (t[j] == a && t[(j + 1) % 3] == b) return 1;
    return 0;
}

/* Consistent orientation per component by a breadth-first walk, then outward by ray parity. */
static vp_status orient(vp_mesh *m, int64_t *flipped)
{
    vp_topo T;
    vp_status s = vp_topo_build(m, &T);
    if (s) return s;
    int32_t *comp = malloc(sizeof(int32_t) * (size_t)(m->nt ? m->nt : 1));
    int32_t *queue = malloc(sizeof(int32_t) * (size_t)(m->nt ? m->nt : 1));
    if (!comp || !queue) {
        free(comp), free(queue), vp_topo_free(&T);
        return vp_error_set(VP_ERR_MEM, "heal: out of memory");
    }
    for (int32_t f = 0; f < m->nt; f++) comp[f] = -1;
    int nc = 0;
    for (int32_t f0 = 0; f0 < m->nt; f0++) {
        if (comp[f0] >= 0) continue;
        int32_t qh = 0, qt = 0;
        queue[qt++] = f0, comp[f0] = nc;
        double best_area = -1;
        int32_t best = f0;
        while (qh < qt) {
            int32_t f = queue[qh++];
            const int32_t *t = m->t + 3 * (size_t)f;
            double *a = m->P + 3 * (size_t)t[0], *b = m->P + 3 * (size_t)t[1], *c = m->P + 3 * (size_t)t[2];
            double n[3];
            vp_v3_normal(a, b, c, n);
            double ar = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
            if (ar > best_area) best_area = ar, best = f;
            for (int k = 0; k < 3; k++) {
                int32_t g = T.adj[3 * (size_t)f + k];
                if (g < 0 || comp[g] >= 0) continue;
                /* the shared edge (faces may have been flipped since T was built, so find it by
                 * its nodes); g must run it the other way round from f */
                const int32_t *tg = m->t + 3 * (size_t)g;
                int32_t sh[2], ns = 0;
                for (int i = 0; i < 3; i++)
                    for (int j = 0; j < 3; j++)
                        if (t[i] == tg[j] && ns < 2) sh[ns++] = t[i];
                if (ns < 2) continue;
                int same = runs(t, sh[0], sh[1]) == runs(tg, sh[0], sh[1]);
                if (same) flip(m, g), (*flipped)++;
                comp[g] = nc, queue[qt++] = g;
            }
        }
        /* outward: a point just outside the largest face must be outside the whole mesh */
        const int32_t *t = m->t + 3 * (size_t)best;
        double p[3], n[3];
        double *a = m->P + 3 * (size_t)t[0], *b = m->P + 3 * (size_t)t[1], *c = m->P + 3 * (size_t)t[2];
        vp_v3_normal(a, b, c, n);
        double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (len > 0) {
            double eps = 1e-3 * sqrt(0.5 * len);
            for (int k = 0; k < 3; k++) p[k] = (a[k] + b[k] + c[k]) / 3 + eps * n[k] / len;
            if (vp_mesh_point_inside(m, p))
                for (int32_t i = 0; i < qt; i++) flip(m, queue[i]), (*flipped)++;
        }
        nc++;
    }
    free(comp), free(queue);
    vp_topo_free(&T);
    return VP_OK;
}

/* Drops nodes no face uses. */
static vp_status compact_nodes(vp_mesh *m)
{
    int32_t *map = malloc(sizeof(int32_t) * (size_t)(m->np ? m->np : 1));
    if (!map) return vp_error_set(VP_ERR_MEM, "heal: out of memory");
    for (int32_t v = 0; v < m->np; v++) map[v] = -1;
    for (size_t i = 0; i < 3 * (size_t)m->nt; i++) map[m->t[i]] = 0;
    int32_t n = 0;
    for (int32_t v = 0; v < m->np; v++)
        if (map[v] == 0) {
            memmove(m->P + 3 * (size_t)n, m->P + 3 * (size_t)v, sizeof(double) * 3);
            map[v] = n++;
        }
    for (size_t i = 0; i < 3 * (size_t)m->nt; i++) m->t[i] = map[m->t[i]];
    m->np = n;
    free(map);
    return VP_OK;
}

vp_status vp_mesh_heal(vp_mesh *m, const vp_heal_opts *opts, vp_heal_report *rep)
{
    vp_heal_opts o = opts ? *opts : vp_heal_defaults();
    vp_heal_report r;
    memset(&r, 0, sizeof r);
    const int32_t nt_in = m->nt;
    vp_status s = merge_nodes(m, o.merge_tol_mm > 0 ? o.merge_tol_mm : 1e-9, &r.merged_nodes);
    if (!s) s = drop_bad_faces(m, &r.dropped_degenerate, &r.dropped_duplicate);
    if (!s) s = drop_small_components(m, o.min_component_frac, &r.dropped_components_faces);
    if (!s) s = open_nonmanifold_edges(m, &r.nonmanifold_faces_removed);
    int64_t pre_flips = 0; /* hole loops can only be walked on consistently oriented borders */
    if (!s && o.fill_holes) s = orient(m, &pre_flips);
    r.flipped_faces += pre_flips;
    if (!s && o.fill_holes) s = fill_holes(m, &r.holes_filled);
    if (!s) s = drop_bad_faces(m, &r.dropped_degenerate, &r.dropped_duplicate);
    if (!s) s = split_nonmanifold_nodes(m, &r.split_vertices);
    if (!s) s = compact_nodes(m);
    if (!s) s = orient(m, &r.flipped_faces);
    if (rep) *rep = r;
    /* an empty result is no healed mesh: say what took the triangles (a patch of a few triangles,
     * an open sheet smaller than a closed surface, goes whole as a small component) */
    if (!s && nt_in > 0 && m->nt == 0)
        s = vp_error_set(VP_ERR_ARG,
                         "healing removed all %d triangles, so the mesh has no closed part: %lld in pieces of fewer "
                         "than 4 triangles or under %g%% of the largest, %lld degenerate, %lld duplicate, %lld on "
                         "non-manifold edges",
                         (int)nt_in, (long long)r.dropped_components_faces, 100 * o.min_component_frac,
                         (long long)r.dropped_degenerate, (long long)r.dropped_duplicate,
                         (long long)r.nonmanifold_faces_removed);
    return s;
}
