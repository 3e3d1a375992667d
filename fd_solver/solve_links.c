/* The edge links (face_links.h) of the native solve, and the PETSc backend's systems of a box of
 * the domain with theirs (solve_box.h): a rank's sub-box system of the solves (vp_petsc_box's
 * callbacks), its output system and rank 0's whole view after them. A box's links come from the
 * geometry of its cells, as the native solver's of the whole domain do (a link's cells, the two
 * beside its edge and its window lie between its two cells, so a box holding both cells gives
 * it the whole grid's link); they compose the box's faces as the native face cache does (the
 * cut faces round their edges keep no deficit of the linked tissue). Every link of the grid has a
 * cell on one rank, so the largest conductance over the ranks' links is the whole grid's, and
 * with it the quantisation unit (vp_fd_system_set_links_max): each link gets its native
 * conductance to the bit on every rank that holds it. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "face_layers.h"
#include "face_links.h"
#include "solve_box.h"
#include "solve_electrodes.h"
#include "solve_part.h"
#include "vp_memory.h"
#include "vp_mg.h"
#include "vp_petsc.h"

/* The links' conductances for sigma (malloc'd), the keys of the faces round those that conduct
 * (vp_face_links_faces on dom, the domain of l's cell indices) when keys is not NULL. */
static vp_status links_g(const vp_face_links *l, const float *sigma, const vp_domain *dom, float **g, uint64_t **keys,
                         size_t *nkeys)
{
    if (!(*g = malloc((l->n + 1) * sizeof **g))) return vp_error_set(VP_ERR_MEM, "solve: out of memory for the edge links");
    vp_face_links_g(l, sigma, *g);
    return keys ? vp_face_links_faces(l, *g, dom, keys, nkeys) : VP_OK;
}

vp_status vp_solve_domain_links(vp_solution *sol, uint64_t **keys, size_t *nkeys)
{
    if (sol->links) vp_face_links_free(sol->links), free(sol->links);
    if (!(sol->links = calloc(1, sizeof *sol->links))) return vp_error_set(VP_ERR_MEM, "solve: out of memory for the edge links");
    vp_status st = vp_face_links_build(sol->geo, &sol->dom, sol->sigma_of_id, sol->links);
    float *g = NULL;
    if (!st) st = links_g(sol->links, sol->sigma_of_id, &sol->dom, &g, keys, nkeys);
    free(g);
    return st;
}

vp_status vp_solve_set_links(const vp_solution *sol, vp_fd_system *sys, const float *sigma)
{
    const vp_face_links *l = sol->links;
    float *g = NULL;
    vp_status st = l ? links_g(l, sigma, NULL, &g, NULL, NULL) : VP_OK;
    if (!st && l) st = vp_fd_system_set_links(sys, l->n, l->a, l->c, g);
    free(g);
    return st;
}

vp_status vp_solve_cells_domain(vp_solution *sol, const int lo[3], const int n[3], const vp_domain **dom,
                                const vp_geometry **geo, int q[3])
{
    if (sol->dom.labels) {
        *dom = &sol->dom, *geo = sol->geo;
        memcpy(q, lo, 3 * sizeof *q);
        return VP_OK;
    }
    int plo[3];
    vp_status st = vp_solve_part_box(sol, lo, n, dom, geo, plo);
    for (int a = 0; a < 3; a++) q[a] = lo[a] - plo[a];
    return st;
}

/* The largest of every rank's v (collective: rank 0 gathers, then tells every rank). */
static float ranks_max(float v)
{
    const int size = vp_petsc_size();
    float *all = malloc((size_t)size * sizeof *all);
    vp_status st = vp_petsc_agree(all ? VP_OK : vp_error_set(VP_ERR_MEM, "solve: out of memory"));
    if (!st) st = vp_petsc_gather_bytes(&v, sizeof v, all);
    for (int r = 0; !st && vp_petsc_rank() == 0 && r < size; r++) v = all[r] > v ? all[r] : v;
    if (!st) st = vp_petsc_bcast(&v, sizeof v);
    free(all);
    return st ? NAN : v;
}

/* The links of the cells q .. q + n - 1 of dom (in box cell indices), from geo: those of a
 * domain v of the box's cells, its cell 0 at dom's cell q; and the keys of the faces round them
 * (in dom's cell indices). */
