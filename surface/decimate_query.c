/* The crossing query of a collapse: does a face of the new star that moves cross, touch or come
 * near (vp_tris_near, mesh_clearance.c) a live face of the face grid, or fold a tissue's surface onto
 * itself across its link edge? The cells under the moved faces' boxes are scanned in stages (box
 * filters on the cells' float boxes, then the plane test, then the pair tests), each stage's loads
 * issued together before any is used. */
#include <math.h>
#include <string.h>

#include "decimate_internal.h"

/* W may cross, lie in or come within the clearance of the plane n.x = d (ln: |n|): not all of its
 * nodes strictly on one side, farther than the clearance. */
static int may_touch_plane(const double *n, double d, double ln, const double *const W[3])
{
    double e = 1e-12 * (fabs(d) + ln * (fabs(W[0][0]) + fabs(W[0][1]) + fabs(W[0][2]) + 1)) + VP_CLEAR_GAP_MM * ln;
    int p = 0, ng = 0;
    for (int k = 0; k < 3; k++) {
        double s = n[0] * W[k][0] + n[1] * W[k][1] + n[2] * W[k][2] - d;
        p += s > e, ng += s < -e;
    }
    return p < 3 && ng < 3; /* not all on one side: crossing, coplanar (an overlap) or near */
}

/* Does box wb meet moved face k's float box (fs)? */
static inline int boxes_meet(const float *wb, const float (*fs)[QUERY_MOVED_PAD], int k)
{
    return !(wb[0] > fs[3][k] || wb[1] > fs[4][k] || wb[2] > fs[5][k] || wb[3] < fs[0][k] || wb[4] < fs[1][k] ||
             wb[5] < fs[2][k]);
}

/* A face of the cells that a query tests: its id, its box, the first moved face whose box meets that
 * one (k0) and which of the first 64 moved faces' boxes meet it (bit k of meets). */
typedef struct {
    int32_t g;
    int k0;
    uint64_t meets;
    float wb[6];
} query_hit;

/* Which of the first 64 moved faces have boxes meeting wb (bit k), without a branch per face: a
 * query's cost was mostly its mispredicted branches (the search loop's exits and the filters'
 * outcomes), not its loads. Four faces at a time (GCC's vector extension), against the
 * float boxes: rounded outwards, they meet at least every face the double ones would, and the
 * faces that only they meet are tested in full like any other and pass. */
typedef float vp_v4f __attribute__((vector_size(16)));
typedef int32_t vp_v4i __attribute__((vector_size(16)));
static uint64_t boxes_meeting(const query *q, const float *wb)
{
    int k1 = q->nm < 64 ? q->nm : 64;
    uint64_t m = 0;
    const vp_v4i bit = {1, 2, 4, 8};
    for (int k = 0; k < k1; k += 4) {
        vp_v4f b[6];
        for (int a = 0; a < 6; a++) memcpy(&b[a], &q->fs[a][k], sizeof b[a]);
        vp_v4i r = (wb[0] <= b[3]) & (wb[1] <= b[4]) & (wb[2] <= b[5]) & (wb[3] >= b[0]) & (wb[4] >= b[1]) &
                   (wb[5] >= b[2]);
        r &= bit;
        m |= (uint64_t)(uint32_t)(r[0] | r[1] | r[2] | r[3]) << k;
    }
    return m; /* (the boxes past the last face meet nothing) */
}

/* The faces of cell l (at cell coordinates c) that a query tests, appended to hit (room for 64 more):
 * the cell's boxes are first tested against the query box qb (which passes at least every face the
 * double test would), 64 at a time, then against the moved faces' own boxes, before anything of the
 * face is read (the same box in every cell, so the same answer). Each face once per query, without a
 * per-face stamp (whose read was a cache miss per face): in the cell of the low corner of its box's
 * overlap with the first moved face's box it meets. That corner lies in both boxes, hence in a cell
 * of the face (face_cells) and in one the query visits, and it is the same point in every cell. The
 * faces' triangles are prefetched for the next step. Returns the new count; from is where to start in
 * the cell, *next where to go on (l->n when done). */
