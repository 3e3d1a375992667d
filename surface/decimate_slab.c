/* The decimator's passes on z-slabs at once (OpenMP): the flat stage and the first quadric pass of
 * a large mesh, and the cost-bounded start of the later quadric passes. Each slab is decimated as a
 * mesh of its own, with the faces across its bounds as a read-only halo, and the slabs are put back
 * together afterwards; the whole-mesh pass after them works on the seams. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "decimate_internal.h"
#include "vp_memory.h"

/* The faces wholly strictly inside slab j are its own; a face across a slab bound (a straddler)
 * belongs to no slab and is halo in each slab it reaches, with its nodes locked. A slab's changes
 * then stay strictly inside it: a collapse removes a free node (no straddler on it), so the new
 * faces join nodes of its own faces, and a node that moves stays strictly inside. So no slab
 * changes a face another one sees, and the faces a slab's changes can meet are its own and its
 * halo, all in its face grid; its free nodes keep all their faces, so the topological tests see
 * what the whole mesh would. A node strictly inside a slab has all its faces there (own or halo).
 * The slabs are fixed in number, not in threads, so the result does not depend on the machine. Four
 * slabs: with eight, a ridge of the 1 mm skull lying along a slab bound took its Hausdorff distance
 * after HC past the 2 mm bound of test surface_decimate; four keep it below what no slabs give. */
#define BLOCKS 4

typedef struct {
    vp_mmesh mm;
    int32_t n_halo, n_lock; /* halo faces and locked nodes first */
    int32_t *node;          /* global node of each locked node */
    uint8_t *kind;          /* each node's kind, from the whole mesh's */
} block_mesh;

/* Bounds z[0..BLOCKS] of the slabs at the quantiles of the face centroids' z (z[0], z[BLOCKS]
 * infinite), at 0.37 of a histogram bin, off the round values where lattice nodes lie (a node on a
 * bound is only locked, never wrong). */
static void block_bounds(const vp_mesh *m, double *zb)
{
    enum { NBIN = 8192 };
    double lo = INFINITY, hi = -INFINITY;
    for (int32_t v = 0; v < m->np; v++) lo = mn(lo, m->P[3 * (size_t)v + 2]), hi = mx(hi, m->P[3 * (size_t)v + 2]);
    int64_t *hist = calloc(NBIN, sizeof(int64_t));
    double w = (hi - lo) / NBIN;
    zb[0] = -INFINITY, zb[BLOCKS] = INFINITY;
    for (int j = 1; j < BLOCKS; j++) zb[j] = lo + (hi - lo) * j / BLOCKS + 0.37 * w;
    if (!hist || !(w > 0)) {
        free(hist);
        return;
    }
    for (int32_t f = 0; f < m->nt; f++) {
        const int32_t *t = m->t + 3 * (size_t)f;
        double z = (m->P[3 * (size_t)t[0] + 2] + m->P[3 * (size_t)t[1] + 2] + m->P[3 * (size_t)t[2] + 2]) / 3;
        int b = (int)((z - lo) / w);
        hist[b < 0 ? 0 : b >= NBIN ? NBIN - 1 : b]++;
    }
    int64_t acc = 0;
    for (int b = 0, j = 1; b < NBIN && j < BLOCKS; b++) {
        acc += hist[b];
        while (j < BLOCKS && acc * BLOCKS >= (int64_t)j * m->nt) zb[j++] = lo + (b + 1.37) * w;
    }
    free(hist);
}

/* The slab that owns face t (all its nodes strictly inside it), or -1 for a straddler. */
static int owner(const int8_t *slab, const int32_t *t)
{
    return slab[t[0]] == slab[t[1]] && slab[t[1]] == slab[t[2]] ? slab[t[0]] : -1;
}

/* Slab j's mesh: halo faces, then its own faces, in mesh order; locked nodes (those of the halo),
 * then the others, in mesh order. fown: each face's owner (-1: a straddler); map: a node -> -1
 * array (left so). The faces other slabs own are passed over on their owner byte alone: each slab
 * walks the whole face list five times. */
