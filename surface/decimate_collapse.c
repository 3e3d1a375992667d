/* The tests of one collapse of v into u and the collapse itself. Topology: the link condition of
 * the whole complex and of each tissue's own surface (Dey, Edelsbrunner, Guha & Nekhayev 1999), so
 * every tissue's surface stays a closed 2-manifold. Geometry: no flip, no quality below the floor,
 * no fold of a tissue's surface onto itself, no new crossing or near contact of the new star with
 * itself or (vp_dec_query_cross) with any other face. The collapse rewires v's faces to u and keeps
 * the face grid and the queue up to date. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "decimate_internal.h"

/* A face into a node's list (a list in the pass's pool moves to its own block when it grows: flist). */
static int fl_add(flist *l, int32_t f)
{
    if (l->n == l->cap || l->n == -l->cap) {
        int32_t cap = l->cap ? 2 * abs(l->cap) : 8;
        int32_t *n = l->cap < 0 ? malloc(sizeof(int32_t) * (size_t)cap) : realloc(l->f, sizeof(int32_t) * (size_t)cap);
        if (!n) return -1;
        if (l->cap < 0) memcpy(n, l->f, sizeof(int32_t) * (size_t)l->n);
        l->f = n, l->cap = cap;
    }
    l->f[l->n++] = f;
    return 0;
}

static void fl_remove(flist *l, int32_t f)
{
    for (int32_t i = 0; i < l->n; i++)
        if (l->f[i] == f) {
            l->f[i] = l->f[--l->n];
            return;
        }
}

/* The link condition of tissue T's own surface for the edge (u, v) whose faces are e[0..ne):
 * exactly two of them are T's, their opposite nodes are the only common neighbours of u and v in
 * T's surface and keep more than three of T's faces, and T's part there is more than a tetrahedron.
 * ru, rv: u's and v's rings over all their faces when T is on every one of them (then T's rings
 * are those, in the same order), else NULL. */
static int tissue_link_ok(const dctx *D, int32_t u, int32_t v, const int32_t *e, int ne, int T, const int32_t *ru_all,
                          int nu_all, const int32_t *rv_all, int nv_all)
{
    int32_t opp[2];
    int k = 0;
    for (int i = 0; i < ne; i++) {
        if (!has_tissue(D->side + 2 * (size_t)e[i], T)) continue;
        if (k == 2) return 0;
        const int32_t *t = tri(D, e[i]);
        for (int j = 0; j < 3; j++)
            if (t[j] != u && t[j] != v) opp[k] = t[j];
        k++;
    }
    if (k != 2 || opp[0] == opp[1]) return 0;
    int32_t ru_t[RING_MAX], rv_t[RING_MAX];
    const int32_t *ru = ru_all, *rv = rv_all;
    int nu = nu_all, nv = nv_all;
    if (!ru) ru = ru_t, nu = vp_dec_ring_tissue(D, u, T, ru_t, RING_MAX), rv = rv_t, nv = vp_dec_ring_tissue(D, v, T, rv_t, RING_MAX);
    if (nu >= RING_MAX || nv >= RING_MAX || nu + nv - 4 < 3) return 0;
    /* T's common neighbours: with the whole rings (T on every face, so on all ne = k = 2 faces of the
     * edge) they are those of the whole complex, which vp_dec_topology_ok found to be the two opposite
     * nodes */
    int common = 0;
    for (int i = 0; i < nu && !ru_all; i++)
        if (in_list(rv, nv, ru[i])) {
            if (ru[i] != opp[0] && ru[i] != opp[1]) return 0;
            common++;
        }
    if (!ru_all && common != 2) return 0;
    for (int o = 0; o < 2; o++) {
        /* all its faces when they have one side pair: T is on one of them, the edge's face there
         * (without loading each face's sides, cache misses in the hottest part of the test) */
        const flist *l = &D->vf[opp[o]];
        int32_t c = l->n;
        if (!D->uni[opp[o]]) {
            c = 0;
            for (int32_t i = 0; i < l->n; i++) c += has_tissue(D->side + 2 * (size_t)l->f[i], T);
        }
        if (c <= 3) return 0;
    }
    /* no component shrinks to a tetrahedron (u's new ring of three spanning one of T's faces): the
     * quadric places the last collapses of tiny, nearly flat components badly enough to turn them
     * inside out (random-label volumes did) */
    if (nu + nv - 4 == 3) {
        int32_t w[3], k3 = 0;
        for (int i = 0; i < nu; i++)
            if (ru[i] != v && k3 < 3) w[k3++] = ru[i];
        for (int i = 0; i < nv; i++)
            if (rv[i] != u && !in_list(ru, nu, rv[i]) && k3 < 3) w[k3++] = rv[i];
        const flist *l = &D->vf[w[0]];
        for (int32_t i = 0; k3 == 3 && i < l->n; i++) {
            const int32_t *t = tri(D, l->f[i]);
            if (has_tissue(D->side + 2 * (size_t)l->f[i], T) && has_node(t, w[1]) && has_node(t, w[2])) return 0;
        }
    }
    return 1;
}

