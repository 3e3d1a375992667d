/* Connected components of the conducting cells through faces of non-zero conductance, by
 * union-find over the span storage (rows joined along x, then across row overlaps along y, z).
 * The solve uses them to leave out floating body parts and to project pure-Neumann parts. */
#include <stdlib.h>

#include "vp_mg.h"
#include "vp_union_find.h"

/* root[c] = smallest storage index of c's component for conducting cells, -1 for the others */
vp_status vp_fd_components_roots(const vp_fd_system *s, int32_t **root_out);

/* The roots into p (ncell + 2 entries). */
static void roots_fill(const vp_fd_system *s, int32_t *p)
{
    const vp_mg_level *L = &s->fine;
    /* the links along x first, row by row in parallel: each cell points to the first cell of
     * its run of linked cells, the run's smallest index and so its root, as the unions would
     * leave it (a component's root is its smallest element whatever the order of the unions,
     * vp_union_find.h); then the links across rows join the runs */
    p[0] = 0, p[L->ncell + 1] = (int32_t)(L->ncell + 1); /* the rows hold cells 1 .. ncell */
#pragma omp parallel for schedule(dynamic, 256)
    for (size_t r = 0; r < L->nrow; r++) {
        const size_t s0 = L->off[r], len = L->off[r + 1] - s0;
        const float *g0 = L->g[0];
        for (size_t t = 0; t < len; t++) p[s0 + t] = t && g0[s0 + t - 1] > 0 ? p[s0 + t - 1] : (int32_t)(s0 + t);
    }
    const size_t n1 = (size_t)L->n[1];
    for (size_t r = 0; r < L->nrow; r++) {
        size_t len = L->off[r + 1] - L->off[r];
        if (!len) continue;
        const size_t s0 = L->off[r];
        const size_t nb[2] = {r + 1, r + n1};
        const int ok[2] = {(r % n1) + 1 < n1, (r / n1) + 1 < (size_t)L->n[2]};
        for (int d = 0; d < 2; d++) {
            if (!ok[d]) continue;
            size_t rn = nb[d], lenn = L->off[rn + 1] - L->off[rn];
            if (!lenn) continue;
            int a = L->a[r], an = L->a[rn];
            int lo = a > an ? a : an, hi = a + (int)len < an + (int)lenn ? a + (int)len : an + (int)lenn;
            const float *g = L->g[1 + d];
            for (int i = lo; i < hi; i++) {
                size_t c = s0 + (size_t)(i - a);
                if (g[c] > 0) vp_uf_union(p, (int32_t)c, (int32_t)(L->off[rn] + (size_t)(i - an)));
            }
        }
    }
#pragma omp parallel for schedule(dynamic, 65536)
    for (size_t c = 0; c < L->ncell + 2; c++) {
        int32_t x = (int32_t)c;
        while (p[x] != x) x = p[x];
        p[c] = x; /* reads may see a partly compressed path; any ancestor leads to the root */
    }
    p[0] = -1;
    p[L->ncell + 1] = -1;
#pragma omp parallel for schedule(dynamic, 65536)
    for (size_t c = 1; c <= L->ncell; c++)
        if (!(s->sigma[c] > 0)) p[c] = -1;
}

vp_status vp_fd_components_roots(const vp_fd_system *s, int32_t **root_out)
{
    const vp_mg_level *L = &s->fine;
    if (L->ncell + 2 > (size_t)INT32_MAX)
        return vp_error_set(VP_ERR_MEM, "solver: %zu cells are too many for one system", L->ncell);
    int32_t *p = vp_malloc_huge((L->ncell + 2) * sizeof *p);
    if (!p) return vp_error_set(VP_ERR_MEM, "solver: out of memory labelling components");
    roots_fill(s, p);
    *root_out = p;
    return VP_OK;
}

/* Roots to component numbers in place (1..n in storage order of first appearance, 0 for
 * non-conducting cells): a root is its component's smallest cell (root[c] <= c), so by the
 * time c is reached its root's entry already holds the root's number. Returns n. */
static int number_in_place(const vp_fd_system *s, int32_t *root)
{
    int n = 0;
    for (size_t c = 0; c < s->fine.ncell + 2; c++) {
        const int32_t r = root[c];
        root[c] = r < 0 ? 0 : (size_t)r == c ? ++n : root[r];
    }
    return n;
}

/* *num_out[c] = the number (1..n, in storage order of first appearance) of conducting cell c's
 * component, 0 for the others (malloc'd, ncell + 2 entries); returns n, or -1 on an error. */
static int components_numbered(const vp_fd_system *s, int32_t **num_out)
{
    int32_t *root = NULL;
    if (vp_fd_components_roots(s, &root)) return -1;
    *num_out = root;
    return number_in_place(s, root);
}

int vp_fd_system_components(const vp_fd_system *s, int32_t *comp)
{
    const size_t total = (size_t)s->nfull[0] * (size_t)s->nfull[1] * (size_t)s->nfull[2];
    for (size_t c = 0; c < total; c++) comp[c] = 0;
    int32_t *num;
    int n = components_numbered(s, &num);
    if (n < 0) return -1;
    const vp_mg_level *L = &s->fine;
    const size_t n0 = (size_t)s->nfull[0], n1 = (size_t)s->nfull[1], m1 = (size_t)L->n[1];
    for (size_t r = 0; r < L->nrow; r++) {
        size_t len = L->off[r + 1] - L->off[r];
        size_t f0 = (size_t)s->lo[0] + (size_t)L->a[r] +
                    n0 * ((size_t)s->lo[1] + r % m1 + n1 * ((size_t)s->lo[2] + r / m1));
        for (size_t t = 0; t < len; t++) comp[f0 + t] = num[L->off[r] + t];
    }
    free(num);
    return n;
}

int vp_fd_system_components_x(const vp_fd_system *s, int32_t *comp)
{
    if (s->fine.ncell + 2 > (size_t)INT32_MAX) {
        vp_error_set(VP_ERR_MEM, "solver: %zu cells are too many for one system", s->fine.ncell);
        return -1;
    }
    roots_fill(s, comp); /* comp's own storage: no second array */
    return number_in_place(s, comp);
}
