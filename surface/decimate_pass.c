/* One decimation pass over a mesh (the whole of it, or a slab: decimate_slab.c), in three steps so
 * that slabs can choose their cost bound from all their candidates between the first two: set-up
 * (node face lists, node kinds, quadrics, face grid, queue), run (the flat sweeps or the quadric
 * pass), and tear-down (compaction of the mesh, the kinds handed on). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "decimate_internal.h"
#include "vp_memory.h"

void vp_dec_count_tissues(const vp_mmesh *mm, int32_t from, int max_id, int64_t *count)
{
    memset(count, 0, sizeof(int64_t) * (size_t)(max_id + 1));
    for (int32_t f = from; f < mm->m.nt; f++)
        for (int s = 0; s < 2; s++)
            if (mm->side[2 * (size_t)f + s] <= max_id) count[mm->side[2 * (size_t)f + s]]++;
}

/* Drops dead nodes and faces, keeping the order of the rest (side and m.tissue follow). */
static vp_status compact(dctx *D)
{
    vp_mesh *m = D->m;
    int32_t *map = vp_malloc_huge(sizeof(int32_t) * ((size_t)m->np + 1));
    if (!map) return vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    int32_t nn = 0, nf = 0;
    for (int32_t v = 0; v < m->np; v++) {
        map[v] = -1;
        if (!D->dead_v[v] && D->vf[v].n > 0) {
            memmove(m->P + 3 * (size_t)nn, m->P + 3 * (size_t)v, sizeof(double) * 3);
            D->kind[nn] = D->kind[v];
            map[v] = nn++;
        }
    }
    for (int32_t f = 0; f < m->nt; f++) {
        if (D->dead_f[f]) continue;
        for (int k = 0; k < 3; k++) m->t[3 * (size_t)nf + k] = map[m->t[3 * (size_t)f + k]];
        D->side[2 * (size_t)nf] = D->side[2 * (size_t)f], D->side[2 * (size_t)nf + 1] = D->side[2 * (size_t)f + 1];
        if (m->tissue) m->tissue[nf] = m->tissue[f];
        nf++;
    }
    m->np = nn, m->nt = nf;
    free(map);
    return VP_OK;
}

/* A pass down to the targets tg[] from fresh quadrics, or, when flat, the flat sweeps alone
 * (vp_dec_pass_begin, vp_dec_pass_run, vp_dec_pass_end; vp_dec_pass). kind: the nodes' kinds
 * (vp_mmesh_node_kinds), taken over by vp_dec_pass_begin and handed back by vp_dec_pass_end for the
 * mesh as the pass leaves it (the kinds of the nodes that stay do not change, and computing them
 * again would be a large part of a flat slab's time), or NULL to compute them here. batch: the
 * batch size of the quadric pass (vp_decimate_opts). With nothing to do, vp_dec_pass_begin leaves
 * D->open at 0 and takes nothing. */