/* The topological tests of collapsing v into u (faces e[0..ne) on the edge). */
int vp_dec_topology_ok(const dctx *D, int32_t u, int32_t v, const int32_t *e, int ne)
{
    int32_t ru[RING_MAX], rv[RING_MAX];
    int nu = vp_dec_ring_set(D, u, ru, RING_MAX), nv = vp_dec_ring_set(D, v, rv, RING_MAX);
    if (nu >= RING_MAX || nv >= RING_MAX) return 0;
    /* link condition of the whole complex: every common neighbour is opposite the edge ... */
    for (int i = 0; i < nu; i++) {
        if (!in_list(rv, nv, ru[i])) continue;
        int opp = 0;
        for (int j = 0; j < ne && !opp; j++) opp = has_node(tri(D, e[j]), ru[i]);
        if (!opp) return 0;
    }
    /* ... and no face of v becomes a face of u already there (two faces on the same nodes) */
    const flist *lu = &D->vf[u], *lv = &D->vf[v];
    for (int32_t i = 0; i < lv->n; i++) {
        const int32_t *t = tri(D, lv->f[i]);
        if (has_node(t, u)) continue;
        int32_t a = t[0] == v ? t[1] : t[0], b = t[2] == v ? t[1] : t[2];
        for (int32_t j = 0; j < lu->n; j++) {
            const int32_t *s = tri(D, lu->f[j]);
            if (has_node(s, a) && has_node(s, b)) return 0;
        }
    }
    /* each tissue met by both ends keeps its own surface a 2-manifold; a tissue on every face of u
     * and v (both ends inside one sheet, the usual case) has the rings computed above as its own */
    const uint16_t *pu = one_pair(D, u, v);
    if (pu) {
        /* one side pair on all their faces: its tissues are on all of them (without the loads of
         * their sides below) */
        for (int k = 0; k < 2; k++)
            if (pu[k] != 0 && (k == 0 || pu[1] != pu[0]) && !tissue_link_ok(D, u, v, e, ne, pu[k], ru, nu, rv, nv))
                return 0;
        return 1;
    }
    int tis[64], on_u[64], nts = 0;
    for (int32_t i = 0; i < lu->n; i++)
        for (int s = 0; s < 2; s++) {
            int T = D->side[2 * (size_t)lu->f[i] + s], at = -1;
            if (s == 1 && T == D->side[2 * (size_t)lu->f[i]]) continue; /* counted once per face */
            for (int j = 0; j < nts && at < 0; j++) at = tis[j] == T ? j : -1;
            if (at < 0 && nts < 64) at = nts, tis[nts] = T, on_u[nts++] = 0;
            if (at >= 0) on_u[at]++;
        }
    for (int j = 0; j < nts; j++) {
        if (tis[j] == 0) continue; /* the outside is not a surface of its own */
        int32_t on_v = 0;
        for (int32_t i = 0; i < lv->n; i++) on_v += has_tissue(D->side + 2 * (size_t)lv->f[i], tis[j]);
        if (!on_v) continue;
        int all = on_u[j] == lu->n && on_v == lv->n;
        if (!tissue_link_ok(D, u, v, e, ne, tis[j], all ? ru : NULL, nu, all ? rv : NULL, nv)) return 0;
    }
    return 1;
}

/* Does the new star (ns faces: ids f, nodes a with v as u, unit normals un) fold a tissue's surface
 * across an edge of a moved face at u? The neighbours there are the star's faces on the same link
 * node. (Across the link edge they are the faces outside the star on both its nodes, which the
 * grid query meets and tests: across_folds. A face of the star there would be a duplicate, which
 * vp_dec_topology_ok refused.) The dihedral test is symmetric, so a pair of the star is tested once. one:
 * the side pair of every face of the star when they all have the same, else NULL (each its own). */
static int star_folds(const dctx *D, int32_t u, const int32_t *f, const int32_t (*a)[3], const double (*un)[3],
                      const uint8_t *moved, int ns, const uint16_t *one)
{
    for (int i = 0; i < ns; i++) {
        const uint16_t *si = one ? one : D->side + 2 * (size_t)f[i];
        for (int j = i + 1; j < ns; j++) {
            if (!moved[i] && !moved[j]) continue;
            int link = 0; /* a node other than u in both */
            for (int p = 0; p < 3 && !link; p++)
                link = a[i][p] != u && (a[j][0] == a[i][p] || a[j][1] == a[i][p] || a[j][2] == a[i][p]);
            if (link && folds(si, un[i], one ? one : D->side + 2 * (size_t)f[j], un[j])) return 1;
        }
    }
    return 0;
}

