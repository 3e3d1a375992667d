/* The candidates of the layers between the centres (face_layers.h, docs/solver.md "Layers between
 * the centres"). A 3 mm CSF at 4 mm is 0.75 of a voxel: where it falls between two rows of
 * centres, the cut faces across it join a skull centre to a grey-matter one, and no cell of the
 * CSF exists there for a face or an edge link to carry its current along it. Each such cut face
 * gives the two faces of each of its cells along each other axis a candidate; the conductivities
 * decide which side takes it (vp_face_layer_gives), once per solve. */
#include "face_layers.h"

#include <omp.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    vp_face_layer *e;
    size_t n, cap;
} layer_list;

static int list_add(layer_list *l, const vp_face_layer *e)
{
    if (l->n == l->cap) {
        const size_t cap = l->cap ? 2 * l->cap : 256;
        vp_face_layer *q = realloc(l->e, cap * sizeof *q);
        if (!q) return -1;
        l->e = q, l->cap = cap;
    }
    l->e[l->n++] = *e;
    return 0;
}

/* whether domain cell p lies in the grid, conducts and is not a pad's */
static int takes(const vp_face_geom *m, const int p[3])
{
    const vp_grid *g = &m->dom->grid;
    if (p[0] < 0 || p[1] < 0 || p[2] < 0 || p[0] >= g->nx || p[1] >= g->ny || p[2] >= g->nz) return 0;
    const uint16_t l = m->dom->labels[vp_grid_index(g, p[0], p[1], p[2])];
    return l != m->dom->pad_id && m->sigma_of_id[l] > 0;
}

/* The candidates of the cut face from cell c along axis a (composition C, centre tissues l0, l1):
 * for each piece of a third tissue, each side's cell and each other axis b, its faces to the
 * cells before and after it along b. */
static int face_candidates(const vp_face_geom *m, const int c[3], int a, const vp_face_comp *C, uint16_t l0, uint16_t l1,
                           layer_list *out)
{
    float len0 = 0, len1 = 0;
    for (int q = 0; q < C->n; q++) {
        if (C->p[q].tissue == l0) len0 += C->p[q].len;
        else if (C->p[q].tissue == l1) len1 += C->p[q].len;
    }
    for (int q = 0; q < C->n; q++) {
        const uint16_t t = C->p[q].tissue;
        if (t == l0 || t == l1 || t == 0 || t == m->dom->pad_id) continue;
        for (int side = 0; side < 2; side++) {
            int s[3] = {c[0], c[1], c[2]};
            s[a] += side;
            for (int b = 0; b < 3; b++) {
                if (b == a) continue;
                for (int dir = -1; dir <= 0; dir++) { /* the face from s - e_b, then the one from s */
                    int lo[3] = {s[0], s[1], s[2]}, hi[3] = {s[0], s[1], s[2]};
                    lo[b] += dir, hi[b] += dir + 1;
                    if (!takes(m, lo) || !takes(m, hi)) continue;
                    vp_face_layer e;
                    memset(&e, 0, sizeof e); /* (the padding too: the sort compares the bytes) */
                    e.key = 3 * (uint64_t)vp_grid_index(&m->dom->grid, lo[0], lo[1], lo[2]) + (uint64_t)b;
                    e.len_t = C->p[q].len, e.len_s = side ? len1 : len0, e.len_o = side ? len0 : len1;
                    e.t = t, e.xs = side ? l1 : l0, e.xo = side ? l0 : l1, e.side = (uint8_t)side;
                    if (list_add(out, &e)) return -1;
                }
            }
        }
    }
    return 0;
}

/* by key, then by the rest of the entry: one order whatever the threads found first, so that a
 * face's sum over its candidates is the same bit for bit */
static int cmp_layer(const void *pa, const void *pb)
{
    const vp_face_layer *x = pa, *y = pb;
    if (x->key != y->key) return x->key < y->key ? -1 : 1;
    return memcmp(x, y, sizeof *x);
}