static vp_status block_build(const vp_mmesh *mm, const uint8_t *kind, const int8_t *fown, const double *zb, int j,
                             int32_t *map, block_mesh *b)
{
    const vp_mesh *m = &mm->m;
    memset(b, 0, sizeof *b);
    vp_mmesh_init(&b->mm);
    int32_t nh = 0, no = 0, nl = 0, nn = 0;
    for (int pass = 0; pass < 2; pass++) {
        int32_t fh = 0, fo = nh, vl = 0, vo = nl;
        for (int32_t f = 0; f < m->nt; f++) {
            int o = fown[f], own = o == j, halo = 0;
            if (o >= 0 && !own) continue;
            const int32_t *t = m->t + 3 * (size_t)f;
            if (o < 0) {
                double z0 = mn(m->P[3 * (size_t)t[0] + 2], mn(m->P[3 * (size_t)t[1] + 2], m->P[3 * (size_t)t[2] + 2]));
                double z1 = mx(m->P[3 * (size_t)t[0] + 2], mx(m->P[3 * (size_t)t[1] + 2], m->P[3 * (size_t)t[2] + 2]));
                halo = z1 >= zb[j] && z0 <= zb[j + 1];
            }
            if (!own && !halo) continue;
            if (!pass) {
                nh += halo, no += own;
                if (halo)
                    for (int k = 0; k < 3; k++)
                        if (map[t[k]] != -2) map[t[k]] = -2, nl++; /* -2: a locked node, counted */
                continue;
            }
            int32_t g = halo ? fh++ : fo++;
            for (int k = 0; k < 3; k++) {
                if (map[t[k]] == -2) b->node[vl] = t[k], map[t[k]] = vl++;
                else if (map[t[k]] == -1) map[t[k]] = vo++;
                b->mm.m.t[3 * (size_t)g + k] = map[t[k]];
            }
            b->mm.side[2 * (size_t)g] = mm->side[2 * (size_t)f], b->mm.side[2 * (size_t)g + 1] = mm->side[2 * (size_t)f + 1];
            if (m->tissue) b->mm.m.tissue[g] = m->tissue[f];
        }
        if (!pass) {
            /* the free nodes: those of own faces not yet counted */
            for (int32_t f = 0; f < m->nt; f++) {
                if (fown[f] != j) continue;
                const int32_t *t = m->t + 3 * (size_t)f;
                for (int k = 0; k < 3; k++)
                    if (map[t[k]] == -1) map[t[k]] = -3, nn++;
            }
            for (int32_t f = 0; f < m->nt; f++) { /* back to -1 for the numbering pass (-2 kept) */
                if (fown[f] != j) continue;
                const int32_t *t = m->t + 3 * (size_t)f;
                for (int k = 0; k < 3; k++)
                    if (map[t[k]] == -3) map[t[k]] = -1;
            }
            vp_status s = vp_mesh_alloc(&b->mm.m, nl + nn, nh + no, m->tissue != NULL);
            b->mm.side = vp_malloc_huge(sizeof(uint16_t) * 2 * ((size_t)(nh + no) + 1));
            b->node = vp_malloc_huge(sizeof(int32_t) * ((size_t)nl + 1));
            b->kind = vp_malloc_huge((size_t)(nl + nn) + 1);
            if (s || !b->mm.side || !b->node || !b->kind) {
                vp_mmesh_free(&b->mm), free(b->node), free(b->kind), b->node = NULL, b->kind = NULL;
                for (int32_t f = 0; f < m->nt; f++)
                    for (int k = 0; k < 3; k++) map[m->t[3 * (size_t)f + k]] = -1;
                return vp_error_set(VP_ERR_MEM, "decimate: out of memory");
            }
            continue;
        }
        /* positions and kinds, then map back to -1 (the nodes of own faces and straddlers) */
        for (int32_t f = 0; f < m->nt; f++) {
            if (fown[f] >= 0 && fown[f] != j) continue;
            const int32_t *t = m->t + 3 * (size_t)f;
            for (int k = 0; k < 3; k++)
                if (map[t[k]] >= 0) {
                    memcpy(b->mm.m.P + 3 * (size_t)map[t[k]], m->P + 3 * (size_t)t[k], sizeof(double) * 3);
                    b->kind[map[t[k]]] = kind[t[k]];
                    map[t[k]] = -1;
                }
        }
    }
    b->n_halo = nh, b->n_lock = nl;
    return VP_OK;
}

