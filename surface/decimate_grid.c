/* The decimator's face grid: a hash table of cells (open addressing, at most half full), each
 * holding the live faces whose boxes (rounded outwards to float) meet it, with those boxes beside
 * the ids. The crossing query (decimate_query.c) reads it; a collapse moves its star's faces in it. */
#include <stdlib.h>
#include <string.h>

#include "decimate_internal.h"

clist *vp_dec_cells_new(size_t cap)
{
    clist *c = calloc(cap, sizeof(clist));
    for (size_t i = 0; c && i < cap; i++) c[i].key = UINT64_MAX;
    return c;
}

/* Doubles the cell table. It starts small: sized for the worst case (4 slots per face), the table
 * would be mostly empty, hundreds of MB for a large mesh, and each lookup a cache and TLB miss. */
static int grid_grow(dctx *D)
{
    size_t cap = 2 * D->ccap;
    clist *c = vp_dec_cells_new(cap);
    if (!c) return -1;
    for (size_t i = 0; i < D->ccap; i++)
        if (D->cell[i].key != UINT64_MAX) c[cell_slot(c, cap, D->cell[i].key)] = D->cell[i];
    free(D->cell);
    D->cell = c, D->ccap = cap;
    return 0;
}

/* Entry i of l replaced by the last one. */
static void cl_take(clist *l, int32_t i)
{
    int32_t last = --l->n, *lf = cl_face(l);
    for (int a = 0; a < 6; a++) l->b[(size_t)a * (size_t)l->cap + (size_t)i] = l->b[(size_t)a * (size_t)l->cap + (size_t)last];
    lf[i] = lf[last];
}

static int cl_grow(clist *l)
{
    int32_t cap = l->cap ? 2 * l->cap : 8;
    float *b = malloc(sizeof(float) * 7 * (size_t)cap);
    if (!b) return -1;
    for (int a = 0; a < 7 && l->b; a++) memcpy(b + (size_t)a * (size_t)cap, l->b + (size_t)a * (size_t)l->cap, sizeof(float) * (size_t)l->n);
    free(l->b);
    l->b = b, l->cap = cap;
    return 0;
}

/* Puts face f (box b, cells c0..c1) into its cells. */
int vp_dec_grid_put(dctx *D, int32_t f, const float b[6], const int64_t c0[3], const int64_t c1[3])
{
    const int32_t entry = c0[0] == c1[0] && c0[1] == c1[1] && c0[2] == c1[2] ? f : ~f;
    for (int64_t z = c0[2]; z <= c1[2]; z++)
        for (int64_t y = c0[1]; y <= c1[1]; y++)
            for (int64_t x = c0[0]; x <= c1[0]; x++) {
                if (2 * (D->cells_used + 1) > D->ccap && grid_grow(D)) return -1;
                clist *l = cell_get(D, cell_key(x, y, z), 1);
                if (!l->cap) D->cells_used++;
                /* f is in no cell now (added once, or taken out by vp_dec_grid_edit before it changed), and
                 * no dead face is in any: its faces leave the grid when a collapse kills them */
                if (l->n == l->cap && cl_grow(l)) return -1;
                int32_t at = l->n++;
                cl_face(l)[at] = entry;
                for (int a = 0; a < 6; a++) l->b[(size_t)a * (size_t)l->cap + (size_t)at] = b[a];
            }
    return 0;
}

int vp_dec_grid_add(dctx *D, int32_t f)
{
    int64_t c0[3], c1[3];
    float b[6];
    face_cells(D, f, b, c0, c1);
    return vp_dec_grid_put(D, f, b, c0, c1);
}

/* Face f's entries in the cells c0..c1 (those of its box when it entered them): taken out when b is
 * NULL, so that the cell lists hold no stale or dead faces for the crossing queries to scan, else given
 * the box b in place (a face that a collapse changed within the same cells, so its entry stays). */
void vp_dec_grid_edit(dctx *D, int32_t f, const int64_t c0[3], const int64_t c1[3], const float *b)
{
    const int32_t entry = c0[0] == c1[0] && c0[1] == c1[1] && c0[2] == c1[2] ? f : ~f;
    for (int64_t z = c0[2]; z <= c1[2]; z++)
        for (int64_t y = c0[1]; y <= c1[1]; y++)
            for (int64_t x = c0[0]; x <= c1[0]; x++) {
                clist *l = cell_get(D, cell_key(x, y, z), 0);
                const int32_t *lf = l && l->b ? cl_face(l) : NULL;
                for (int32_t i = 0; lf && i < l->n; i++)
                    if (lf[i] == entry) {
                        if (!b) cl_take(l, i);
                        else
                            for (int a = 0; a < 6; a++) l->b[(size_t)a * (size_t)l->cap + (size_t)i] = b[a];
                        break;
                    }
            }
}

/* Re-buckets the live faces with cell size h (faces grow as the mesh coarsens). */
static int grid_rebuild(dctx *D, double h)
{
    for (size_t i = 0; i < D->ccap; i++)
        free(D->cell[i].b), D->cell[i] = (clist){UINT64_MAX, NULL, 0, 0};
    D->cells_used = 0;
    D->h = h, D->ih = 1 / h;
    for (int32_t f = 0; f < D->m->nt; f++)
        if (!D->dead_f[f] && vp_dec_grid_add(D, f)) return -1;
    return 0;
}

/* Re-buckets the face grid when the faces have grown (a query's answer does not depend on it). */
vp_status vp_dec_grid_keep(dctx *D)
{
    if (D->alive >= D->next_rebuild) return VP_OK;
    D->next_rebuild = D->alive / 4;
    return grid_rebuild(D, 2 * D->h) ? vp_error_set(VP_ERR_MEM, "decimate: out of memory (face grid)") : VP_OK;
}