static int cell_hits(const dctx *D, const query *q, const clist *l, const int64_t c[3], int32_t from, int32_t *next,
                     query_hit *hit, int nh)
{
    const size_t cap = (size_t)l->cap;
    const float *x0 = l->b, *y0 = l->b + cap, *z0 = l->b + 2 * cap, *x1 = l->b + 3 * cap, *y1 = l->b + 4 * cap,
                *z1 = l->b + 5 * cap, *qb = q->qb;
    const int32_t *lf = cl_face(l);
    int32_t n = l->n - from < 64 ? l->n - from : 64;
    uint8_t in[64];
    for (int32_t i = 0; i < n; i++) {
        int32_t j = from + i;
        in[i] = (x0[j] <= qb[3]) & (y0[j] <= qb[4]) & (z0[j] <= qb[5]) & (x1[j] >= qb[0]) & (y1[j] >= qb[1]) &
                (z1[j] >= qb[2]);
    }
    int32_t sel[64], ns = 0; /* the entries that pass, gathered without a branch on each */
    for (int32_t i = 0; i < n; i++) sel[ns] = from + i, ns += in[i];
    for (int32_t i = 0; i < ns; i++) {
        int32_t j = sel[i];
        const float wb[6] = {x0[j], y0[j], z0[j], x1[j], y1[j], z1[j]};
        uint64_t m = boxes_meeting(q, wb);
        int k0 = 64; /* past the first 64 (a star of more moved faces): one by one */
        if (m) k0 = __builtin_ctzll(m);
        else
            while (k0 < q->nm && !boxes_meet(wb, (const float(*)[QUERY_MOVED_PAD])q->fs, k0)) k0++;
        if (k0 >= q->nm) continue;
        int at = 1; /* (a face in one cell only: in this one) */
        for (int a = 0; a < 3 && lf[j] < 0; a++)
            at &= cell_of(D, wb[a] > q->fs[a][k0] ? wb[a] : q->fs[a][k0], a) == c[a];
        query_hit *h = &hit[nh]; /* written, and kept when at */
        h->g = cl_entry_face(lf[j]), h->k0 = k0, h->meets = m; /* (the grid holds no dead face: vp_dec_grid_put) */
        memcpy(h->wb, wb, sizeof wb);
        __builtin_prefetch(tri(D, h->g));
        nh += at;
    }
    *next = from + n;
    return nh;
}

/* Does face g (normal nw, not unit), across the link edge of the query's moved face k, fold a
 * tissue's surface onto that face (folds)? Both normals are made unit as vp_dec_collapse_ok makes the
 * star's (a zero normal is left as it is). */
static int across_folds(const dctx *D, const query *q, int k, int32_t g, const double *nw)
{
    double un[3], ng[3], l = sqrt(nw[0] * nw[0] + nw[1] * nw[1] + nw[2] * nw[2]);
    for (int a = 0; a < 3; a++) {
        un[a] = q->pl[k] > 0 ? q->pn[k][a] / q->pl[k] : q->pn[k][a];
        ng[a] = l > 0 ? nw[a] / l : nw[a];
    }
    return folds(D->side + 2 * (size_t)q->ff[k], un, D->side + 2 * (size_t)g, ng);
}

/* Do faces hit[0..nh) cross or come near one of the query's moved faces S (vp_tris_near)? Those
 * on u or v are left out (the star's own), and the nodes of the others are prefetched before any
 * is tested (a loop that tested each face as it came loaded them one after the other). */