/* The cost bound of a quadric pass on slabs: the k-th smallest first cost of the slabs' candidates,
 * k = f times the collapses the targets still ask for (each collapse removes two faces and each
 * face counts for the tissues on its two sides: the sum of the excesses over four). The slabs then
 * take the collapses the whole mesh's error order would take first, each in its own region, and
 * stop where a flat region would be taken further than a curved one (what shares of the targets
 * alone do); the whole-mesh pass after them goes on in the global error order. Costs grow as
 * quadrics add up and each collapse takes three edges, so the slabs do fewer collapses than k. */
static double pass_tau(const vp_mmesh *mm, const dctx *D, const int32_t *tg, int max_id, double f)
{
    int64_t *c = malloc(sizeof(int64_t) * ((size_t)max_id + 1));
    size_t n = 0;
    for (int j = 0; j < BLOCKS; j++) n += vp_cq_size(&D[j].H);
    double *a = malloc(sizeof(double) * (n ? n : 1));
    if (!c || !a || !n) {
        free(c), free(a);
        return 0; /* the whole-mesh pass then does it all */
    }
    vp_dec_count_tissues(mm, 0, max_id, c);
    double need = 0;
    for (int T = 0; T <= max_id; T++)
        if (tg[T] > 0 && c[T] > tg[T]) need += (double)(c[T] - tg[T]);
    size_t i = 0;
    for (int j = 0; j < BLOCKS; j++) {
        for (size_t h = 0; h < D[j].H.n; h++) a[i++] = D[j].H.a[h].cost;
        for (size_t h = 0; h < D[j].H.nrest; h++) a[i++] = D[j].H.rest[h].cost;
    }
    double k = f * need / 4;
    double tau = vp_select_kth(a, n, k < (double)(n - 1) ? (size_t)k : n - 1);
    free(c), free(a);
    return tau;
}

enum { SLAB_ERR = 256 }; /* room for a slab's error message */

/* A slab's pass after vp_dec_pass_begin (st: its status so far, err: room for its message). */
static void slab_run(dctx *D, block_mesh *b, vp_status *st, char *err)
{
    vp_status s = *st;
    if (!s && D->open) s = vp_dec_pass_run(D);
    s = vp_dec_pass_end(D, s, &b->kind);
    if (s && !*st) *st = s, snprintf(err, SLAB_ERR, "%s", vp_error_message());
}

/* One quadric pass (or the flat sweeps) on every slab, in parallel, then the slabs put back
 * together: the straddlers and their nodes as they were, each slab's own faces and free nodes as
 * it left them. Each slab takes its share of the targets (share times the target, in proportion to
 * its own faces) and, when tau_f > 0, stops at the cost bound of pass_tau(tau_f). kind: the nodes'
 * kinds, updated for the merged mesh. */
