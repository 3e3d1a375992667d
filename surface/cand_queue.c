/* The decimator's two-level candidate queue (cand_queue.h). At 1 mm a quadric pass holds over a
 * million entries (32 MB, far past the cache); each pop of one heap of them all sifted through
 * about ten levels of cache misses. The heap here holds the cheapest eighth, refilled from the
 * rest when it runs empty. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cand_queue.h"

/* A refill moves the cheapest eighth of the rest, and at least this many, into the heap: fewer
 * refills (each reads the whole rest) against a larger heap. */
#define REFILL_MIN 32768
#define REFILL_DIV 8

void vp_cq_init(vp_cand_queue *q)
{
    memset(q, 0, sizeof *q);
    q->bound = -INFINITY;
}

void vp_cq_free(vp_cand_queue *q)
{
    free(q->base), free(q->rest), free(q->cost);
    vp_cq_init(q);
}

static int heap_reserve(vp_cand_queue *q, size_t need)
{
    if (need <= q->cap) return 0;
    size_t cap = q->cap ? q->cap : 4096;
    while (cap < need) cap *= 2;
    void *base = aligned_alloc(64, sizeof(vp_cand) * (cap + 4));
    if (!base) return -1;
    if (q->n) memcpy((vp_cand *)base + 3, q->a, sizeof(vp_cand) * q->n);
    free(q->base);
    q->base = base, q->a = (vp_cand *)base + 3, q->cap = cap;
    return 0;
}

/* Puts x at i, then down to where it belongs in the heap a[0..n). */
static void sift_down(vp_cand *a, size_t n, size_t i, vp_cand x)
{
    for (;;) {
        size_t c0 = 4 * i + 1, s = i;
        /* the grandchildren, one of whose groups the next step reads: below the few levels that
         * stay in cache each step was a cache miss */
        const size_t g0 = 16 * i + 5;
        if (g0 < n) {
            const char *g = (const char *)(a + g0);
            for (size_t b = 0; b < 16 * sizeof(vp_cand); b += 64) __builtin_prefetch(g + b);
            __builtin_prefetch(g + 16 * sizeof(vp_cand) - 1);
        }
        const vp_cand *best = &x;
        for (size_t c = c0; c < c0 + 4 && c < n; c++)
            if (vp_cand_before(&a[c], best)) s = c, best = &a[c];
        if (s == i) break;
        a[i] = a[s], i = s;
    }
    a[i] = x;
}

/* Floyd's bottom-up build; the last parent is (n - 2) / 4. */
static void heapify(vp_cand *a, size_t n)
{
    for (size_t r = n / 4 + 1; n && r-- > 0;) sift_down(a, n, r, a[r]);
}

int vp_cq_push(vp_cand_queue *q, const vp_cand *c)
{
    if (!(c->cost <= q->bound)) {
        if (q->nrest == q->caprest) {
            size_t cap = q->caprest ? 2 * q->caprest : 4096;
            vp_cand *r = realloc(q->rest, sizeof(vp_cand) * cap);
            if (!r) return -1;
            q->rest = r, q->caprest = cap;
        }
        q->rest[q->nrest++] = *c;
        return 0;
    }
    if (heap_reserve(q, q->n + 1)) return -1;
    size_t i = q->n++;
    while (i > 0) {
        size_t p = (i - 1) / 4;
        if (!vp_cand_before(c, &q->a[p])) break;
        q->a[i] = q->a[p], i = p;
    }
    q->a[i] = *c;
    return 0;
}

vp_cand vp_cq_pop(vp_cand_queue *q)
{
    vp_cand top = q->a[0], last = q->a[--q->n];
    if (q->n) sift_down(q->a, q->n, 0, last);
    return top;
}

double vp_select_kth(double *a, size_t n, size_t k)
{
    ptrdiff_t lo = 0, hi = (ptrdiff_t)n - 1, K = (ptrdiff_t)k;
    while (lo < hi) {
        double p = a[lo + (hi - lo) / 2];
        ptrdiff_t i = lo, j = hi;
        while (i <= j) {
            while (a[i] < p) i++;
            while (a[j] > p) j--;
            if (i <= j) {
                double t = a[i];
                a[i++] = a[j], a[j--] = t;
            }
        }
        if (K <= j) hi = j;
        else if (K >= i) lo = i;
        else break; /* between j and i: all equal to p */
    }
    return a[K];
}

static size_t keep_only(vp_cand *a, size_t n, vp_cand_keep keep, const void *ctx)
{
    size_t m = 0;
    for (size_t i = 0; i < n; i++)
        if (keep(ctx, &a[i])) a[m++] = a[i];
    return m;
}

int vp_cq_ready(vp_cand_queue *q, vp_cand_keep keep, const void *ctx)
{
    if (q->n) return 1;
    q->nrest = keep_only(q->rest, q->nrest, keep, ctx);
    size_t m = q->nrest;
    if (!m) return 0;
    size_t k = m / REFILL_DIV > REFILL_MIN ? m / REFILL_DIV : REFILL_MIN;
    /* the new bound: every entry up to it moves, equal costs included, so the rest stays above it */
    double b = INFINITY;
    if (m > k) {
        if (m > q->capcost) {
            double *c = realloc(q->cost, sizeof(double) * m);
            if (!c) return -1;
            q->cost = c, q->capcost = m;
        }
        for (size_t i = 0; i < m; i++) q->cost[i] = q->rest[i].cost;
        b = vp_select_kth(q->cost, m, k - 1);
    }
    size_t moved = 0;
    for (size_t i = 0; i < m; i++) moved += m <= k || q->rest[i].cost <= b;
    if (heap_reserve(q, moved)) return -1;
    size_t left = 0;
    for (size_t i = 0; i < m; i++) {
        if (m <= k || q->rest[i].cost <= b) q->a[q->n++] = q->rest[i];
        else q->rest[left++] = q->rest[i];
    }
    q->nrest = left, q->bound = b;
    heapify(q->a, q->n);
    return 1;
}

void vp_cq_filter(vp_cand_queue *q, vp_cand_keep keep, const void *ctx)
{
    q->n = keep_only(q->a, q->n, keep, ctx);
    heapify(q->a, q->n);
    q->nrest = keep_only(q->rest, q->nrest, keep, ctx);
}