/* Do faces i and j of a new star (nodes sa, v renamed u) cross or come near (vp_tris_near)? The
 * shared nodes by number, u at least, not by a search of the coordinates. */
static int star_pair_near(const double *const (*S)[3], const int32_t (*sa)[3], const double (*sn)[3], int i, int j)
{
    int shared = 0, ia = 0, ib = 0;
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++)
            if (sa[i][a] == sa[j][b]) shared++, ia = a, ib = b;
    return vp_tris_near_shared(S[i], S[j], sn[i], sn[j], shared, ia, ib, VP_CLEAR_GAP_MM, VP_CLEAR_SIN);
}

/* All the tests a collapse of v into u at x must pass, past the targets (e[0..ne): the faces on
 * the edge). The flip and quality tests come before the topological ones: they refuse far more
 * candidates in the quadric passes than the topological ones, and cost less. */
int vp_dec_collapse_ok(const dctx *D, int32_t u, int32_t v, const double *x, const int32_t *e, int ne)
{
    /* faces that stay: no flip, quality kept, no new crossing (u's own faces do not move when x is u) */
    const double *pu = pos(D, u);
    int u_moves = x[0] != pu[0] || x[1] != pu[1] || x[2] != pu[2];
    if (u_moves && D->lim && !(x[2] > D->lim->z0 && x[2] < D->lim->z1)) return 0;
    /* the new star, each face's normal and its length computed once for all the tests below */
    enum { STAR_MAX = 96 };
    const double *S[STAR_MAX][3];
    double sn[STAR_MAX][3], sl[STAR_MAX], un[STAR_MAX][3]; /* normals, their lengths, unit normals */
    int32_t sf[STAR_MAX], sa[STAR_MAX][3];                  /* ids and nodes (v as u) */
    uint8_t moved[STAR_MAX];
    int ns = 0;
    double qworst = -1; /* worst quality of the faces of u and v now, computed when needed */
    for (int w = 0; w < 2; w++) {
        const flist *l = &D->vf[w ? v : u];
        for (int32_t i = 0; i < l->n; i++) {
            const int32_t *t = tri(D, l->f[i]);
            int hu = has_node(t, u), hv = has_node(t, v);
            if (hu && hv) continue; /* removed */
            if (ns == STAR_MAX) return 0;
            const double *V[3], **W = S[ns];
            for (int j = 0; j < 3; j++) {
                V[j] = pos(D, t[j]);
                W[j] = (t[j] == u || t[j] == v) ? x : V[j];
                sa[ns][j] = t[j] == v ? u : t[j];
            }
            double *n1 = sn[ns];
            vp_v3_normal(W[0], W[1], W[2], n1);
            double l1 = sl[ns] = sqrt(n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2]);
            sf[ns] = l->f[i];
            moved[ns++] = hv || u_moves;
            if (hu && !u_moves) continue; /* unchanged */
            /* a face that changes: no flip, quality kept */
            double n0[3];
            vp_v3_normal(V[0], V[1], V[2], n0);
            double l0 = sqrt(n0[0] * n0[0] + n0[1] * n0[1] + n0[2] * n0[2]);
            if (!(l1 > 0) || n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2] < 0.3 * l0 * l1) return 0;
            double qn = vp_tri_quality_inl(W[0], W[1], W[2]);
            if (qn < VP_DECIMATE_QFLOOR) { /* below the floor only when the star is already worse */
                if (qworst < 0) qworst = mn(vp_dec_fan_quality(D, u), vp_dec_fan_quality(D, v));
                if (qn < qworst) return 0;
            }
        }
    }
    query q; /* its cells load while the other tests run */
    vp_dec_query_begin(D, &q, (const double *const(*)[3])S, sf, (const int32_t(*)[3])sa, (const double(*)[3])sn, sl, moved, ns);
    if (!vp_dec_topology_ok(D, u, v, e, ne)) return 0;
    vp_dec_query_lists(D, &q);
    /* no new crossing or near contact: within the new star (its faces all meet at x, which the face
     * grid test skips, so one sheet of a junction pushed through another there is caught only
     * here), then with the faces around it */
    for (int i = 0; i < ns; i++) /* (a zero normal is left as it is) */
        for (int k = 0; k < 3; k++) un[i][k] = sl[i] > 0 ? sn[i][k] / sl[i] : sn[i][k];
    if (star_folds(D, u, sf, (const int32_t(*)[3])sa, (const double(*)[3])un, moved, ns, one_pair(D, u, v))) return 0;
    for (int i = 0; i < ns; i++)
        for (int j = i + 1; j < ns; j++)
            if ((moved[i] || moved[j]) &&
                star_pair_near((const double *const(*)[3])S, (const int32_t(*)[3])sa, (const double(*)[3])sn, i, j))
                return 0;
    return !vp_dec_query_cross(D, &q, (const double *const(*)[3])S, u, v);
}

