/* Internal to surface/ (not installed): the decimator's queue of collapse candidates, popped in one
 * total order (vp_cand_before). It holds millions of lazily invalidated entries, of which a pass
 * pops a few per collapse, so it is two-level: a small 4-ary heap of the cheapest entries (every
 * entry of cost at most `bound`), which stays in the cache, and an unordered array of the others
 * (every entry of cost above it). Pushes past the bound are appends; when the heap runs empty the
 * next cheapest entries of the array move into it (vp_cq_ready). The pops come in the same order
 * as from one heap of everything, whatever the bound. */
#ifndef VP_SURFACE_CAND_QUEUE_H
#define VP_SURFACE_CAND_QUEUE_H

#include <stddef.h>
#include <stdint.h>

/* An entry: 32 bytes, no collapse point (recomputed at pop from the same quadrics and ends, which
 * the stamps su, sv guarantee unchanged). */
typedef struct {
    double cost;
    float len2; /* the edge's squared length when pushed: the first tie-break (vp_cand_before) */
    uint32_t pad;
    int32_t u, v;
    uint32_t su, sv;
} vp_cand;
_Static_assert(sizeof(vp_cand) == 32, "a heap entry fills a quarter of two cache lines");

/* A mix of the ends (splitmix64's finaliser) for the order of equal costs. */
static inline uint64_t vp_cand_mix(const vp_cand *c)
{
    uint64_t z = ((uint64_t)(uint32_t)c->u << 32 | (uint32_t)c->v) + 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

/* The order: by cost, then the shorter edge, then by a mix of the ends, then by the ends, so that
 * no two candidates for different edges tie and the pops come in one order whatever the queue's
 * shape (the decimator's parallel batches rely on it). Equal costs are common (staircase regions).
 * The 1 mm skull of surface_decimate, Hausdorff distance raw / after HC: 1.69 / 1.50 mm (1.78 /
 * 1.44 by cost alone and the heap's shape). Before vp_tris_cross's shared-node rule, ties taken in
 * node order (region by region) gave 2.58 / 1.59 mm, four mixes of the ends alone 1.63-1.94 /
 * 1.55-1.90, the shorter edge first 1.69 / 1.76. */
static inline int vp_cand_before(const vp_cand *a, const vp_cand *b)
{
    if (a->cost != b->cost) return a->cost < b->cost;
    if (a->len2 != b->len2) return a->len2 < b->len2;
    uint64_t ha = vp_cand_mix(a), hb = vp_cand_mix(b);
    return ha < hb || (ha == hb && (a->u < b->u || (a->u == b->u && a->v < b->v)));
}

/* Which entries to keep when the queue drops the dead ones (stale candidates). */
typedef int (*vp_cand_keep)(const void *ctx, const vp_cand *c);

typedef struct {
    vp_cand *a;    /* the heap, base + 3: the four children of an entry, a[4 i + 1 .. 4 i + 4], fill two cache lines */
    void *base;    /* 64-byte aligned */
    size_t n, cap;
    vp_cand *rest; /* the entries of cost above bound, unordered */
    size_t nrest, caprest;
    double bound;  /* -INFINITY until the first vp_cq_ready: pushes before it are appends */
    double *cost;  /* room for the rest's costs, to choose the next bound from */
    size_t capcost;
} vp_cand_queue;

void vp_cq_init(vp_cand_queue *q);
void vp_cq_free(vp_cand_queue *q);
/* Adds c; 0, or -1 when out of memory. */
int vp_cq_push(vp_cand_queue *q, const vp_cand *c);
/* Entries held (live or not). */
static inline size_t vp_cq_size(const vp_cand_queue *q) { return q->n + q->nrest; }
/* Makes q->a[0] the first entry in the order, moving the next cheapest entries into the heap when it
 * is empty (dropping on the way those keep refuses); 1 when there is one, 0 when the queue is empty,
 * -1 when out of memory. */
int vp_cq_ready(vp_cand_queue *q, vp_cand_keep keep, const void *ctx);
/* Takes out the first entry; only after vp_cq_ready returned 1. */
vp_cand vp_cq_pop(vp_cand_queue *q);
/* Drops every entry keep refuses. */
void vp_cq_filter(vp_cand_queue *q, vp_cand_keep keep, const void *ctx);

/* The k-th smallest of a[0..n) (a is reordered): Hoare's selection. */
double vp_select_kth(double *a, size_t n, size_t k);

#endif
