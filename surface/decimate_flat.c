/* The decimator's exact first stage: half-edge collapses inside flat regions and along straight
 * creases, which marching tetrahedra leave by the million (every flat voxel face cut into about 8
 * triangles, every voxel edge a straight crease). The faces keep tiling the same planar polygons,
 * so no crossing can appear and no quadric or face-grid test is needed. */
#include <math.h>
#include <stdlib.h>

#include "decimate_internal.h"
#include "vp_log.h"
#include "vp_memory.h"

static double plane_dist(const double *n, const double *o, const double *w)
{
    return fabs(n[0] * (w[0] - o[0]) + n[1] * (w[1] - o[1]) + n[2] * (w[2] - o[2]));
}

/* The flat sweep's candidates for removing v (its ring r[0..k), the np planes pl of its faces, the
 * plane grp[i] of its face i): the neighbours u into which the targets let v go and every face of v
 * re-attached to u stays positively oriented in its plane, the best worst quality first (stable:
 * the earlier of equals first), into cq, cu and ce (the two faces on the edge); returns their
 * number. With cut_on, a neighbour whose worst quality so far falls below the first one kept is
 * passed over unfinished (*cut set): it would rank below that one whatever it ends at, and the
 * rest of its quality calls are saved. qv: v's fan quality, or -1 until needed. */
static int flat_candidates(const dctx *D, int32_t v, const int32_t *r, int k, const double (*pl)[3], int np,
                           const uint8_t *grp, double tol, int cut_on, int *cut, double *qv, double *cq, int32_t *cu,
                           int32_t (*ce)[2])
{
    const flist *lv = &D->vf[v];
    const double *pv = pos(D, v);
    int nc = 0;
    for (int c = 0; c < k; c++) {
        int32_t u = r[c], e[EDGE_MAX];
        const double *pu = pos(D, u);
        if (np == 2 && (plane_dist(pl[0], pv, pu) > tol || plane_dist(pl[1], pv, pu) > tol)) continue;
        /* from v's faces, in the cache already (u's would be cache misses); the order of e does not
         * matter to the tests below */
        if (edge_faces(D, v, u, e, EDGE_MAX) != 2 || !targets_allow(D, e, 2, v)) continue;
        /* the orientations first: many neighbours fail them, and they cost less than the qualities */
        int ok = 1, over = 0;
        for (int32_t i = 0; i < lv->n && ok; i++) {
            const int32_t *t = tri(D, lv->f[i]);
            if (has_node(t, u)) continue;
            const double *W[3];
            for (int j = 0; j < 3; j++) W[j] = t[j] == v ? pu : pos(D, t[j]);
            double nf[3];
            vp_v3_normal(W[0], W[1], W[2], nf);
            const double *n = pl[grp[i]];
            ok = n[0] * nf[0] + n[1] * nf[1] + n[2] * nf[2] > 0;
        }
        if (!ok) continue;
        double qmin = 1;
        for (int32_t i = 0; i < lv->n && !over; i++) {
            const int32_t *t = tri(D, lv->f[i]);
            if (has_node(t, u)) continue;
            const double *W[3];
            for (int j = 0; j < 3; j++) W[j] = t[j] == v ? pu : pos(D, t[j]);
            qmin = mn(qmin, vp_tri_quality_inl(W[0], W[1], W[2])), over = cut_on && nc && qmin < cq[0];
        }
        if (over) {
            *cut = 1;
            continue;
        }
        /* the fans' qualities only matter below the floor (most of the quality calls otherwise) */
        if (qmin < VP_DECIMATE_QFLOOR) {
            if (*qv < 0) *qv = vp_dec_fan_quality(D, v);
            if (qmin < mn(*qv, vp_dec_fan_quality(D, u))) continue;
        }
        int at = nc++;
        for (; at > 0 && cq[at - 1] < qmin; at--) {
            cq[at] = cq[at - 1], cu[at] = cu[at - 1];
            ce[at][0] = ce[at - 1][0], ce[at][1] = ce[at - 1][1];
        }
        cq[at] = qmin, cu[at] = u, ce[at][0] = e[0], ce[at][1] = e[1];
    }
    return nc;
}

/* Do v's faces lie in one plane, or in two (v then on their crease)? pl: the planes' unit normals
 * (*np of them), grp[i]: the plane of v's face i. Reads v's faces and their nodes' positions only. */
static int flat_planes(const dctx *D, int32_t v, double tol, double (*pl)[3], uint8_t *grp, int *np)
{
    const flist *lv = &D->vf[v];
    const double *pv = pos(D, v);
    *np = 0;
    for (int32_t i = 0; i < lv->n; i++) {
        const int32_t *t = tri(D, lv->f[i]);
        double nf[3];
        vp_v3_normal(pos(D, t[0]), pos(D, t[1]), pos(D, t[2]), nf);
        double l = sqrt(nf[0] * nf[0] + nf[1] * nf[1] + nf[2] * nf[2]);
        if (!(l > 0)) return 0;
        int g = -1;
        for (int q = 0; q < *np && g < 0; q++) {
            int in = pl[q][0] * nf[0] + pl[q][1] * nf[1] + pl[q][2] * nf[2] > 0;
            for (int j = 0; j < 3 && in; j++) in = plane_dist(pl[q], pv, pos(D, t[j])) <= tol;
            if (in) g = q;
        }
        if (g < 0 && *np < 2) {
            g = (*np)++;
            for (int k = 0; k < 3; k++) pl[g][k] = nf[k] / l;
            for (int j = 0; j < 3; j++)
                if (plane_dist(pl[g], pv, pos(D, t[j])) > tol) return 0;
        }
        if (g < 0) return 0;
        grp[i] = (uint8_t)g;
    }
    return 1;
}

