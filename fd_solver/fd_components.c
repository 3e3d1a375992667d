/* Connected components of the conducting cells through faces of non-zero conductance, by
 * union-find over the span storage (rows joined along x, then across row overlaps along y, z).
 * The solve uses them to leave out floating body parts and to project pure-Neumann parts. */
#include <stdlib.h>

#include "vp_mg.h"
#include "vp_union_find.h"

/* root[c] = smallest storage index of c's component for conducting cells, -1 for the others */
vp_status vp_fd_components_roots(const vp_fd_system *s, int32_t **root_out);

vp_status vp_fd_components_roots(const vp_fd_system *s, int32_t **root_out)
{
    const vp_mg_level *L = &s->fine;
    if (L->ncell + 2 > (size_t)INT32_MAX)
        return vp_error_set(VP_ERR_MEM, "solver: %zu cells are too many for one system", L->ncell);
    int32_t *p = vp_malloc_huge((L->ncell + 2) * sizeof *p);
    if (!p) return vp_error_set(VP_ERR_MEM, "solver: out of memory labelling components");
#pragma omp parallel for schedule(static)
    for (size_t c = 0; c < L->ncell + 2; c++) p[c] = (int32_t)c;
    const size_t n1 = (size_t)L->n[1];
    for (size_t r = 0; r < L->nrow; r++) {
        size_t len = L->off[r + 1] - L->off[r];
        if (!len) continue;
        const size_t s0 = L->off[r];
        for (size_t t = 0; t + 1 < len; t++)
            if (L->g[0][s0 + t] > 0) vp_uf_union(p, (int32_t)(s0 + t), (int32_t)(s0 + t + 1));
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
#pragma omp parallel for schedule(static)
    for (size_t c = 0; c < L->ncell + 2; c++) {
        int32_t x = (int32_t)c;
        while (p[x] != x) x = p[x];
        p[c] = x; /* reads may see a partly compressed path; any ancestor leads to the root */
    }
    p[0] = -1;
    p[L->ncell + 1] = -1;
#pragma omp parallel for schedule(static)
    for (size_t c = 1; c <= L->ncell; c++)
        if (!(s->sigma[c] > 0)) p[c] = -1;
    *root_out = p;
    return VP_OK;
}

/* *num_out[c] = the number (1..n, in storage order of first appearance) of conducting cell c's
 * component, 0 for the others (malloc'd, ncell + 2 entries); returns n, or -1 on an error. */
static int components_numbered(const vp_fd_system *s, int32_t **num_out)
{
    int32_t *root;
    if (vp_fd_components_roots(s, &root)) return -1;
    const vp_mg_level *L = &s->fine;
    int32_t *label = vp_calloc_huge(L->ncell + 2, sizeof *label);
    if (!label) {
        free(root);
        vp_error_set(VP_ERR_MEM, "solver: out of memory labelling components");
        return -1;
    }
    /* root[c] <= c, and label is indexed by roots: c's own entry is read before it is replaced */
    int n = 0;
    for (size_t c = 0; c < L->ncell + 2; c++) {
        if (root[c] < 0) {
            root[c] = 0;
            continue;
        }
        if (!label[root[c]]) label[root[c]] = ++n;
        root[c] = label[root[c]];
    }
    free(label);
    *num_out = root;
    return n;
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
    int32_t *num;
    int n = components_numbered(s, &num);
    if (n < 0) return -1;
    for (size_t c = 0; c < s->fine.ncell + 2; c++) comp[c] = num[c];
    free(num);
    return n;
}