vp_status vp_dec_blocks(vp_mmesh *mm, const int32_t *tg, int max_id, int flat, double share, double tau_f,
                        const vp_decimate_opts *o, uint8_t **kind)
{
    vp_mesh *m = &mm->m;
    double zb[BLOCKS + 1];
    block_bounds(m, zb);
    int8_t *slab = vp_malloc_huge((size_t)m->np + 1), *fown = vp_malloc_huge((size_t)m->nt + 1);
    block_mesh *B = calloc(BLOCKS, sizeof *B);
    int64_t *total = calloc((size_t)max_id + 1, sizeof(int64_t));
    if (!slab || !fown || !B || !total) {
        free(slab), free(fown), free(B), free(total);
        return vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    }
#pragma omp parallel for schedule(static)
    for (int32_t v = 0; v < m->np; v++) {
        double z = m->P[3 * (size_t)v + 2];
        int j = 0;
        while (j < BLOCKS - 1 && z >= zb[j + 1]) j++;
        slab[v] = z > zb[j] && z < zb[j + 1] ? (int8_t)j : -1;
    }
#pragma omp parallel for schedule(static)
    for (int32_t f = 0; f < m->nt; f++) fown[f] = (int8_t)owner(slab, m->t + 3 * (size_t)f);
    /* the targets are shared out over the faces the slabs own (straddlers are left to the end) */
    for (int32_t f = 0; f < m->nt; f++) {
        if (fown[f] >= 0)
            for (int k = 0; k < 2; k++)
                if (mm->side[2 * (size_t)f + k] <= max_id) total[mm->side[2 * (size_t)f + k]]++;
    }
    vp_status st[BLOCKS] = {VP_OK};
    char err[BLOCKS][SLAB_ERR] = {{0}};
    dctx D[BLOCKS];
    block_lim lim[BLOCKS];
    int32_t *tgj[BLOCKS] = {NULL};
    int64_t *cnt[BLOCKS] = {NULL};
    uint8_t *lock[BLOCKS] = {NULL};
    memset(D, 0, sizeof D);
    /* the slabs go to the threads as they come free (next, next_run); idle counts the threads with
     * none left, whose wait at the barrier then runs the batch tests of the slabs still going */
    int next = 0, next_run = 0, idle = 0;
#pragma omp parallel
    {
        int32_t *map = vp_malloc_huge(sizeof(int32_t) * ((size_t)m->np + 1));
        if (map)
            for (int32_t v = 0; v < m->np; v++) map[v] = -1;
        for (int j; (j = __atomic_fetch_add(&next, 1, __ATOMIC_RELAXED)) < BLOCKS;) {
            tgj[j] = malloc(sizeof(int32_t) * ((size_t)max_id + 1));
            cnt[j] = malloc(sizeof(int64_t) * ((size_t)max_id + 1));
            vp_status s = map && tgj[j] && cnt[j] ? block_build(mm, *kind, fown, zb, j, map, &B[j])
                                                  : vp_error_set(VP_ERR_MEM, "decimate: out of memory");
            block_mesh *b = &B[j];
            if (!s && !(lock[j] = vp_calloc_huge((size_t)b->mm.m.np + 1, 1))) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
            if (!s) {
                memset(lock[j], 1, (size_t)b->n_lock);
                vp_dec_count_tissues(&b->mm, b->n_halo, max_id, cnt[j]);
                /* the slab's share of each target, rounded up (the whole-mesh pass takes the rest) */
                for (int T = 0; T <= max_id; T++)
                    tgj[j][T] = tg[T] <= 0 ? 0
                                : flat    ? tg[T]
                                          : (int32_t)mx(4, ceil(share * tg[T] * (double)cnt[j][T] / (double)(total[T] ? total[T] : 1)));
                lim[j] = (block_lim){b->n_halo, lock[j], zb[j], zb[j + 1], INFINITY, &idle};
                s = vp_dec_pass_begin(&D[j], &b->mm, tgj[j], max_id, cnt[j], flat, &lim[j], o, &b->kind);
            }
            if (s) st[j] = s, snprintf(err[j], sizeof err[j], "%s", vp_error_message());
            /* with no bound to choose from all the slabs, the slab runs at once: a thread that set up a
             * quick slab does not wait at the loop's end for the others to be set up (the setups'
             * times differ several times over) */
            if (!(tau_f > 0)) slab_run(&D[j], &B[j], &st[j], err[j]);
        }
        free(map);
        if (tau_f > 0) {
#pragma omp barrier
#pragma omp single
            {
                double tau = pass_tau(mm, D, tg, max_id, tau_f);
                for (int j = 0; j < BLOCKS; j++) lim[j].tau = tau;
            }
            for (int j; (j = __atomic_fetch_add(&next_run, 1, __ATOMIC_RELAXED)) < BLOCKS;) slab_run(&D[j], &B[j], &st[j], err[j]);
        }
        __atomic_add_fetch(&idle, 1, __ATOMIC_RELAXED);
    }
    for (int j = 0; j < BLOCKS; j++) free(tgj[j]), free(cnt[j]), free(lock[j]);
    vp_status s = VP_OK;
    for (int j = 0; j < BLOCKS && !s; j++)
        if (st[j]) s = vp_error_set(st[j], "%s", err[j]);
    /* merge: straddler nodes (in mesh order), then each slab's free nodes; straddlers, then own faces */
    int32_t *g2m = s ? NULL : vp_malloc_huge(sizeof(int32_t) * ((size_t)m->np + 1));
    if (!s && !g2m) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    if (!s) {
        for (int32_t v = 0; v < m->np; v++) g2m[v] = -1;
        int32_t np = 0, nt = 0;
        for (int32_t f = 0; f < m->nt; f++) {
            if (fown[f] >= 0) continue;
            const int32_t *t = m->t + 3 * (size_t)f;
            for (int k = 0; k < 3; k++)
                if (g2m[t[k]] < 0) g2m[t[k]] = np++;
            nt++;
        }
        int32_t n_strad_v = np, n_strad_f = nt;
        for (int j = 0; j < BLOCKS; j++) np += B[j].mm.m.np - B[j].n_lock, nt += B[j].mm.m.nt - B[j].n_halo;
        vp_mmesh out;
        vp_mmesh_init(&out);
        s = vp_mesh_alloc(&out.m, np, nt, m->tissue != NULL);
        memcpy(out.m.name, m->name, sizeof out.m.name);
        out.side = s ? NULL : vp_malloc_huge(sizeof(uint16_t) * 2 * ((size_t)nt + 1));
        uint8_t *ok = s ? NULL : vp_malloc_huge((size_t)np + 1);
        if (!s && (!out.side || !ok)) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
        if (!s) {
            int32_t fo = 0;
            for (int32_t f = 0; f < m->nt; f++) {
                if (fown[f] >= 0) continue;
                const int32_t *t = m->t + 3 * (size_t)f;
                for (int k = 0; k < 3; k++) {
                    out.m.t[3 * (size_t)fo + k] = g2m[t[k]];
                    memcpy(out.m.P + 3 * (size_t)g2m[t[k]], m->P + 3 * (size_t)t[k], sizeof(double) * 3);
                    ok[g2m[t[k]]] = (*kind)[t[k]];
                }
                out.side[2 * (size_t)fo] = mm->side[2 * (size_t)f], out.side[2 * (size_t)fo + 1] = mm->side[2 * (size_t)f + 1];
                if (m->tissue) out.m.tissue[fo] = m->tissue[f];
                fo++;
            }
            int32_t vo = n_strad_v;
            for (int j = 0; j < BLOCKS; j++) {
                const block_mesh *b = &B[j];
                int32_t off = vo - b->n_lock;
                memcpy(out.m.P + 3 * (size_t)vo, b->mm.m.P + 3 * (size_t)b->n_lock,
                       sizeof(double) * 3 * (size_t)(b->mm.m.np - b->n_lock));
                memcpy(ok + vo, b->kind + b->n_lock, (size_t)(b->mm.m.np - b->n_lock));
                for (int32_t f = b->n_halo; f < b->mm.m.nt; f++, fo++) {
                    for (int k = 0; k < 3; k++) {
                        int32_t l = b->mm.m.t[3 * (size_t)f + k];
                        out.m.t[3 * (size_t)fo + k] = l < b->n_lock ? g2m[b->node[l]] : off + l;
                    }
                    out.side[2 * (size_t)fo] = b->mm.side[2 * (size_t)f], out.side[2 * (size_t)fo + 1] = b->mm.side[2 * (size_t)f + 1];
                    if (m->tissue) out.m.tissue[fo] = b->mm.m.tissue[f];
                }
                vo += b->mm.m.np - b->n_lock;
            }
            (void)n_strad_f;
            vp_mmesh_free(mm);
            *mm = out;
            free(*kind), *kind = ok, ok = NULL;
        } else
            vp_mmesh_free(&out);
        free(ok);
    }
    for (int j = 0; j < BLOCKS; j++) vp_mmesh_free(&B[j].mm), free(B[j].node), free(B[j].kind);
    free(B), free(slab), free(fown), free(total), free(g2m);
    return s;
}
