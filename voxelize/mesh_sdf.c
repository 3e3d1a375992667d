/* A mesh's narrow-band signed distance on the label grid (vp_voxelize.h): the sign from
 * voxelize's own ray parity at every voxel centre (so the field's inside is exactly the voxels
 * the labels give the mesh), the magnitude the exact distance to the nearest triangle, clamped at
 * the band. The triangles are binned into the field's 8^3 blocks by their bounding boxes grown by
 * the band; a block no triangle reaches is one constant (+-band), the others are filled block by
 * block (no two threads write one voxel), each voxel taking the minimum over its block's
 * triangles whose grown box holds it. Every triangle within the band of a voxel is among them, so
 * the minimum is exact there and above the band elsewhere. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_voxelize.h"

/* Smallest magnitude stored: a .vdb keeps the fields in half precision, whose smallest normal
 * number is 2^-14; a centre nearer the surface than that keeps its sign through the file. */
#define SDF_MIN_MM 6.103515625e-05

/* Squared distance from p to triangle abc (Ericson, Real-Time Collision Detection, 5.1.5: the
 * closest point by the Voronoi region of p, in barycentric terms). */
static double tri_dist2(const double *p, const double *a, const double *b, const double *c)
{
    double ab[3], ac[3], ap[3], q[3];
    for (int x = 0; x < 3; x++) ab[x] = b[x] - a[x], ac[x] = c[x] - a[x], ap[x] = p[x] - a[x];
    double d1 = ab[0] * ap[0] + ab[1] * ap[1] + ab[2] * ap[2], d2 = ac[0] * ap[0] + ac[1] * ap[1] + ac[2] * ap[2];
    double v, w;
    if (d1 <= 0 && d2 <= 0) {
        v = 0, w = 0; /* vertex a */
    } else {
        double bp[3], cp[3];
        for (int x = 0; x < 3; x++) bp[x] = p[x] - b[x], cp[x] = p[x] - c[x];
        double d3 = ab[0] * bp[0] + ab[1] * bp[1] + ab[2] * bp[2], d4 = ac[0] * bp[0] + ac[1] * bp[1] + ac[2] * bp[2];
        double d5 = ab[0] * cp[0] + ab[1] * cp[1] + ab[2] * cp[2], d6 = ac[0] * cp[0] + ac[1] * cp[1] + ac[2] * cp[2];
        double vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
        if (d3 >= 0 && d4 <= d3) v = 1, w = 0;                               /* vertex b */
        else if (d6 >= 0 && d5 <= d6) v = 0, w = 1;                          /* vertex c */
        else if (vc <= 0 && d1 >= 0 && d3 <= 0) v = d1 / (d1 - d3), w = 0;   /* edge ab */
        else if (vb <= 0 && d2 >= 0 && d6 <= 0) v = 0, w = d2 / (d2 - d6);   /* edge ac */
        else if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {                 /* edge bc */
            w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
            v = 1 - w;
        } else { /* the face */
            double den = 1 / (va + vb + vc);
            v = vb * den, w = vc * den;
        }
    }
    double s = 0;
    for (int x = 0; x < 3; x++) q[x] = a[x] + v * ab[x] + w * ac[x] - p[x], s += q[x] * q[x];
    return s;
}

/* The voxel range [lo, hi] (clipped to the grid) within band_mm of triangle f's bounding box;
 * 0 when it misses the grid. */
static int tri_range(const vp_mesh *m, int32_t f, const vp_grid *g, double band_mm, int lo[3], int hi[3])
{
    const int32_t *t = m->t + 3 * (size_t)f;
    const int n[3] = {g->nx, g->ny, g->nz};
    for (int a = 0; a < 3; a++) {
        double l = INFINITY, h = -INFINITY;
        for (int q = 0; q < 3; q++) l = fmin(l, m->P[3 * (size_t)t[q] + a]), h = fmax(h, m->P[3 * (size_t)t[q] + a]);
        double il = ceil((l - band_mm - g->origin_mm[a]) / g->spacing_mm[a]);
        double ih = floor((h + band_mm - g->origin_mm[a]) / g->spacing_mm[a]);
        if (il < 0) il = 0;
        if (ih > n[a] - 1) ih = n[a] - 1;
        if (ih < il) return 0;
        lo[a] = (int)il, hi[a] = (int)ih;
    }
    return 1;
}