vp_status vp_dec_pass_begin(dctx *D, vp_mmesh *mm, const int32_t *tg, int max_id, int64_t *count, int flat,
                            const block_lim *lim, const vp_decimate_opts *o, uint8_t **kind)
{
    vp_mesh *m = &mm->m;
    memset(D, 0, sizeof *D);
    vp_cq_init(&D->H);
    D->m = m, D->side = mm->side, D->max_id = max_id, D->count = count, D->target = tg, D->lim = lim;
    D->np0 = m->np, D->flat = flat, D->batch = o->batch;
    D->err2 = o->max_error_mm * o->max_error_mm;
    vp_dec_count_tissues(mm, lim ? lim->n_halo : 0, max_id, count);
    for (int T = 0; T <= max_id; T++) D->open += tg[T] > 0 && count[T] > tg[T];
    if (!D->open) return VP_OK;
    D->vf = vp_calloc_huge((size_t)m->np, sizeof(flist));
    if (!flat) D->Q = vp_calloc_huge(10 * (size_t)m->np, sizeof(double));
    D->stamp = vp_calloc_huge((size_t)m->np, sizeof(uint32_t));
    D->dead_v = vp_calloc_huge((size_t)m->np, 1);
    D->uni = vp_malloc_huge((size_t)m->np + 1);
    int kinds_given = kind && *kind;
    D->kind = kinds_given ? *kind : vp_calloc_huge((size_t)m->np, 1);
    if (kind) *kind = NULL;
    D->dead_f = vp_calloc_huge((size_t)m->nt, 1);
    D->ccap = 1 << 12;
    while (!flat && D->ccap < (size_t)m->nt / 8) D->ccap <<= 1;
    D->cell = vp_dec_cells_new(D->ccap);
    vp_status s = VP_OK;
    if (!D->vf || (!flat && !D->Q) || !D->stamp || !D->dead_v || !D->uni || !D->kind || !D->dead_f || !D->cell)
        s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    double elen = 0;
    if (!s) {
        double lo[3] = {INFINITY, INFINITY, INFINITY};
        for (int32_t v = 0; v < m->np; v++)
            for (int a = 0; a < 3; a++) lo[a] = fmin(lo[a], m->P[3 * (size_t)v + a]);
        for (int32_t f = 0; f < m->nt; f++) {
            const int32_t *t = m->t + 3 * (size_t)f;
            for (int k = 0; k < 3; k++) {
                const double *a = m->P + 3 * (size_t)t[k], *b = m->P + 3 * (size_t)t[(k + 1) % 3];
                elen += sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
            }
        }
        elen /= 3.0 * m->nt;
        memcpy(D->lo, lo, sizeof lo);
        /* cells of 4 mean edge lengths, doubled each time the face count drops fourfold
         * (vp_dec_grid_keep): against 2, fewer cells and hash lookups per query for a few more box
         * tests, and the fastest of 2 to 8 in the 1 mm bench */
        D->h = 4 * elen, D->ih = 1 / D->h;
    }
    if (!s) { /* node lists in one pool, each with room for a few faces more than it has */
        enum { SLACK = 4 };
        for (size_t i = 0; i < 3 * (size_t)m->nt; i++) D->vf[m->t[i]].cap--;
        size_t total = 0;
        for (int32_t v = 0; v < m->np; v++) D->vf[v].cap -= SLACK, total += (size_t)-D->vf[v].cap;
        D->pool = vp_malloc_huge(sizeof(int32_t) * (total ? total : 1));
        if (!D->pool) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
        for (int32_t v = 0, off = 0; !s && v < m->np; off += -D->vf[v].cap, v++) D->vf[v].f = D->pool + off;
    }
    for (int32_t f = 0; !s && f < m->nt; f++) {
        const int32_t *t = m->t + 3 * (size_t)f;
        for (int k = 0; k < 3; k++) D->vf[t[k]].f[D->vf[t[k]].n++] = f;
    }
    if (!s) {
#pragma omp parallel for schedule(static) if (!lim)
        for (int32_t v = 0; v < m->np; v++) {
            const flist *l = &D->vf[v];
            int same = 1;
            for (int32_t i = 1; i < l->n && same; i++) {
                const uint16_t *a = D->side + 2 * (size_t)l->f[0], *b = D->side + 2 * (size_t)l->f[i];
                same = a[0] == b[0] && a[1] == b[1];
            }
            D->uni[v] = (uint8_t)same;
        }
    }
    if (!s && !kinds_given) s = vp_mmesh_node_kinds(mm, D->kind);
    for (int32_t v = 0; !s && lim && lim->lock && v < m->np; v++)
        if (lim->lock[v]) D->kind[v] = VP_MM_CORNER; /* corners neither move nor go (a slab's kinds of its locked nodes are dropped) */
    D->elen = elen;
    for (int32_t f = 0; !s && !flat && f < m->nt; f++)
        if (vp_dec_grid_add(D, f)) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory (face grid)");
    if (!s && !flat) {
        /* node quadrics: the planes of its faces, and for junction nodes the lines of their junction edges */
        for (int32_t f = 0; f < m->nt; f++) {
            const int32_t *t = m->t + 3 * (size_t)f;
            double q[10] = {0};
            vp_dec_face_plane_quadric(pos(D, t[0]), pos(D, t[1]), pos(D, t[2]), q);
            for (int k = 0; k < 3; k++)
                for (int i = 0; i < 10; i++) D->Q[10 * (size_t)t[k] + i] += q[i];
        }
        for (int32_t n = 0; n < m->np; n++) {
            if (D->kind[n] == VP_MM_REGULAR) continue;
            int32_t r[RING_MAX];
            int k = vp_dec_ring(D, n, r, RING_MAX);
            for (int i = 0; i < k; i++)
                if (n < r[i] && D->kind[r[i]] != VP_MM_REGULAR && vp_dec_is_junction(D, n, r[i])) {
                    double q[10] = {0};
                    vp_dec_edge_line_quadric(pos(D, n), pos(D, r[i]), q);
                    for (int j = 0; j < 10; j++) D->Q[10 * (size_t)n + j] += q[j], D->Q[10 * (size_t)r[i] + j] += q[j];
                }
        }
    }
    for (int32_t f = 0; !s && !flat && f < m->nt; f++) {
        const int32_t *t = m->t + 3 * (size_t)f;
        for (int k = 0; k < 3; k++)
            if (t[k] < t[(k + 1) % 3] && vp_dec_push_edge(D, t[k], t[(k + 1) % 3]))
                s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    }
    D->alive = m->nt, D->next_rebuild = m->nt / 4;
    return s;
}

vp_status vp_dec_pass_run(dctx *D) { return D->flat ? vp_dec_flat_run(D) : vp_dec_quadric_run(D); }

/* Compacts the mesh (when s is VP_OK), hands the kinds back and frees the pass's state. */
vp_status vp_dec_pass_end(dctx *D, vp_status s, uint8_t **kind)
{
    if (!D->open && !D->vf && !D->kind) return s; /* vp_dec_pass_begin had nothing to do */
    if (!s) s = compact(D);
    if (!s && kind) *kind = D->kind, D->kind = NULL;
    free(D->Q), free(D->stamp), free(D->dead_v), free(D->uni), free(D->flat_skip), free(D->kind), free(D->dead_f);
    vp_cq_free(&D->H);
    if (D->cell) {
        for (size_t i = 0; i < D->ccap; i++) free(D->cell[i].b);
        free(D->cell);
    }
    if (D->vf) {
        for (int32_t v = 0; v < D->np0; v++)
            if (D->vf[v].cap > 0) free(D->vf[v].f);
        free(D->vf);
    }
    free(D->pool), free(D->mv);
    memset(D, 0, sizeof *D);
    return s;
}

/* A whole-mesh pass, its three steps in a row. */
vp_status vp_dec_pass(vp_mmesh *mm, const int32_t *tg, int max_id, int64_t *count, int flat, const vp_decimate_opts *o,
                      uint8_t **kind)
{
    dctx D;
    vp_status s = vp_dec_pass_begin(&D, mm, tg, max_id, count, flat, NULL, o, kind);
    if (!s && D.open) s = vp_dec_pass_run(&D);
    return vp_dec_pass_end(&D, s, kind);
}
