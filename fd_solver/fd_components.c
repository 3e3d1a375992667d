/* Connected components of the conducting cells through faces of non-zero conductance, by
 * union-find over the span storage (rows joined along x, then across row overlaps along y, z).
 * The solve uses them to leave out floating body parts and to project pure-Neumann parts; the
 * connectivity check before it labels them once for both (vp_fd_system_connected). */
#include <stdlib.h>

#include "vp_mg.h"
#include "vp_union_find.h"

/* root[c] = smallest storage index of c's component for conducting cells, -1 for the others */
vp_status vp_fd_components_roots(const vp_fd_system *s, int32_t **root_out);
vp_status vp_fd_components_take(vp_fd_system *s, int32_t **root_out);

/* The unions across the faces from row r to row r + 1 (d = 0, along y) or r + n1 (d = 1, z). */
static void link_rows(const vp_mg_level *L, int32_t *p, size_t r, int d)
{
    const size_t n1 = (size_t)L->n[1], len = L->off[r + 1] - L->off[r];
    if (!len || (d == 0 ? (r % n1) + 1 >= n1 : (r / n1) + 1 >= (size_t)L->n[2])) return;
    const size_t rn = d == 0 ? r + 1 : r + n1, lenn = L->off[rn + 1] - L->off[rn], s0 = L->off[r];
    if (!lenn) return;
    const int a = L->a[r], an = L->a[rn];
    const int lo = a > an ? a : an, hi = a + (int)len < an + (int)lenn ? a + (int)len : an + (int)lenn;
    const float *g = L->g[1 + d];
    for (int i = lo; i < hi; i++) {
        const size_t c = s0 + (size_t)(i - a);
        if (g[c] > 0) vp_uf_union(p, (int32_t)c, (int32_t)(L->off[rn] + (size_t)(i - an)));
    }
}

/* The roots into p (ncell + 2 entries). A component's root is its smallest cell whatever the
 * order of the unions (vp_union_find.h), so the work splits over the threads wherever their trees
 * are disjoint, and the roots are those of a serial pass. */
static void roots_fill(const vp_fd_system *s, int32_t *p)
{
    const vp_mg_level *L = &s->fine;
    const size_t n1 = (size_t)L->n[1], n2 = (size_t)L->n[2];
    /* the links along x first, row by row: each cell points to the first cell of its run of
     * linked cells, the run's smallest index and so its root, as the unions would leave it */
    p[0] = 0, p[L->ncell + 1] = (int32_t)(L->ncell + 1); /* the rows hold cells 1 .. ncell */
#pragma omp parallel for schedule(dynamic, 256)
    for (size_t r = 0; r < L->nrow; r++) {
        const size_t s0 = L->off[r], len = L->off[r + 1] - L->off[r];
        const float *g0 = L->g[0];
        for (size_t t = 0; t < len; t++) p[s0 + t] = t && g0[s0 + t - 1] > 0 ? p[s0 + t - 1] : (int32_t)(s0 + t);
    }
    /* along y within each plane k: the planes' trees are apart */
#pragma omp parallel for schedule(dynamic, 1)
    for (size_t k = 0; k < n2; k++)
        for (size_t j = 0; j < n1; j++) link_rows(L, p, j + n1 * k, 0);
    /* along z, blocks of planes merged pairwise: at width w, block m's planes [2mw, 2mw + w)
     * join [2mw + w, 2mw + 2w) across the one plane boundary between them, the trees of
     * different blocks apart */
    for (size_t w = 1; w < n2; w *= 2) {
#pragma omp parallel for schedule(dynamic, 1)
        for (size_t k = w - 1; k < n2 - 1; k += 2 * w)
            for (size_t j = 0; j < n1; j++) link_rows(L, p, j + n1 * k, 1);
    }
#pragma omp parallel for schedule(dynamic, VP_MG_CHUNK)
    for (size_t c = 0; c < L->ncell + 2; c++) {
        int32_t x = (int32_t)c;
        while (p[x] != x) x = p[x];
        p[c] = x; /* reads may see a partly compressed path; any ancestor leads to the root */
    }
    p[0] = -1;
    p[L->ncell + 1] = -1;
#pragma omp parallel for schedule(dynamic, VP_MG_CHUNK)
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

/* The roots for a solve's set-up, which owns them from here: those the connectivity check kept
 * (the faces unchanged since: vp_fd_system_set_faces drops them), else labelled anew. */
vp_status vp_fd_components_take(vp_fd_system *s, int32_t **root_out)
{
    if (s->comp_root) {
        *root_out = s->comp_root;
        s->comp_root = NULL;
        return VP_OK;
    }
    return vp_fd_components_roots(s, root_out);
}

int vp_fd_system_connected(vp_fd_system *s, const size_t *const *cell, const size_t *n, int nset, size_t *left,
                           int *parts)
{
    if (!s->comp_root && vp_fd_components_roots(s, &s->comp_root)) return -2;
    const int32_t *root = s->comp_root;
    const int32_t r0 = nset > 0 && n[0] > 0 ? root[cell[0][0]] : -1;
    for (int e = 0; e < nset; e++)
        for (size_t i = 0; i < n[e]; i++)
            if (root[cell[e][i]] != r0) return e;
    /* r0 < 0 (a set on no conducting cell): every component lies outside */
    size_t out = 0, roots = 0;
#pragma omp parallel for schedule(dynamic, VP_MG_CHUNK) reduction(+ : out, roots)
    for (size_t c = 1; c <= s->fine.ncell; c++)
        if (root[c] >= 0 && root[c] != r0) out++, roots += (size_t)root[c] == c;
    *left = out, *parts = (int)roots;
    return -1;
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
