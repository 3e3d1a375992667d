/* The one decimator: quadric edge collapse (Garland & Heckbert, "Surface simplification using
 * quadric error metrics", SIGGRAPH 1997) of a multi-material surface (vp_mmesh, every interface
 * once), so shared interfaces coarsen for both tissues at once. Junction curves stay curves: their
 * nodes carry edge-line quadrics (as G&H's boundary constraints) and collapse only along the curve,
 * corners never move. Each tissue's own sub-surface keeps the link condition (Dey, Edelsbrunner,
 * Guha & Nekhayev 1999), so it stays a closed 2-manifold; no flips, no quality collapse, and no new
 * crossing or near contact between any two faces (vp_tris_near; face grid over every interface at
 * once). An exact first stage (vp_mmesh_flatten) removes the nodes of flat regions and straight
 * creases without any of the geometric tests, which marching tetrahedra leave by the million. The
 * flat stage and the first quadric pass of a large mesh run on z-slabs in parallel; the later passes
 * take their collapses under a cost bound there too. The parts: decimate_internal.h. */
#include <stdlib.h>

#include "decimate_internal.h"
#include "vp_log.h"
#include "vp_memory.h"

/* Passes to 2^k times the targets for k = 3, 2, 1, 0: each pass starts from fresh quadrics and
 * revives the collapses the previous one refused, which lowers the largest deviation (the skull of
 * test surface_decimate: one pass ends farthest from the original, three or five passes farther
 * than four; the figure moves with the collapse order by about 0.3 mm). */
#define DECIMATE_PASSES 4
/* The later passes start with cost-bounded slab steps from this many faces (so that the skull of
 * surface_decimate takes them too), bounded at PASS_TAU_F times the collapses the targets still ask
 * for: with 3 or 4 that skull ends farther from the original, and with 8 the bound reaches the
 * largest cost and the shares alone decide. */
#define BLOCK_MIN_TAU 10000
#define PASS_TAU_F 2

vp_decimate_opts vp_decimate_defaults(void)
{
    vp_decimate_opts o = {64, 300000, 0};
    return o;
}

static vp_status opts_get(const vp_decimate_opts *o, vp_decimate_opts *out)
{
    *out = o ? *o : vp_decimate_defaults();
    if (out->batch < 1 || out->batch > 1024)
        return vp_error_set(VP_ERR_ARG, "decimate: a batch of %d candidates (1 to 1024)", out->batch);
    if (!(out->max_error_mm >= 0)) return vp_error_set(VP_ERR_ARG, "decimate: a maximal error of %g mm", out->max_error_mm);
    if (out->slab_min < 0) return vp_error_set(VP_ERR_ARG, "decimate: a slab threshold of %d faces", out->slab_min);
    return VP_OK;
}

static double min_quality(const vp_mesh *m)
{
    double q = 1;
    for (int32_t f = 0; f < m->nt; f++) {
        const int32_t *t = m->t + 3 * (size_t)f;
        double x = vp_tri_quality(m->P + 3 * (size_t)t[0], m->P + 3 * (size_t)t[1], m->P + 3 * (size_t)t[2]);
        if (x < q) q = x;
    }
    return q;
}

vp_status vp_mmesh_flatten(vp_mmesh *mm, const vp_decimate_opts *opts, int64_t *removed)
{
    vp_decimate_opts o;
    vp_status s = opts_get(opts, &o);
    if (s) return s;
    int max_id = 0;
    for (size_t i = 0; i < 2 * (size_t)mm->m.nt; i++) max_id = mm->side[i] > max_id ? mm->side[i] : max_id;
    int32_t *tg = malloc(sizeof(int32_t) * ((size_t)max_id + 1));
    int64_t *count = malloc(sizeof(int64_t) * ((size_t)max_id + 1));
    if (!tg || !count) {
        free(tg), free(count);
        return vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    }
    for (int T = 0; T <= max_id; T++) tg[T] = 4; /* any tissue may lose faces: the shape does not change */
    int32_t nt0 = mm->m.nt;
    /* the kinds once, for the slabs and the whole mesh */
    uint8_t *kind = vp_malloc_huge((size_t)mm->m.np + 1);
    s = kind ? vp_mmesh_node_kinds(mm, kind) : vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    /* in slabs first, then the whole mesh for the faces across the slab bounds (and the few
     * collapses the slabs' last sweeps left) */
    double t0 = vp_time_now();
    if (!s && mm->m.nt > o.slab_min) s = vp_dec_blocks(mm, tg, max_id, 1, 1, 0, &o, &kind);
    double t1 = vp_time_now();
    if (!s) s = vp_dec_pass(mm, tg, max_id, count, 1, &o, &kind);
    vp_log_debug("decimate: flat stage: %.1f s in slabs, %.1f s whole", t1 - t0, vp_time_now() - t1);
    if (removed) *removed = nt0 - mm->m.nt;
    free(tg), free(count), free(kind);
    return s;
}

