/* The domain's box of conducting cells and its planes' conducting cells, which the PETSc backend
 * decomposes (solve_box.h). */
#include "solve_box.h"

#include <stdlib.h>
#include <string.h>

#include "vp_mg.h"

/* planes[a][i]: the conducting cells of plane lo[a] + i of the box along axis a (NULL without
 * memory). */
static void conducting_planes(const vp_solution *sol, const float *sigma_of_id, const int lo[3], const int hi[3],
                              size_t *planes[3])
{
    const vp_grid *g = &sol->dom.grid;
    for (int a = 0; a < 3; a++) planes[a] = calloc((size_t)(hi[a] - lo[a] + 1), sizeof *planes[a]);
    if (!planes[0] || !planes[1] || !planes[2]) {
        for (int a = 0; a < 3; a++) free(planes[a]), planes[a] = NULL;
        return;
    }
    for (int k = lo[2]; k <= hi[2]; k++)
        for (int j = lo[1]; j <= hi[1]; j++) {
            const uint16_t *row = sol->dom.labels + vp_grid_index(g, 0, j, k);
            size_t n = 0;
            for (int i = lo[0]; i <= hi[0]; i++)
                if (sigma_of_id[row[i]] > 0) planes[0][i - lo[0]]++, n++;
            planes[1][j - lo[1]] += n, planes[2][k - lo[2]] += n;
        }
}

void vp_solve_conducting_box(const vp_solution *sol, const float *sigma_of_id, int lo[3], int hi[3], size_t *planes[3])
{
    const vp_grid *g = &sol->dom.grid;
    int l0 = g->nx, l1 = g->ny, l2 = g->nz, h0 = -1, h1 = -1, h2 = -1;
#pragma omp parallel for schedule(static) reduction(min : l0, l1, l2) reduction(max : h0, h1, h2)
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++) {
            const uint16_t *row = sol->dom.labels + vp_grid_index(g, 0, j, k);
            int i0 = -1, i1 = -1;
            for (int i = 0; i < g->nx; i++)
                if (sigma_of_id[row[i]] > 0) i1 = i, i0 = i0 < 0 ? i : i0;
            if (i0 < 0) continue;
            if (i0 < l0) l0 = i0;
            if (i1 > h0) h0 = i1;
            if (j < l1) l1 = j;
            if (j > h1) h1 = j;
            if (k < l2) l2 = k;
            if (k > h2) h2 = k;
        }
    lo[0] = l0, lo[1] = l1, lo[2] = l2, hi[0] = h0, hi[1] = h1, hi[2] = h2;
    if (planes) conducting_planes(sol, sigma_of_id, lo, hi, planes);
}

uint64_t vp_solve_sigma_key(const float *sigma_of_id, vp_face_scheme scheme)
{
    uint64_t h = 1469598103934665603ull ^ (uint64_t)scheme;
    for (int i = 0; i < 65536; i++) {
        uint32_t u;
        memcpy(&u, &sigma_of_id[i], 4);
        h = (h ^ u) * 1099511628211ull;
    }
    return h;
}

void vp_solve_box_regrid(vp_fd_system *s, const int lo[3], const int dims[3])
{
    /* a system's queries map its caller's cells through nfull and its crop lo alone */
    for (int a = 0; a < 3; a++) s->nfull[a] = dims[a], s->lo[a] += lo[a];
}