static vp_status box_links(const vp_domain *dom, const vp_geometry *geo, const float *sigma, const int q[3], const int n[3],
                           vp_face_links *out, uint64_t **keys, size_t *nkeys)
{
    const vp_grid *dg = &dom->grid;
    float *g = NULL;
    vp_status st;
    if (!q[0] && !q[1] && !q[2] && n[0] == dg->nx && n[1] == dg->ny && n[2] == dg->nz) { /* all of dom: no copy */
        if (!(st = vp_face_links_build(geo, dom, sigma, out))) st = links_g(out, sigma, dom, &g, keys, nkeys);
        free(g);
        return st;
    }
    vp_domain v;
    memset(&v, 0, sizeof v);
    v.grid = dom->grid, v.grid.nx = n[0], v.grid.ny = n[1], v.grid.nz = n[2];
    for (int a = 0; a < 3; a++) v.off[a] = dom->off[a] + q[a], v.grid.origin_mm[a] += q[a] * dom->grid.spacing_mm[a];
    v.pad_id = dom->pad_id;
    if (!(v.labels = vp_malloc_huge(vp_grid_count(&v.grid) * sizeof *v.labels)))
        return vp_error_set(VP_ERR_MEM, "solve: out of memory for the edge links");
    for (int k = 0; k < n[2]; k++)
        for (int j = 0; j < n[1]; j++)
            memcpy(v.labels + vp_grid_index(&v.grid, 0, j, k), dom->labels + vp_grid_index(&dom->grid, q[0], q[1] + j, q[2] + k),
                   (size_t)n[0] * sizeof *v.labels);
    st = vp_face_links_build(geo, &v, sigma, out);
    if (!st) st = links_g(out, sigma, &v, &g, keys, nkeys);
    free(g), free(v.labels);
    /* v's cell (i, j, k) is dom's (i, j, k) + q: the same order, so the keys stay sorted */
    for (size_t m = 0; !st && m < *nkeys; m++) {
        const uint64_t k = (*keys)[m];
        const size_t x = (size_t)((k >> 1) / 3);
        const size_t c = vp_grid_index(dg, (int)(x % (size_t)n[0]) + q[0], (int)(x / (size_t)n[0] % (size_t)n[1]) + q[1],
                                       (int)(x / ((size_t)n[0] * n[1])) + q[2]);
        (*keys)[m] = (3 * (uint64_t)c + (k >> 1) % 3) << 1 | (k & 1);
    }
    return st;
}

/* Box cell x (box of n cells at grid cell lo) in grid coordinates p. */
static void box_cell(size_t x, const int lo[3], const int n[3], int p[3])
{
    p[0] = lo[0] + (int)(x % (size_t)n[0]), p[1] = lo[1] + (int)(x / (size_t)n[0] % (size_t)n[1]);
    p[2] = lo[2] + (int)(x / ((size_t)n[0] * n[1]));
}

/* l's links (box cell indices) with a cell in own_lo .. own_hi - 1, moved to the front. */
static void keep_owned(vp_face_links *l, const int lo[3], const int n[3], const int own_lo[3], const int own_hi[3])
{
    size_t m = 0;
    for (size_t q = 0; q < l->n; q++) {
        int owned = 0;
        for (int e = 0; e < 2; e++) {
            int p[3], in = 1;
            box_cell(e ? l->c[q] : l->a[q], lo, n, p);
            for (int a = 0; a < 3; a++) in &= p[a] >= own_lo[a] && p[a] < own_hi[a];
            owned |= in;
        }
        if (!owned) continue;
        l->a[m] = l->a[q], l->c[m] = l->c[q], l->w[m] = l->w[q], l->t[m] = l->t[q];
        l->tb[2 * m] = l->tb[2 * q], l->tb[2 * m + 1] = l->tb[2 * q + 1];
        m++;
    }
    l->n = m;
}

vp_status vp_solve_system_box(vp_solution *sol, const float *sigma, vp_face_scheme scheme, const int lo[3], const int n[3],
                              vp_fd_system **sys, vp_face_links *links, uint64_t **link_faces, size_t *n_link_faces)
{
    const vp_domain *d;
    const vp_geometry *g;
    int q[3];
    uint64_t *keys = NULL;
    size_t nkeys = 0;
    memset(links, 0, sizeof *links);
    *sys = NULL;
    vp_status st = vp_solve_cells_domain(sol, lo, n, &d, &g, q);
    /* links only where the native solver has them: sub-voxel faces from a geometry */
    if (!st && g && scheme == VP_FACES_SUBVOXEL) st = box_links(d, g, sigma, q, n, links, &keys, &nkeys);
    /* the layers between the centres: the domain's, made with its face cache, or those of the
     * cells d holds (a rank's box: its margin holds every cut face beside the box's faces,
     * solve_part.c's PART_PAD) */
    const vp_face_cache *cache = sol->dom.labels ? sol->face_cache : NULL;
    vp_face_layer *ly = cache ? sol->layers : NULL;
    size_t nly = cache ? sol->n_layers : 0;
    if (!st && g && scheme == VP_FACES_SUBVOXEL && !cache) {
        vp_face_geom fg;
        vp_face_geom_init(&fg, g, d, sigma);
        st = vp_face_layers_build(&fg, &ly, &nly);
    }
    if (!st) st = vp_solve_build_system_box(d, g, cache, keys, nkeys, ly, nly, sigma, scheme, q, n, sys);
    if (!cache) free(ly);
    if (link_faces && !st) *link_faces = keys, *n_link_faces = nkeys;
    else free(keys);
    if (st || !*sys) vp_face_links_free(links);
    return st;
}