vp_status vp_mmesh_decimate(vp_mmesh *mm, const int32_t *target_nt, int max_id, const vp_decimate_opts *opts,
                            vp_decimate_report *rep)
{
    if (max_id < 0 || max_id > UINT16_MAX) return vp_error_set(VP_ERR_ARG, "decimate: tissue ids up to %d", max_id);
    vp_decimate_opts o;
    vp_status s = opts_get(opts, &o);
    if (s) return s;
    vp_decimate_report r = {min_quality(&mm->m), 0, mm->m.nt, mm->m.nt};
    int64_t *count = malloc(sizeof(int64_t) * (size_t)(max_id + 1));
    int64_t *count0 = malloc(sizeof(int64_t) * (size_t)(max_id + 1));
    int32_t *tg = malloc(sizeof(int32_t) * (size_t)(max_id + 1));
    if (!count || !count0 || !tg) {
        free(count), free(count0), free(tg);
        return vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    }
    vp_dec_count_tissues(mm, 0, max_id, count0);
    uint8_t *kind = vp_malloc_huge((size_t)mm->m.np + 1); /* the kinds once, for every pass */
    s = kind ? vp_mmesh_node_kinds(mm, kind) : vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    for (int k = DECIMATE_PASSES - 1; k >= 0 && !s; k--) {
        int work = 0, first = k == DECIMATE_PASSES - 1;
        vp_dec_count_tissues(mm, 0, max_id, count);
        for (int T = 0; T <= max_id; T++) {
            int32_t t = target_nt[T];
            tg[T] = t > 0 ? (t < 4 ? 4 : t) << k : 0;
            work |= tg[T] > 0 && count[T] > (k > 0 ? 2 * (int64_t)tg[T] : tg[T]);
        }
        double t0 = vp_time_now();
        if (work && first) s = vp_dec_pass(mm, tg, max_id, count, 1, &o, &kind);
        double t1 = vp_time_now();
        /* the first pass's slabs take each tissue to twice the pass's target, each to its share: the
         * shares do not follow the error (a curved slab gives up as many faces as a flat one), so the
         * last half is left to the error order (all of it in the slabs, or 1.25 or 1.5 times the
         * targets, left the HC skull of surface_decimate past its bound) */
        if (!s && work && first && mm->m.nt > o.slab_min) s = vp_dec_blocks(mm, tg, max_id, 0, 2, 0, &o, &kind);
        /* the later passes: the collapses under the cost bound in the slabs, the rest on the whole
         * mesh (the first pass's whole-mesh part stays whole: with a bounded slab step there too,
         * the raw skull of surface_decimate went past its bound) */
        if (!s && work && !first && mm->m.nt > BLOCK_MIN_TAU)
            s = vp_dec_blocks(mm, tg, max_id, 0, 1, PASS_TAU_F, &o, &kind);
        double t2 = vp_time_now();
        if (!s && work) s = vp_dec_pass(mm, tg, max_id, count, 0, &o, &kind);
        if (work)
            vp_log_debug("decimate: pass to %dx the targets: %.1f s flat, %.1f s in slabs, %.1f s whole, %d faces left",
                         1 << k, t1 - t0, t2 - t1, vp_time_now() - t2, mm->m.nt);
    }
    if (!s && vp_log_get_level() >= VP_LOG_DEBUG) {
        vp_dec_count_tissues(mm, 0, max_id, count);
        for (int T = 0; T <= max_id; T++)
            if (count0[T] > 0)
                vp_log_debug("decimate: tissue %d: %lld -> %lld faces (target %d)", T, (long long)count0[T],
                             (long long)count[T], target_nt[T]);
    }
    free(count), free(count0), free(tg), free(kind);
    r.nt_after = mm->m.nt;
    r.q_min_after = min_quality(&mm->m);
    if (!s && rep) *rep = r;
    return s;
}