/* May node v go in a flat sweep at all (a regular node of 3 to 64 faces)? */
static int flat_node(const dctx *D, int32_t v)
{
    return !D->dead_v[v] && D->kind[v] == VP_MM_REGULAR && D->vf[v].n >= 3 && D->vf[v].n <= 64;
}

/* Half-edge collapses inside flat regions and along straight creases: a regular node whose faces lie
 * in one plane, or in two planes (then it is on their crease line), goes into the neighbour that
 * leaves the best worst quality, when that neighbour is in every one of those planes and every
 * re-attached face stays positively oriented in its plane. The new faces then tile the same planar
 * polygons as the old ones (a crease node lies on the straight segment between its two crease
 * neighbours), so they cannot cross anything the old ones did not (no face-grid test) and their
 * quadric error is zero (no heap). Marching tetrahedra cut every flat voxel face into ~8 triangles
 * and every voxel edge into straight creases, so this cheap sweep removes most faces before the
 * quadric passes. Returns the number of collapses.
 * A node's answer to the plane test (flat_node and flat_planes) holds until a collapse changes its
 * faces: node positions never change in this stage, so the nodes of the faces of the node that goes
 * are all a collapse can change that answer of (those faces are the ones that change, and the node
 * kept and the two opposite the edge are among their nodes). So a node that fails it is marked
 * (flat_skip) and passed over, in this sweep and the pass's later ones, until a collapse unmarks it.
 * On the whole mesh (one thread would do it all), the first sweep's marks are made by all threads
 * at once: most nodes there fail it (after the slabs, and in the decimation's first sweep, nearly
 * all). */
static int64_t flat_sweep(dctx *D, double tol)
{
    int64_t done = 0;
    const int32_t np0 = D->m->np;
    uint8_t *sk = D->flat_skip;
    if (!sk) { /* the pass's first sweep */
        /* (a slab's marks start clear: its thread tests the nodes as it goes) */
        sk = D->flat_skip = D->lim ? vp_calloc_huge((size_t)np0 + 1, 1) : vp_malloc_huge((size_t)np0 + 1);
        if (!sk) return -1;
        if (!D->lim) {
#pragma omp parallel for schedule(dynamic, 4096)
            for (int32_t v = 0; v < np0; v++) {
                double pl[2][3];
                uint8_t grp[64];
                int np;
                sk[v] = !(flat_node(D, v) && flat_planes(D, v, tol, pl, grp, &np));
            }
        }
    }
    for (int32_t v = 0; v < np0 && D->open > 0; v++) {
        if (sk[v]) continue;
        double pl[2][3];
        uint8_t grp[64];
        int np;
        if (!flat_node(D, v) || !flat_planes(D, v, tol, pl, grp, &np)) {
            sk[v] = 1;
            continue;
        }
        int32_t r[RING_MAX], best = -1;
        int k = vp_dec_ring(D, v, r, RING_MAX);
        if (k >= RING_MAX) continue;
        double qv = -1, cq[RING_MAX]; /* qv: v's fan quality, computed when needed */
        int32_t cu[RING_MAX], ce[RING_MAX][2];
        int cut = 0, nc = flat_candidates(D, v, r, k, (const double(*)[3])pl, np, grp, tol, 1, &cut, &qv, cq, cu, ce);
        /* the best quality whose collapse keeps the topology: the topological tests (the costly part)
         * then run once or twice per node instead of once per improving neighbour */
        if (nc && vp_dec_topology_ok(D, cu[0], v, ce[0], 2)) best = cu[0];
        else if (nc) {
            /* the neighbours passed over ranked below the first, but maybe above the next ones */
            if (cut) nc = flat_candidates(D, v, r, k, (const double(*)[3])pl, np, grp, tol, 0, &cut, &qv, cq, cu, ce);
            for (int c = 1; c < nc && best < 0; c++)
                if (vp_dec_topology_ok(D, cu[c], v, ce[c], 2)) best = cu[c];
        }
        if (best < 0) continue;
        /* the nodes whose faces change: those of v's faces (the two that go included), before */
        for (int32_t i = 0; i < D->vf[v].n; i++)
            for (int j = 0; j < 3; j++) sk[tri(D, D->vf[v].f[i])[j]] = 0;
        if (vp_dec_rewire(D, best, v)) return -1;
        done++;
    }
    return done;
}

vp_status vp_dec_flat_run(dctx *D)
{
    vp_status s = VP_OK;
    int64_t nf = D->m->nt, k;
    do {
        double t0 = vp_time_now();
        k = flat_sweep(D, 1e-9 * D->elen);
        if (k < 0) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
        vp_log_debug("decimate: flat sweep: %lld of %lld faces removed (%.2f s)", 2 * (long long)k, (long long)nf,
                     vp_time_now() - t0);
        nf -= 2 * k;
    } while (!s && k > 0 && 2 * k > nf / 100 && D->open > 0);
    return s;
}