vp_status vp_solve_set_box_links(vp_solution *sol, const float *sigma, vp_fd_system *sys, vp_face_links *l, const int lo[3],
                                 const int n[3], const int own_lo[3], const int own_hi[3], vp_face_links **kept)
{
    float *g = NULL;
    vp_status st = VP_OK;
    if (sys && l->n) {
        keep_owned(l, lo, n, own_lo, own_hi);
        st = links_g(l, sigma, NULL, &g, NULL, NULL);
    }
    /* every rank, whatever it holds: the reduction is collective */
    const float gmax = ranks_max(st || !g ? 0 : vp_fd_links_max(l->n, g));
    if (!st && isnan(gmax)) st = vp_error_set(VP_ERR_INTERNAL, "solve: the edge links' largest conductance over the ranks");
    if (!st && sys && g) st = vp_fd_system_set_links_max(sys, l->n, l->a, l->c, g, gmax);
    free(g);
    if (!st && kept) { /* the list in the domain's grid indices (the power pass's, the fields') */
        const vp_grid *gr = &sol->dom.grid;
        for (size_t x = 0; x < 2 * l->n; x++) {
            size_t *c = x & 1 ? &l->c[x / 2] : &l->a[x / 2];
            int p[3];
            box_cell(*c, lo, n, p);
            *c = vp_grid_index(gr, p[0], p[1], p[2]);
        }
        if ((*kept = malloc(sizeof **kept))) **kept = *l, memset(l, 0, sizeof *l);
        else st = vp_error_set(VP_ERR_MEM, "solve: out of memory for the edge links");
    }
    vp_face_links_free(l);
    return st;
}

/* vp_petsc_box's callbacks (ctx: vp_solve_box_ctx): a sub-box's system (clipped to the grid) and
 * its links, held until the links call, which keeps those with an owned cell; the electrodes'
 * boundary conditions (apply_bcs_box). */
static vp_status box_build(const void *ctx, const int lo[3], const int hi[3], vp_fd_system **sys, int box_lo[3])
{
    const vp_solve_box_ctx *b = ctx;
    const vp_grid *g = &b->sol->dom.grid;
    const int dims[3] = {g->nx, g->ny, g->nz};
    int n[3];
    vp_face_links_free(b->held);
    for (int a = 0; a < 3; a++) {
        box_lo[a] = lo[a] < 0 ? 0 : lo[a];
        n[a] = (hi[a] > dims[a] ? dims[a] : hi[a]) - box_lo[a];
        if (n[a] <= 0) return vp_error_set(VP_ERR_INTERNAL, "solve: empty sub-box along axis %d", a);
    }
    return vp_solve_system_box(b->sol, b->sigma_of_id, b->scheme, box_lo, n, sys, b->held, NULL, NULL);
}

static vp_status box_links_set(const void *ctx, vp_fd_system *sys, const int lo[3], const int n[3], const int olo[3],
                               const int ohi[3])
{
    const vp_solve_box_ctx *b = ctx;
    return vp_solve_set_box_links(b->sol, b->sigma_of_id, sys, b->held, lo, n, olo, ohi, NULL);
}

static vp_status box_bcs(const void *ctx, vp_fd_system *sys, const int box_lo[3], const int box_n[3], const int own_lo[3],
                         const int own_hi[3])
{
    const vp_solve_box_ctx *b = ctx;
    return vp_electrode_apply_bcs_box(b->sol, sys, b->sigma_of_id, b->val, box_lo, box_n, own_lo, own_hi);
}

void vp_solve_petsc_box_init(vp_petsc_box *box, const vp_solve_box_ctx *ctx)
{
    const vp_grid *g = &ctx->sol->dom.grid;
    memset(box, 0, sizeof *box);
    box->build = box_build, box->links = box_links_set, box->bcs = box_bcs, box->ctx = ctx;
    box->dims[0] = g->nx, box->dims[1] = g->ny, box->dims[2] = g->nz;
}

vp_status vp_solve_links_solved(vp_solution *sol)
{
    vp_fd_system *s = sol->sys;
    if (!s || !s->fine.nlink) return VP_OK;
    vp_mg_level *L = &s->fine;
    /* a voltage electrode's Dirichlet terms on its outer cells (the solve's dg != 0 there) */
    uint8_t *dir = calloc(vp_fd_system_size(s), 1);
    if (!dir) return vp_error_set(VP_ERR_MEM, "solve: out of memory for the edge links");
    for (int e = 0; sol->bc == VP_BC_VOLTAGE && e < sol->n_el; e++)
        for (size_t i = 0; i < sol->el[e].pad.n_outer; i++) dir[sol->el[e].outer_x[i]] = 1;
    for (size_t q = 0; q < L->nlink; q++) {
        const size_t a = L->link_a[q], c = L->link_c[q];
        const int on = isfinite(sol->phi[a]) && isfinite(sol->phi[c]) && !dir[a] && !dir[c];
        L->link_g[q] = on ? s->link_base[q] : 0.0f;
    }
    free(dir);
    return VP_OK;
}
