/* The quadric pass: collapse candidates (an edge, its cost, its ends' stamps) in heap order
 * (cand_queue.h), taken one by one or, with the same collapses in the same order, in batches whose
 * tests run in parallel. A candidate whose end collapsed since its push is stale (the stamps tell). */
#include <math.h>
#include <stdlib.h>

#include "decimate_internal.h"

/* An edge the targets refuse now is refused for the rest of the pass (the counts only fall, and a
 * change of its faces pushes it again), so it does not go into the heap, where it would only be
 * popped and thrown away. */
int vp_dec_push_edge(dctx *D, int32_t u, int32_t v)
{
    vp_cand c;
    double x[3];
    int32_t k, g, e[EDGE_MAX];
    int ne = edge_faces(D, u, v, e, EDGE_MAX);
    if (ne < 2 || ne > EDGE_MAX || !targets_allow(D, e, ne, u)) return 0;
    if (!vp_dec_plan(D, u, v, &k, &g, x, &c.cost)) return 0;
    c.u = u, c.v = v, c.su = D->stamp[u], c.sv = D->stamp[v];
    const double *a = pos(D, u), *b = pos(D, v);
    c.len2 = (float)((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
    c.pad = 0;
    return vp_cq_push(&D->H, &c);
}

/* A node that dies in a quadric pass takes a new stamp (vp_dec_do_collapse), so the stamps alone tell a
 * stale candidate (without reading dead_v, two more cache misses per pop). */
static int stale(const dctx *D, const vp_cand *c) { return D->stamp[c->u] != c->su || D->stamp[c->v] != c->sv; }

static int live(const void *D, const vp_cand *c) { return !stale(D, c); }

/* Drops the stale entries once they are about half the queue. A pass pops nearly every entry in
 * the end, and most pops would be stale, each a sift through the heap; a purge reads each entry
 * once, in order. The pops' order does not change (cand_queue.h). */
static void queue_purge(dctx *D)
{
    if (D->stale_est <= vp_cq_size(&D->H) / 2) return;
    D->stale_est = 0;
    vp_cq_filter(&D->H, live, D);
}

/* The queue's first entry ready at D->H.a[0]: 1, or 0 when the queue is empty, or -1 when out of memory. */
static int queue_ready(dctx *D) { return vp_cq_ready(&D->H, live, D); }

/* Pops the queue's next candidate and prefetches the stamps and node lists of the one after it,
 * which the staleness test and the edge's faces read first: the pops of a pass jump about the mesh
 * (cost order), so these were cache misses, paid one after the other. */
static vp_cand queue_pop(dctx *D)
{
    vp_cand c = vp_cq_pop(&D->H);
    if (D->H.n) {
        const vp_cand *t = &D->H.a[0];
        __builtin_prefetch(&D->stamp[t->u]), __builtin_prefetch(&D->stamp[t->v]);
        __builtin_prefetch(&D->vf[t->u]), __builtin_prefetch(&D->vf[t->v]);
    }
    return c;
}

/* The number of faces on the live candidate c's edge, into e, when the targets allow their removal
 * (a tissue may have reached its target since the edge was pushed), else 0. A candidate refused
 * here stays refused: its edge keeps its faces while its ends keep their stamps, and the counts
 * only fall. */
static int usable(const dctx *D, const vp_cand *c, int32_t *e)
{
    if (stale(D, c)) return 0;
    for (int k = 0; k < 2 && D->Q; k++) { /* for plan, while the edge's faces load */
        const double *q = D->Q + 10 * (size_t)(k ? c->v : c->u);
        __builtin_prefetch(q), __builtin_prefetch(q + 8);
    }
    int ne = edge_faces(D, c->u, c->v, e, EDGE_MAX);
    return ne >= 2 && ne <= EDGE_MAX && targets_allow(D, e, ne, c->u) ? ne : 0;
}

/* Collapse points are rounded to float32, what STL keeps, so that the tests see the geometry
 * that is written (a double-only clearance of 1e-9 mm crossed once written, in the chain). */
static void to_float(double *x)
{
    for (int k = 0; k < 3; k++) x[k] = (double)(float)x[k];
}

/* May the usable candidate c collapse (faces e[0..ne) on its edge)? Then v goes into u at x. Reads
 * the mesh only: the batches of pass_run_batched call it from several threads. */
static int evaluate(const dctx *D, const vp_cand *c, const int32_t *e, int ne, int32_t *u, int32_t *v, double *x)
{
    double cost;
    if (!vp_dec_plan(D, c->u, c->v, u, v, x, &cost)) return 0;
    to_float(x);
    return vp_dec_collapse_ok(D, *u, *v, x, e, ne);
}

/* Box b grown to take point c. */
static void box_add(const double *c, double *b)
{
    for (int a = 0; a < 3; a++) b[a] = mn(b[a], c[a]), b[3 + a] = mx(b[3 + a], c[a]);
}

/* The box b of the nodes of the faces of nodes r[0..n), and of x when given. */
static void faces_box(const dctx *D, const int32_t *r, int n, const double *x, double *b)
{
    for (int a = 0; a < 3; a++) b[a] = x ? x[a] : INFINITY, b[3 + a] = x ? x[a] : -INFINITY;
    for (int k = 0; k < n; k++) {
        const int32_t w = r[k];
        const flist *l = &D->vf[w];
        if (D->kind[w] == VP_MM_REGULAR && l->n) {
            /* w and its neighbours: each follows w in exactly one of its faces (vp_dec_ring_set), so one node
             * per face instead of three */
            box_add(pos(D, w), b);
            for (int32_t i = 0; i < l->n; i++) box_add(pos(D, follows(tri(D, l->f[i]), w)), b);
            continue;
        }
        for (int32_t i = 0; i < l->n; i++) {
            const int32_t *t = tri(D, l->f[i]);
            for (int j = 0; j < 3; j++) box_add(pos(D, t[j]), b);
        }
    }
}

/* The box of the nodes of u's and v's faces (a collapse's star), and of x when given. */
static void star_box(const dctx *D, int32_t u, int32_t v, const double *x, double *b)
{
    const int32_t r[2] = {u, v};
    faces_box(D, r, 2, x, b);
}

/* The box of every node whose data evaluate(u, v) reads: the nodes of the faces of u, v and of
 * their faces' nodes (the 2-ring), and x when given. The faces of each node of u's and v's rings,
 * each node once: u and v are in each other's ring, and the two nodes opposite the edge in both. */
static void ring2_box(const dctx *D, int32_t u, int32_t v, const double *x, double *b)
{
    int32_t r[2 * RING_MAX + 2], rv[RING_MAX];
    int n = vp_dec_ring(D, u, r, RING_MAX), nu = n, nv = vp_dec_ring(D, v, rv, RING_MAX);
    for (int i = 0; i < nv; i++)
        if (!in_list(r, nu, rv[i])) r[n++] = rv[i];
    if (!in_list(r, n, u)) r[n++] = u; /* (a ring cut at RING_MAX may lack them) */
    if (!in_list(r, n, v)) r[n++] = v;
    faces_box(D, r, n, x, b);
}

static int boxes_overlap(const double *a, const double *b)
{
    return !(a[0] > b[3] || a[1] > b[4] || a[2] > b[5] || a[3] < b[0] || a[4] < b[1] || a[5] < b[2]);
}

/* A list of boxes (what the collapses of a batch changed). */
typedef struct {
    double (*b)[6];
    size_t n, cap;
} boxes;

/* Collapses v into u at x (ne faces on the edge); with cb, first notes in it the box of everything
 * the collapse changes: the nodes of u's and v's faces (their lists, positions, quadrics and stamps)
 * and so the faces it takes out of the grid or puts back. */
static vp_status collapse(dctx *D, int32_t u, int32_t v, const double *x, int ne, boxes *cb)
{
    if (cb) {
        if (cb->n == cb->cap) {
            size_t cap = cb->cap ? 2 * cb->cap : 256;
            double(*b)[6] = realloc(cb->b, sizeof(double[6]) * cap);
            if (!b) return vp_error_set(VP_ERR_MEM, "decimate: out of memory");
            cb->b = b, cb->cap = cap;
        }
        star_box(D, u, v, x, cb->b[cb->n++]);
    }
    if (vp_dec_do_collapse(D, u, v, x)) return vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    D->alive -= ne;
    return VP_OK;
}

/* A candidate of a batch: its edge's faces, and what evaluate answered at the batch's start. */
typedef struct {
    vp_cand c;
    int32_t e[EDGE_MAX], u, v;
    int ne, ok;
    double x[3];
    double rb[6]; /* its 2-ring's box grown by the clearance: meets the box of every collapse that
                   * changes what evaluate read (pass_run_batched) */
} spec;

/* What a batch knows of candidate b before any of the batch's collapses: evaluate's answer and
 * the box of what it read. */
static void spec_eval(const dctx *D, spec *b)
{
    b->ok = evaluate(D, &b->c, b->e, b->ne, &b->u, &b->v, b->x);
    ring2_box(D, b->c.u, b->c.v, b->ok ? b->x : NULL, b->rb);
    /* past the 2-ring, the clearance of the grid query and a margin for its float boxes */
    for (int a = 0; a < 3; a++) {
        double m = VP_CLEAR_GAP_MM + 1e-5 * (1 + mx(fabs(b->rb[a]), fabs(b->rb[3 + a])));
        b->rb[a] -= m, b->rb[3 + a] += m;
    }
}

/* The next usable candidates, at most n under the cost bound tau, popped into B; the tests of each
 * start as a task once it is popped, so that another thread runs them while this one pops (they
 * read the mesh, which popping leaves as it is), instead of waiting for the serial popping. Returns their number; *r: queue_ready's last. */
static int batch_pop(dctx *D, spec *B, int n, double tau, int *r)
{
    int k = 0;
    *r = 1;
    while (k < n && (*r = queue_ready(D)) > 0 && D->H.a[0].cost <= tau) {
        spec *b = &B[k];
        b->c = queue_pop(D);
        if (!(b->ne = usable(D, &b->c, b->e))) continue;
        k++;
#pragma omp task firstprivate(b)
        spec_eval(D, b);
    }
    return k;
}

/* A quadric pass with the same collapses in the same order as the serial loop of vp_dec_quadric_run, but
 * with the tests run in parallel (the whole-mesh passes, and a slab's once a thread is idle): the
 * next D->batch usable candidates in heap order are evaluated at once on the mesh as it is, then
 * taken in order. A candidate's answer still holds when no collapse taken since touched what its
 * evaluation read: the nodes of its 2-ring (u's and v's faces and their nodes' faces: ring2_box)
 * and the faces in its face-grid query (within the clearance of the star): a collapse changes
 * only the nodes of its own star and faces within its star's box (collapse). Otherwise it is
 * evaluated again. Candidates pushed by a collapse that come before the batch's next one (the
 * order is total: vp_cand_before) are taken first, one by one, as the serial loop would take them.
 * The other refusals (usable) are final, so the candidates a batch passes over would have been
 * passed over. The rest of a pass goes so, up to the cost bound tau. The batch's tests are tasks
 * (batch_pop): in a parallel region of their own (a whole-mesh pass), or, when the pass is a slab's
 * inside the slabs' parallel loop, run by the threads with no slab left while they wait at its end. */
static vp_status pass_run_batched(dctx *D, double tau, int as_tasks)
{
    const int BATCH = D->batch;
    spec *B = malloc(sizeof(spec) * (size_t)BATCH);
    boxes cb = {NULL, 0, 0};
    vp_status s = B ? VP_OK : vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    while (!s && D->open > 0) {
        if ((s = vp_dec_grid_keep(D))) break;
        queue_purge(D);
        int k = 0, r = 1;
        if (as_tasks) {
            k = batch_pop(D, B, BATCH, tau, &r);
#pragma omp taskwait
        } else {
#pragma omp parallel
#pragma omp single
            k = batch_pop(D, B, BATCH, tau, &r); /* (the tasks end at the region's barrier) */
        }
        if (r < 0) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
        if (s || !k) break;
        cb.n = 0;
        for (int i = 0; i < k && !s && D->open > 0; i++) {
            spec *b = &B[i];
            if (!stale(D, &b->c)) {
                int hit = 0, ok;
                for (size_t j = 0; j < cb.n && !hit; j++) hit = boxes_overlap(cb.b[j], b->rb);
                if (hit) ok = (b->ne = usable(D, &b->c, b->e)) && evaluate(D, &b->c, b->e, b->ne, &b->u, &b->v, b->x);
                else ok = b->ok && targets_allow(D, b->e, b->ne, b->c.u);
                if (ok) s = collapse(D, b->u, b->v, b->x, b->ne, &cb);
            }
            /* (what comes before the next candidate costs no more than it, so no more than tau) */
            while (!s && i + 1 < k && D->open > 0) {
                if ((r = queue_ready(D)) < 0) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
                if (r <= 0 || !vp_cand_before(&D->H.a[0], &B[i + 1].c)) break;
                vp_cand c = queue_pop(D);
                int32_t e[EDGE_MAX], u, v;
                double x[3];
                int ne = usable(D, &c, e);
                if (ne && evaluate(D, &c, e, ne, &u, &v, x)) s = collapse(D, u, v, x, ne, &cb);
            }
        }
    }
    free(B), free(cb.b);
    return s;
}

vp_status vp_dec_quadric_run(dctx *D)
{
    vp_status s = VP_OK;
    if (!D->lim) return pass_run_batched(D, INFINITY, 0);
    /* a slab: one collapse at a time (a batch's speculative tests are extra work) while every
     * thread has a slab of its own, then in batches whose tests the idle threads help with; both
     * take the same collapses in the same order */
    const double tau = D->lim->tau;
    while (!s && D->open > 0) {
        if (D->lim->idle && __atomic_load_n(D->lim->idle, __ATOMIC_RELAXED) > 0) return pass_run_batched(D, tau, 1);
        if ((s = vp_dec_grid_keep(D))) break;
        queue_purge(D);
        int r = queue_ready(D);
        if (r < 0) s = vp_error_set(VP_ERR_MEM, "decimate: out of memory");
        if (r <= 0 || D->H.a[0].cost > tau) break;
        vp_cand c = queue_pop(D);
        int32_t e[EDGE_MAX], u, v;
        double x[3];
        int ne = usable(D, &c, e);
        if (ne && evaluate(D, &c, e, ne, &u, &v, x)) s = collapse(D, u, v, x, ne, NULL);
    }
    return s;
}