static int hits_cross(const dctx *D, const query *q, const double *const (*S)[3], query_hit *hit, int nh, int32_t u,
                      int32_t v)
{
    int nk = 0;
    for (int i = 0; i < nh; i++) { /* (kept without a branch on the outcome) */
        const int32_t *tg = tri(D, hit[i].g);
        for (int k = 0; k < 3; k++) __builtin_prefetch(pos(D, tg[k]));
        hit[nk] = hit[i];
        nk += !((tg[0] == u) | (tg[1] == u) | (tg[2] == u) | (tg[0] == v) | (tg[1] == v) | (tg[2] == v));
    }
    for (int i = 0; i < nk; i++) {
        const query_hit *h = &hit[i];
        const int32_t *tg = tri(D, h->g);
        const double *W[3] = {pos(D, tg[0]), pos(D, tg[1]), pos(D, tg[2])};
        double nw[3];
        int have_nw = 0;
        uint64_t m = h->meets;
        for (int k = h->k0; k < q->nm; k++) {
            if (k < 64) { /* the moved faces whose boxes meet the face's, from the bits */
                if (!m) { /* none left among the first 64: on to the others, one by one */
                    k = 63;
                    continue;
                }
                k = __builtin_ctzll(m), m &= m - 1;
            } else if (k > h->k0 && !boxes_meet(h->wb, (const float(*)[QUERY_MOVED_PAD])q->fs, k))
                continue;
            /* a crossing, a coplanar overlap or a near contact needs W not wholly on one side of the
             * new face's plane, beyond the clearance; a node of both lies in that plane, so the plane
             * test passes then and is left out */
            const int32_t *a = q->fa[k];
            int s0 = has_node(tg, a[0]), s1 = has_node(tg, a[1]), s2 = has_node(tg, a[2]);
            if (!(s0 | s1 | s2) && !may_touch_plane(q->pn[k], q->pd[k], q->pl[k], W)) continue;
            if (!have_nw) vp_v3_normal(W[0], W[1], W[2], nw), have_nw = 1;
            /* the face across the moved face's link edge (its two nodes other than u; the face has no
             * u): the fold test, here where the face is loaded already */
            if (s0 + s1 + s2 == 2 && across_folds(D, q, k, h->g, nw)) return 1;
            /* the shared nodes by number, without the search by coordinates: a collapse point on
             * another node then counts as the contact it is (distance 0) rather than as a shared node */
            int ia = s0 ? 0 : s1 ? 1 : 2, ib = tg[0] == a[ia] ? 0 : tg[1] == a[ia] ? 1 : 2;
            if (vp_tris_near_shared(S[q->idx[k]], W, q->pn[k], nw, s0 + s1 + s2, ia, ib, VP_CLEAR_GAP_MM, VP_CLEAR_SIN))
                return 1;
        }
    }
    return 0;
}

/* Do the faces of cells keys[0..nk) (at cell coordinates cc; their lists cl, or NULL to look them
 * up) cross or come near a moved face of the query? The work goes in stages over all the cells at
 * once, so that the loads of each stage (the faces, then their nodes) are under way together. */
static int cells_cross(const dctx *D, const query *q, const uint64_t *keys, const int64_t (*cc)[3],
                       const clist *const *cl, int nk, const double *const (*S)[3], int32_t u, int32_t v)
{
    const clist *own[QUERY_CELLS];
    if (!cl) {
        for (int i = 0; i < nk; i++) own[i] = cell_get(D, keys[i], 0);
        cl = own;
    }
    query_hit hit[QUERY_HITS + 64];
    int nh = 0;
    for (int i = 0; i < nk; i++)
        for (int32_t from = 0; cl[i] && from < cl[i]->n;) {
            nh = cell_hits(D, q, cl[i], cc[i], from, &from, hit, nh);
            if (nh > QUERY_HITS) {
                if (hits_cross(D, q, S, hit, nh, u, v)) return 1;
                nh = 0;
            }
        }
    return hits_cross(D, q, S, hit, nh, u, v);
}

/* Calls f(D, q, x, y, z, arg) for the cells under each moved face's own box (a cell under several
 * comes once for each; cell_list_add keeps one): the joint box of a star covers about three times
 * as many, mostly empty or holding faces far from every moved face, and a face whose box meets a
 * moved face's box is in one of them. Stops when f returns non-zero, and returns that. */
typedef int (*cell_fn)(const dctx *D, query *q, int64_t x, int64_t y, int64_t z, void *arg);
static int query_cells(const dctx *D, query *q, cell_fn f, void *arg)
{
    for (int k = 0; k < q->nm; k++) {
        int64_t c0[3], c1[3];
        for (int a = 0; a < 3; a++) c0[a] = cell_of(D, q->fs[a][k], a), c1[a] = cell_of(D, q->fs[3 + a][k], a);
        for (int64_t z = c0[2]; z <= c1[2]; z++)
            for (int64_t y = c0[1]; y <= c1[1]; y++)
                for (int64_t x = c0[0]; x <= c1[0]; x++) {
                    int r = f(D, q, x, y, z, arg);
                    if (r) return r;
                }
    }
    return 0;
}

/* Cell (x, y, z) into q's list unless there; 1 when the list is full. */
static int cell_list_add(query *q, int64_t x, int64_t y, int64_t z)
{
    uint64_t key = cell_key(x, y, z);
    for (int i = 0; i < q->nk; i++)
        if (q->keys[i] == key) return 0;
    if (q->nk == QUERY_CELLS) return 1;
    q->keys[q->nk] = key, q->cc[q->nk][0] = x, q->cc[q->nk][1] = y, q->cc[q->nk][2] = z;
    q->nk++;
    return 0;
}