static void count_remove(dctx *D, int32_t f)
{
    for (int s = 0; s < 2; s++) {
        int T = D->side[2 * (size_t)f + s];
        if (T > D->max_id) continue;
        D->count[T]--;
        if (D->target[T] > 0 && D->count[T] == D->target[T]) D->open--;
    }
}

/* The faces of v go to u, the faces on the edge die. */
int vp_dec_rewire(dctx *D, int32_t u, int32_t v)
{
    flist *lu = &D->vf[u], *lv = &D->vf[v];
    /* u keeps its faces but the edge's, and takes v's: one side pair if u's and v's were the same */
    D->uni[u] = one_pair(D, u, v) != NULL;
    for (int32_t i = 0; i < lv->n; i++) {
        int32_t f = lv->f[i];
        int32_t *t = D->m->t + 3 * (size_t)f;
        if (has_node(t, u)) { /* the faces on the edge die */
            D->dead_f[f] = 1;
            count_remove(D, f);
            for (int j = 0; j < 3; j++)
                if (t[j] != v) fl_remove(&D->vf[t[j]], f);
            continue;
        }
        for (int j = 0; j < 3; j++)
            if (t[j] == v) t[j] = u;
        if (fl_add(lu, f)) return -1;
    }
    lv->n = 0;
    D->dead_v[v] = 1;
    return 0;
}

int vp_dec_do_collapse(dctx *D, int32_t u, int32_t v, const double *x)
{
    flist *lu = &D->vf[u], *lv = &D->vf[v];
    D->stale_est += (size_t)(lu->n + lv->n); /* the entries of the edges at u and v (about one per face) */
    /* the cells of the faces of u and v before the move (each once: v's faces on the edge are u's) */
    size_t need = (size_t)(lu->n + lv->n), nm = 0;
    if (need > D->mv_cap) {
        moved_face *mv = realloc(D->mv, sizeof *mv * need);
        if (!mv) return -1;
        D->mv = mv, D->mv_cap = need;
    }
    float b[6];
    for (int w = 0; w < 2; w++) {
        const flist *l = w ? lv : lu;
        for (int32_t i = 0; i < l->n; i++) {
            if (w && has_node(tri(D, l->f[i]), u)) continue;
            moved_face *o = &D->mv[nm++];
            o->f = l->f[i];
            face_cells(D, o->f, b, o->c0, o->c1);
        }
    }
    if (vp_dec_rewire(D, u, v)) return -1;
    memcpy(pos(D, u), x, sizeof(double) * 3);
    for (int i = 0; i < 10; i++) D->Q[10 * (size_t)u + i] += D->Q[10 * (size_t)v + i];
    D->stamp[u]++, D->stamp[v]++;
    /* a face that stays in the same cells (most of them) gets its new box in place: one cell lookup
     * and no list shuffling instead of a removal and an append */
    for (size_t i = 0; i < nm; i++) {
        const moved_face *o = &D->mv[i];
        if (D->dead_f[o->f]) {
            vp_dec_grid_edit(D, o->f, o->c0, o->c1, NULL);
            continue;
        }
        int64_t c0[3], c1[3];
        face_cells(D, o->f, b, c0, c1);
        int same = 1;
        for (int a = 0; a < 3; a++) same &= c0[a] == o->c0[a] && c1[a] == o->c1[a];
        vp_dec_grid_edit(D, o->f, o->c0, o->c1, same ? b : NULL);
        if (!same && vp_dec_grid_put(D, o->f, b, c0, c1)) return -1;
    }
    /* only the edges at u changed cost (the others keep their quadrics and ends) */
    int32_t r[RING_MAX];
    int n = vp_dec_ring(D, u, r, RING_MAX);
    for (int i = 0; i < n; i++) /* the neighbours' quadrics, for plan: a cache miss each, now together */
        __builtin_prefetch(D->Q + 10 * (size_t)r[i]), __builtin_prefetch(D->Q + 10 * (size_t)r[i] + 8);
    for (int i = 0; i < n; i++)
        if (vp_dec_push_edge(D, u, r[i])) return -1;
    return 0;
}
