/* The solve domain: the label volume cropped to its body's bounding box and grown by a margin of
 * air cells that holds the pads, so that memory and time go to the body, not to the air around. */
#include "vp_electrode.h"

#include <stdlib.h>
#include <string.h>

#include "vp_fd_system.h"

/* The domain's cells taken from the volume's own arrays: every cell of the grown box lies in the
 * volume (off >= 0, off + n <= the volume's dims), so a domain cell's index is at most its
 * volume cell's, and rows moved in storage order overwrite only cells already moved or beyond
 * the body (serial: a later row's destination may cover an earlier row's source). The cells
 * the copy leaves air (beyond the body's box) are cleared: a volume's regions may hold ids
 * there. */
static void crop_in_place(uint16_t *a, const vp_grid *g, const vp_domain *d, int margin, const int lo[3], const int hi[3])
{
    const vp_grid *dg = &d->grid;
    const int bx = hi[0] - lo[0] + 1;
    for (int k = 0; k < dg->nz; k++)
        for (int j = 0; j < dg->ny; j++) {
            uint16_t *dst = a + vp_grid_index(dg, 0, j, k);
            const int sj = j + d->off[1], sk = k + d->off[2];
            if (sj < lo[1] || sj > hi[1] || sk < lo[2] || sk > hi[2]) {
                memset(dst, 0, (size_t)dg->nx * sizeof *dst);
                continue;
            }
            memmove(dst + margin, a + vp_grid_index(g, lo[0], sj, sk), (size_t)bx * sizeof *dst);
            memset(dst, 0, (size_t)margin * sizeof *dst);
            memset(dst + margin + bx, 0, (size_t)(dg->nx - margin - bx) * sizeof *dst);
        }
}

/* The array of n cells in a block that held more: its tail back to the heap (a shrink in place) */
static uint16_t *shrink(uint16_t *a, size_t n)
{
    uint16_t *r = realloc(a, n * sizeof *a);
    return r ? r : a;
}

vp_status vp_domain_grid(const vp_grid *g, const int lo[3], const int hi[3], int margin, vp_domain *d)
{
    if (hi[0] < 0 || hi[0] < lo[0]) return vp_error_set(VP_ERR_ARG, "the label volume has no body (every voxel is 0)");
    int n[3];
    for (int a = 0; a < 3; a++) {
        d->off[a] = lo[a] - margin;
        n[a] = hi[a] - lo[a] + 1 + 2 * margin;
    }
    d->grid.nx = n[0], d->grid.ny = n[1], d->grid.nz = n[2];
    for (int a = 0; a < 3; a++) {
        d->grid.spacing_mm[a] = g->spacing_mm[a];
        d->grid.origin_mm[a] = g->origin_mm[a] + d->off[a] * g->spacing_mm[a];
    }
    return VP_OK;
}

static vp_status domain_build(const vp_labels *v, vp_labels *take, int margin, uint16_t pad_id, vp_domain *d)
{
    memset(d, 0, sizeof *d);
    const vp_grid *g = &v->grid;
    int lo[3] = {g->nx, g->ny, g->nz}, hi[3] = {-1, -1, -1};
#pragma omp parallel for schedule(dynamic, 4) reduction(min : lo[ : 3]) reduction(max : hi[ : 3])
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++) {
            const uint16_t *row = v->labels + vp_grid_index(g, 0, j, k);
            for (int i = 0; i < g->nx; i++)
                if (row[i]) {
                    if (i < lo[0]) lo[0] = i;
                    if (i > hi[0]) hi[0] = i;
                    if (j < lo[1]) lo[1] = j;
                    if (j > hi[1]) hi[1] = j;
                    if (k < lo[2]) lo[2] = k;
                    if (k > hi[2]) hi[2] = k;
                }
        }
    vp_status st = vp_domain_grid(g, lo, hi, margin, d);
    if (st) return st;
    const int n[3] = {d->grid.nx, d->grid.ny, d->grid.nz};
    size_t nc = vp_grid_count(&d->grid);
    d->pad_id = pad_id;
    const int dims[3] = {g->nx, g->ny, g->nz};
    int inside = take != NULL;
    for (int a = 0; a < 3; a++) inside &= d->off[a] >= 0 && d->off[a] + n[a] <= dims[a];
    if (inside) {
        if (!(d->owner = vp_calloc_huge(nc, 1))) return vp_error_set(VP_ERR_MEM, "solve domain: cannot allocate %zu cells", nc);
        crop_in_place(take->labels, g, d, margin, lo, hi);
        d->labels = shrink(take->labels, nc), take->labels = NULL;
        if (take->regions) {
            crop_in_place(take->regions, g, d, margin, lo, hi);
            d->regions = shrink(take->regions, nc), take->regions = NULL;
        }
        return VP_OK;
    }
    d->labels = vp_calloc_huge(nc, sizeof(uint16_t));
    d->owner = vp_calloc_huge(nc, 1);
    if (v->regions) d->regions = vp_calloc_huge(nc, sizeof(uint16_t));
    if (!d->labels || !d->owner || (v->regions && !d->regions)) {
        vp_domain_free(d);
        return vp_error_set(VP_ERR_MEM, "solve domain: cannot allocate %zu cells", nc);
    }
    /* rows of the body box copy straight across; the margin stays air */
    int bx = hi[0] - lo[0] + 1;
#pragma omp parallel for collapse(2) schedule(dynamic, 64)
    for (int k = lo[2]; k <= hi[2]; k++)
        for (int j = lo[1]; j <= hi[1]; j++) {
            size_t src = vp_grid_index(g, lo[0], j, k);
            size_t dst = vp_grid_index(&d->grid, margin, j - d->off[1], k - d->off[2]);
            memcpy(d->labels + dst, v->labels + src, (size_t)bx * sizeof(uint16_t));
            if (d->regions) memcpy(d->regions + dst, v->regions + src, (size_t)bx * sizeof(uint16_t));
        }
    return VP_OK;
}

vp_status vp_domain_build(const vp_labels *v, int margin, uint16_t pad_id, vp_domain *d)
{
    return domain_build(v, NULL, margin, pad_id, d);
}

vp_status vp_domain_build_taking(vp_labels *v, int margin, uint16_t pad_id, vp_domain *d)
{
    return domain_build(v, v, margin, pad_id, d);
}

void vp_domain_free(vp_domain *d)
{
    free(d->labels);
    free(d->regions);
    free(d->owner);
    memset(d, 0, sizeof *d);
}