static int cell_collect(const dctx *D, query *q, int64_t x, int64_t y, int64_t z, void *arg)
{
    (void)D, (void)arg;
    return cell_list_add(q, x, y, z);
}

/* The query of the new star S[0..ns) (nodes sa, v as u; normals sn of lengths sl; moved marks the
 * faces that move) and its cells; prefetches their slots in the cell table. */
void vp_dec_query_begin(const dctx *D, query *q, const double *const (*S)[3], const int32_t *sf, const int32_t (*sa)[3],
                        const double (*sn)[3], const double *sl, const uint8_t *moved, int ns)
{
    double qd[6] = {INFINITY, INFINITY, INFINITY, -INFINITY, -INFINITY, -INFINITY};
    int nm = 0;
    for (int i = 0; i < ns && i < QUERY_MOVED; i++) {
        if (!moved[i]) continue;
        const double *const *V = S[i];
        for (int a = 0; a < 3; a++) { /* boxes grown by the clearance */
            double lo = mn(V[0][a], mn(V[1][a], V[2][a])) - VP_CLEAR_GAP_MM;
            double hi = mx(V[0][a], mx(V[1][a], V[2][a])) + VP_CLEAR_GAP_MM;
            qd[a] = mn(qd[a], lo), qd[3 + a] = mx(qd[3 + a], hi);
            q->fs[a][nm] = vp_float_down(lo), q->fs[3 + a][nm] = vp_float_up(hi);
        }
        memcpy(q->pn[nm], sn[i], sizeof q->pn[nm]);
        q->pd[nm] = q->pn[nm][0] * V[0][0] + q->pn[nm][1] * V[0][1] + q->pn[nm][2] * V[0][2];
        q->pl[nm] = sl[i];
        memcpy(q->fa[nm], sa[i], sizeof q->fa[nm]);
        q->ff[nm] = sf[i];
        q->idx[nm++] = i;
    }
    q->nm = nm, q->nk = 0;
    for (int k = nm; k < nm + 4 && k < QUERY_MOVED_PAD; k++) /* boxes that meet none */
        for (int a = 0; a < 3; a++) q->fs[a][k] = INFINITY, q->fs[3 + a][k] = -INFINITY;
    box_to_float(qd, q->qb);
    q->full = query_cells(D, q, cell_collect, NULL);
    for (int i = 0; i < q->nk && !q->full; i++) __builtin_prefetch(&D->cell[cell_slot_first(D->ccap, q->keys[i])]);
}

/* The lists of q's cells, their entries prefetched. */
void vp_dec_query_lists(const dctx *D, query *q)
{
    for (int i = 0; i < q->nk && !q->full; i++) {
        q->cl[i] = cell_get(D, q->keys[i], 0);
        if (q->cl[i] && q->cl[i]->n) __builtin_prefetch(q->cl[i]->b);
    }
}

/* For a query with more cells than its list holds: each full list tested and emptied, so a cell may
 * come again, which changes no answer. */
typedef struct {
    const double *const (*S)[3];
    int32_t u, v;
} batch_arg;

static int cell_batch(const dctx *D, query *q, int64_t x, int64_t y, int64_t z, void *arg)
{
    const batch_arg *b = arg;
    if (!cell_list_add(q, x, y, z)) return 0;
    if (cells_cross(D, q, q->keys, (const int64_t(*)[3])q->cc, NULL, q->nk, b->S, b->u, b->v)) return 1;
    q->nk = 0;
    return cell_list_add(q, x, y, z);
}

int vp_dec_query_cross(const dctx *D, query *q, const double *const (*S)[3], int32_t u, int32_t v)
{
    if (!q->nm) return 0;
    if (!q->full) return cells_cross(D, q, q->keys, (const int64_t(*)[3])q->cc, q->cl, q->nk, S, u, v);
    batch_arg b = {S, u, v};
    q->nk = 0;
    return query_cells(D, q, cell_batch, &b) ||
           cells_cross(D, q, q->keys, (const int64_t(*)[3])q->cc, NULL, q->nk, S, u, v);
}