/* Fills allocated block (bi,bj,bk) of ls from the triangles list[0..nl-1]. */
static void fill_block(const vp_mesh *m, const vp_grid *g, const uint8_t *inside, double band_mm, const int32_t *list,
                       int32_t nl, int bi, int bj, int bk, float *b)
{
    double d2[VP_LS_VOXELS];
    const double cap = band_mm * band_mm;
    for (int q = 0; q < VP_LS_VOXELS; q++) d2[q] = cap;
    const int o[3] = {bi * VP_LS_DIM, bj * VP_LS_DIM, bk * VP_LS_DIM};
    for (int32_t e = 0; e < nl; e++) {
        int lo[3], hi[3];
        tri_range(m, list[e], g, band_mm, lo, hi); /* listed: meets this block */
        for (int a = 0; a < 3; a++) {
            if (lo[a] < o[a]) lo[a] = o[a];
            if (hi[a] > o[a] + VP_LS_DIM - 1) hi[a] = o[a] + VP_LS_DIM - 1;
        }
        const int32_t *t = m->t + 3 * (size_t)list[e];
        const double *A = m->P + 3 * (size_t)t[0], *B = m->P + 3 * (size_t)t[1], *C = m->P + 3 * (size_t)t[2];
        for (int k = lo[2]; k <= hi[2]; k++)
            for (int j = lo[1]; j <= hi[1]; j++)
                for (int i = lo[0]; i <= hi[0]; i++) {
                    double p[3];
                    vp_grid_to_world(g, i, j, k, p);
                    const int q = (i - o[0]) + VP_LS_DIM * ((j - o[1]) + VP_LS_DIM * (k - o[2]));
                    double s = tri_dist2(p, A, B, C);
                    if (s < d2[q]) d2[q] = s;
                }
    }
    /* voxels of the block beyond the grid (its last block along an axis) take the value of the
     * nearest voxel inside it: the parity is known only there */
    const int n[3] = {g->nx, g->ny, g->nz};
    for (int k = 0; k < VP_LS_DIM; k++)
        for (int j = 0; j < VP_LS_DIM; j++)
            for (int i = 0; i < VP_LS_DIM; i++) {
                int c[3] = {o[0] + i, o[1] + j, o[2] + k};
                for (int a = 0; a < 3; a++)
                    if (c[a] > n[a] - 1) c[a] = n[a] - 1;
                const int q = (c[0] - o[0]) + VP_LS_DIM * ((c[1] - o[1]) + VP_LS_DIM * (c[2] - o[2]));
                double d = sqrt(d2[q]);
                if (d < SDF_MIN_MM) d = SDF_MIN_MM;
                b[i + VP_LS_DIM * (j + VP_LS_DIM * k)] = (float)(inside[vp_grid_index(g, c[0], c[1], c[2])] ? -d : d);
            }
}