vp_status vp_face_layers_build(const vp_face_geom *m, vp_face_layer **out, size_t *n)
{
    *out = NULL, *n = 0;
    const vp_domain *d = m->dom;
    const vp_grid *g = &d->grid;
    const float *sig = m->sigma_of_id;
    const size_t nrow = (size_t)g->ny * (size_t)g->nz;
    const int nt = omp_get_max_threads();
    layer_list *part = calloc((size_t)nt, sizeof *part);
    if (!part) return vp_error_set(VP_ERR_MEM, "solve: out of memory for the layers between the centres");
    int fail = 0;
#pragma omp parallel for schedule(dynamic, 16) reduction(| : fail)
    for (size_t r = 0; r < nrow; r++) {
        layer_list *my = &part[omp_get_thread_num()];
        const int j = (int)(r % (size_t)g->ny), k = (int)(r / (size_t)g->ny);
        const uint16_t *row = d->labels + vp_grid_index(g, 0, j, k);
        /* the + neighbours' labels along each axis (NULL past the grid's end) */
        const uint16_t *up[3] = {row + 1, j + 1 < g->ny ? row + g->nx : NULL,
                                 k + 1 < g->nz ? row + (size_t)g->nx * (size_t)g->ny : NULL};
        vp_face_row fr; /* the cache's row, walked in order (without a cache every face is composed) */
        vp_face_geom_row(m, j, k, &fr);
        /* with a cache, its kept cells only (no face between two conducting cells starts elsewhere) */
        const int i0 = m->cache ? fr.i0 : 0, i1 = m->cache ? fr.i0 + fr.len : g->nx;
        for (int i = i0; i < i1 && !fail; i++) {
            const uint16_t l0 = row[i];
            if (i + 1 < g->nx && l0 == up[0][i] && (!up[1] || l0 == up[1][i]) && (!up[2] || l0 == up[2][i]))
                continue; /* (most cells: their three + neighbours of their own tissue) */
            /* a cut face between two tissues: labels that differ, both conducting, no pad */
            if (l0 == d->pad_id || !(sig[l0] > 0)) continue;
            for (int a = 0; a < 3; a++) {
                if (!up[a] || (a == 0 && i + 1 >= g->nx)) continue;
                const uint16_t l1 = up[a][i];
                if (l1 == l0 || l1 == d->pad_id || !(sig[l1] > 0)) continue;
                vp_face_comp C;
                uint16_t t;
                const int got = vp_face_row_get(&fr, i, a, &t, &C);
                if (got == 1) continue; /* one piece */
                if (!got) vp_face_geom_compose(m, i, j, k, a, &C);
                const int c[3] = {i, j, k};
                if (C.n > 2 && face_candidates(m, c, a, &C, l0, l1, my)) fail = 1;
            }
        }
    }
    size_t tot = 0;
    for (int t = 0; t < nt; t++) tot += part[t].n;
    vp_face_layer *all = fail || !tot ? NULL : malloc(tot * sizeof *all);
    if (all) {
        size_t q = 0;
        for (int t = 0; t < nt; t++)
            if (part[t].n) memcpy(all + q, part[t].e, part[t].n * sizeof *all), q += part[t].n; /* (e may be NULL) */
        qsort(all, tot, sizeof *all, cmp_layer);
    }
    for (int t = 0; t < nt; t++) free(part[t].e);
    free(part);
    if (fail || (tot && !all)) return vp_error_set(VP_ERR_MEM, "solve: out of memory for the layers between the centres");
    *out = all, *n = tot;
    return VP_OK;
}

size_t vp_face_layers_find(const vp_face_layer *l, size_t n, uint64_t key, const vp_face_layer **first)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        const size_t mid = lo + (hi - lo) / 2;
        if (l[mid].key < key) lo = mid + 1;
        else hi = mid;
    }
    size_t e = lo;
    while (e < n && l[e].key == key) e++;
    *first = l + lo;
    return e - lo;
}