vp_status vp_mesh_sdf_field(const vp_mesh *m, const vp_grid *g, const uint8_t *inside, vp_geometry *geo, const char *name,
                            int *index)
{
    const double band = geo->band_mm;
    /* the field's box: the mesh's bounds grown by the band, clipped to the grid by the level set
     * (every centre beyond them is outside, even on a grid that cuts the mesh) */
    int lo[3], hi[3];
    for (int a = 0; a < 3; a++) {
        double l = INFINITY, h = -INFINITY;
        for (int32_t v = 0; v < m->np; v++) l = fmin(l, m->P[3 * (size_t)v + a]), h = fmax(h, m->P[3 * (size_t)v + a]);
        l = floor((l - band - g->origin_mm[a]) / g->spacing_mm[a]), h = ceil((h + band - g->origin_mm[a]) / g->spacing_mm[a]);
        lo[a] = l < -1 ? -1 : l > INT32_MAX - 1 ? INT32_MAX - 1 : (int)l;
        hi[a] = h < -1 ? -1 : h > INT32_MAX - 1 ? INT32_MAX - 1 : (int)h;
    }
    int fi;
    vp_status st = vp_geometry_add_field(geo, name, lo, hi, (float)band, &fi);
    if (st) return st;
    vp_levelset *ls = &geo->field[fi].ls;
    const size_t nb = (size_t)ls->bn[0] * ls->bn[1] * ls->bn[2];
    int32_t *cnt = calloc(nb + 1, sizeof *cnt), *list = NULL;
    if (!cnt) return vp_error_set(VP_ERR_MEM, "voxelize: out of memory for the level set of %s", name);
    /* two passes over the triangles: count per block, then fill (cnt[t] ends as block t's end) */
    for (int pass = 0; pass < 2; pass++) {
        for (int32_t f = 0; f < m->nt; f++) {
            int l[3], h[3];
            if (!tri_range(m, f, g, band, l, h)) continue;
            for (int bk = l[2] >> VP_LS_LOG2; bk <= h[2] >> VP_LS_LOG2; bk++)
                for (int bj = l[1] >> VP_LS_LOG2; bj <= h[1] >> VP_LS_LOG2; bj++)
                    for (int bi = l[0] >> VP_LS_LOG2; bi <= h[0] >> VP_LS_LOG2; bi++) {
                        size_t t = (size_t)(bi - ls->blo[0]) +
                                   (size_t)ls->bn[0] * ((size_t)(bj - ls->blo[1]) + (size_t)ls->bn[1] * (bk - ls->blo[2]));
                        if (pass == 0) cnt[t + 1]++;
                        else list[cnt[t]++] = f;
                    }
        }
        if (pass == 0) {
            for (size_t t = 0; t < nb; t++) cnt[t + 1] += cnt[t];
            if (!(list = malloc(sizeof *list * (size_t)(cnt[nb] ? cnt[nb] : 1)))) {
                free(cnt);
                return vp_error_set(VP_ERR_MEM, "voxelize: out of memory for the level set of %s", name);
            }
        }
    }
    for (size_t t = nb; t > 0; t--) cnt[t] = cnt[t - 1];
    cnt[0] = 0;
    /* allocate the reached blocks in one array (the pool is not thread-safe), the others are
     * constants: no triangle within the band of any of their voxels, so one parity holds in the
     * whole block (two neighbours of different parity lie within a voxel of the surface) */
    size_t nalloc = 0;
    for (size_t t = 0; t < nb; t++) nalloc += cnt[t + 1] > cnt[t];
    st = vp_levelset_reserve(ls, nalloc);
    for (size_t t = 0; t < nb && !st; t++) {
        int bi = ls->blo[0] + (int)(t % (size_t)ls->bn[0]);
        int bj = ls->blo[1] + (int)((t / (size_t)ls->bn[0]) % (size_t)ls->bn[1]);
        int bk = ls->blo[2] + (int)(t / ((size_t)ls->bn[0] * ls->bn[1]));
        if (cnt[t + 1] > cnt[t]) {
            if (!vp_levelset_alloc_block(ls, bi, bj, bk)) st = vp_error_set(VP_ERR_MEM, "voxelize: out of memory for %s", name);
        } else
            ls->cval[t] = inside[vp_grid_index(g, bi * VP_LS_DIM, bj * VP_LS_DIM, bk * VP_LS_DIM)] ? (float)-band : (float)band;
    }
#pragma omp parallel for schedule(dynamic, 1)
    for (size_t t = 0; t < nb; t++) {
        if (st || cnt[t + 1] == cnt[t]) continue;
        int bi = ls->blo[0] + (int)(t % (size_t)ls->bn[0]);
        int bj = ls->blo[1] + (int)((t / (size_t)ls->bn[0]) % (size_t)ls->bn[1]);
        int bk = ls->blo[2] + (int)(t / ((size_t)ls->bn[0] * ls->bn[1]));
        fill_block(m, g, inside, band, list + cnt[t], cnt[t + 1] - cnt[t], bi, bj, bk,
                   ls->val + (size_t)ls->idx[t] * VP_LS_VOXELS);
    }
    free(cnt), free(list);
    if (!st) *index = fi;
    return st;
}
