/* Mesh voxelization by scanline parity: each row of voxel centres along x is a ray; the faces
 * whose (y,z) projection covers the row's point are found through a 2D bin grid, their crossing
 * x sorted, and a centre is inside when an odd number of crossings lie before it. Points on a
 * projected edge or node are decided by perturbing the point by (eps, eps^2) in (y,z)
 * (simulation of simplicity, Edelsbrunner & Muecke 1990), so a closed mesh is crossed an
 * even number of times by every row, whatever its alignment with the grid. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_vec3.h"
#include "vp_voxelize.h"

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

vp_status vp_mesh_open_edges(const vp_mesh *m, int64_t *boundary, int64_t *nonmanifold)
{
    size_t n = 3 * (size_t)m->nt;
    uint64_t *k = malloc(sizeof(uint64_t) * (n ? n : 1));
    if (!k) return vp_error_set(VP_ERR_MEM, "voxelize: out of memory");
    for (size_t h = 0; h < n; h++) {
        uint32_t a = (uint32_t)m->t[h], b = (uint32_t)m->t[3 * (h / 3) + (h % 3 + 1) % 3];
        k[h] = a < b ? ((uint64_t)a << 32) | b : ((uint64_t)b << 32) | a;
    }
    qsort(k, n, sizeof(uint64_t), cmp_u64);
    *boundary = *nonmanifold = 0;
    for (size_t i = 0; i < n;) {
        size_t j = i;
        while (j < n && k[j] == k[i]) j++;
        if (j - i == 1) (*boundary)++;
        else if (j - i > 2) (*nonmanifold)++;
        i = j;
    }
    free(k);
    return VP_OK;
}

/* Sign of the 2D edge function of (a -> b) at p, with p perturbed by (eps, eps^2). */
static int edge_sign(const double *a, const double *b, double py, double pz)
{
    double dy = b[1] - a[1], dz = b[2] - a[2];
    double w = dy * (pz - a[2]) - dz * (py - a[1]);
    if (w > 0) return 1;
    if (w < 0) return -1;
    /* d/d(eps) of dy*(pz+eps^2) - dz*(py+eps): -dz first, then dy */
    if (dz != 0) return dz < 0 ? 1 : -1;
    if (dy != 0) return dy > 0 ? 1 : -1;
    return 0;
}

vp_status vp_mesh_inside_mask(const vp_mesh *m, const vp_grid *g, uint8_t *mask, const char *what)
{
    int64_t nb, nm;
    vp_status s = vp_mesh_open_edges(m, &nb, &nm);
    if (s) return s;
    if (nb || nm)
        return vp_error_set(VP_ERR_FORMAT,
                            "%s: mesh is not closed (%lld boundary and %lld non-manifold edges); heal it first "
                            "(voxphantom voxelize --heal)",
                            what, (long long)nb, (long long)nm);
    memset(mask, 0, vp_grid_count(g));
    /* bin faces by the (j, k) rows their projection may cover */
    int ny = g->ny, nz = g->nz;
    size_t nrows = (size_t)ny * (size_t)nz;
    int32_t *cnt = calloc(nrows + 1, sizeof(int32_t));
    if (!cnt) return vp_error_set(VP_ERR_MEM, "voxelize: out of memory");
    int pass;
    int32_t *list = NULL;
    for (pass = 0; pass < 2; pass++) {
        for (int32_t f = 0; f < m->nt; f++) {
            const int32_t *t = m->t + 3 * (size_t)f;
            double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
            for (int q = 0; q < 3; q++)
                for (int a = 0; a < 2; a++) {
                    double v = (m->P[3 * (size_t)t[q] + 1 + a] - g->origin_mm[1 + a]) / g->spacing_mm[1 + a];
                    lo[a] = fmin(lo[a], v), hi[a] = fmax(hi[a], v);
                }
            int j0 = (int)ceil(lo[0]), j1 = (int)floor(hi[0]), k0 = (int)ceil(lo[1]), k1 = (int)floor(hi[1]);
            if (j0 < 0) j0 = 0;
            if (k0 < 0) k0 = 0;
            if (j1 >= ny) j1 = ny - 1;
            if (k1 >= nz) k1 = nz - 1;
            for (int k = k0; k <= k1; k++)
                for (int j = j0; j <= j1; j++) {
                    size_t r = (size_t)k * ny + j;
                    if (pass == 0) cnt[r + 1]++;
                    else list[cnt[r]++] = f;
                }
        }
        if (pass == 0) {
            for (size_t r = 0; r < nrows; r++) cnt[r + 1] += cnt[r];
            list = malloc(sizeof(int32_t) * (size_t)(cnt[nrows] ? cnt[nrows] : 1));
            if (!list) {
                free(cnt);
                return vp_error_set(VP_ERR_MEM, "voxelize: out of memory");
            }
        }
    }
    /* after the fill pass cnt[r] is the end of row r: shift back to starts */
    for (size_t r = nrows; r > 0; r--) cnt[r] = cnt[r - 1];
    cnt[0] = 0;
    int bad = 0;
#pragma omp parallel
    {
        size_t cap = 64;
        double *xs = malloc(sizeof(double) * cap);
#pragma omp for schedule(dynamic, 16)
        for (size_t r = 0; r < nrows; r++) {
            if (!xs) continue;
            int j = (int)(r % (size_t)ny), k = (int)(r / (size_t)ny);
            double py = g->origin_mm[1] + j * g->spacing_mm[1], pz = g->origin_mm[2] + k * g->spacing_mm[2];
            size_t nx = 0;
            for (int32_t q = cnt[r]; q < cnt[r + 1]; q++) {
                const int32_t *t = m->t + 3 * (size_t)list[q];
                const double *A = m->P + 3 * (size_t)t[0], *B = m->P + 3 * (size_t)t[1], *C = m->P + 3 * (size_t)t[2];
                double area = (B[1] - A[1]) * (C[2] - A[2]) - (B[2] - A[2]) * (C[1] - A[1]);
                if (area == 0) continue; /* parallel to the row */
                int s0 = edge_sign(A, B, py, pz), s1 = edge_sign(B, C, py, pz), s2 = edge_sign(C, A, py, pz);
                if (!(s0 == s1 && s1 == s2 && s0 != 0)) continue;
                /* x where the row meets the face's plane */
                double n[3];
                vp_v3_normal(A, B, C, n);
                double x = A[0] - (n[1] * (py - A[1]) + n[2] * (pz - A[2])) / n[0];
                if (nx == cap) {
                    double *nxs = realloc(xs, sizeof(double) * cap * 2);
                    if (!nxs) {
                        bad = 1;
                        break;
                    }
                    xs = nxs, cap *= 2;
                }
                xs[nx++] = x;
            }
            /* insertion sort: rows cross a surface a few times */
            for (size_t a = 1; a < nx; a++) {
                double x = xs[a];
                size_t b = a;
                while (b > 0 && xs[b - 1] > x) xs[b] = xs[b - 1], b--;
                xs[b] = x;
            }
            if (nx & 1) bad = 1;
            uint8_t *row = mask + vp_grid_index(g, 0, j, k);
            for (size_t a = 0; a + 1 < nx; a += 2) {
                double i0 = (xs[a] - g->origin_mm[0]) / g->spacing_mm[0];
                double i1 = (xs[a + 1] - g->origin_mm[0]) / g->spacing_mm[0];
                int ia = (int)ceil(i0), ib = (int)floor(i1);
                if (ib >= i1) ib--; /* centres exactly on the surface count as outside */
                if (ia < 0) ia = 0;
                if (ib >= g->nx) ib = g->nx - 1;
                for (int i = ia; i <= ib; i++) row[i] = 1;
            }
        }
        free(xs);
    }
    free(cnt), free(list);
    if (bad) return vp_error_set(VP_ERR_NUMERIC, "%s: inconsistent ray parity (is the mesh self-intersecting?)", what);
    return VP_OK;
}

/* One field "NAME" per mesh (its tissue name, numbered from the second mesh of one name on). */
static void field_name(const vp_vox_input *in, int i, char *out, size_t cap)
{
    const char *base = in[i].name && in[i].name[0] ? in[i].name : "mesh";
    int same = 0;
    for (int q = 0; q < i; q++) same += strcmp(in[q].name && in[q].name[0] ? in[q].name : "mesh", base) == 0;
    char num[16] = "";
    if (same) snprintf(num, sizeof num, "_%d", same + 1);
    snprintf(out, cap, "%.*s%s", (int)(cap - 1 - strlen(num)), base, num);
}

vp_status vp_voxelize_meshes_geometry(const vp_vox_input *in, int n, const vp_grid *g, uint16_t *labels, vp_geometry **geo)
{
    if (geo) *geo = NULL;
    if (geo && n > VP_GEOM_MAX_FIELDS)
        return vp_error_set(VP_ERR_ARG, "voxelize: %d meshes, but a geometry holds at most %d level sets", n, VP_GEOM_MAX_FIELDS);
    size_t nv = vp_grid_count(g);
    uint8_t *mask = malloc(nv);
    int *order = malloc(sizeof(int) * (size_t)(n ? n : 1)), *field = malloc(sizeof(int) * (size_t)(n ? n : 1));
    double *vol = malloc(sizeof(double) * (size_t)(n ? n : 1));
    vp_geometry *G = geo ? calloc(1, sizeof *G) : NULL;
    if (!mask || !order || !field || !vol || (geo && !G)) {
        free(mask), free(order), free(field), free(vol), free(G);
        return vp_error_set(VP_ERR_MEM, "voxelize: out of memory");
    }
    for (int i = 0; i < n; i++) {
        const vp_mesh *m = in[i].mesh;
        double v = 0;
        for (int32_t f = 0; f < m->nt; f++) {
            const double *a = m->P + 3 * (size_t)m->t[3 * f], *b = m->P + 3 * (size_t)m->t[3 * f + 1],
                         *c = m->P + 3 * (size_t)m->t[3 * f + 2];
            v += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
        }
        vol[i] = fabs(v / 6), order[i] = i;
    }
    /* paint lowest priority first, and at equal priority the larger volume first */
    for (int a = 1; a < n; a++) {
        int x = order[a], b = a;
        while (b > 0) {
            int y = order[b - 1];
            int later = in[y].priority > in[x].priority || (in[y].priority == in[x].priority && vol[y] < vol[x]);
            if (!later) break;
            order[b] = y, b--;
        }
        order[b] = x;
    }
    memset(labels, 0, nv * sizeof(uint16_t));
    vp_status s = VP_OK;
    if (G) {
        /* the band of the phantoms (voxelize/phantom_sphere.c): the face code reads the fields
         * at the 3 x 3 x 2 voxels around a face, all within 2 voxels of a surface it meets */
        const int dims[3] = {g->nx, g->ny, g->nz};
        double h = fmax(g->spacing_mm[0], fmax(g->spacing_mm[1], g->spacing_mm[2]));
        s = vp_geometry_init(G, dims, 2.0 * h);
    }
    for (int q = 0; q < n && !s; q++) {
        const vp_vox_input *e = &in[order[q]];
        s = vp_mesh_inside_mask(e->mesh, g, mask, e->what);
        for (size_t i = 0; !s && i < nv; i++)
            if (mask[i]) labels[i] = e->id;
        if (!s && G) {
            char name[VP_NAME_MAX];
            field_name(in, order[q], name, sizeof name);
            s = vp_mesh_sdf_field(e->mesh, g, mask, G, name, &field[order[q]]);
        }
    }
    /* the rules in the reverse of the painting order: the first mesh holding a point is the
     * one painted last there, so the geometry's tissue at every centre is the label */
    for (int q = n - 1; q >= 0 && !s && G; q--) {
        vp_geom_cond c = {(uint8_t)field[order[q]], 0, 0.0f};
        s = vp_geometry_add_rule(G, in[order[q]].id, 1, &c);
    }
    if (!s && G) s = vp_geometry_finish(G, NULL);
    if (G && s) vp_geometry_free(G), free(G);
    else if (G) *geo = G;
    free(mask), free(order), free(field), free(vol);
    return s;
}

vp_status vp_voxelize_meshes(const vp_vox_input *in, int n, const vp_grid *g, uint16_t *labels)
{
    return vp_voxelize_meshes_geometry(in, n, g, labels, NULL);
}

vp_status vp_voxelize_grid_for(const vp_mesh *const *ms, int n, double res, vp_grid *g)
{
    if (!(res > 0) || !isfinite(res)) return vp_error_set(VP_ERR_ARG, "voxelize: --res %g must be positive", res);
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int i = 0; i < n; i++)
        for (int32_t v = 0; v < ms[i]->np; v++)
            for (int a = 0; a < 3; a++) lo[a] = fmin(lo[a], ms[i]->P[3 * v + a]), hi[a] = fmax(hi[a], ms[i]->P[3 * v + a]);
    int dims[3];
    for (int a = 0; a < 3; a++) {
        if (!(hi[a] >= lo[a])) return vp_error_set(VP_ERR_ARG, "voxelize: no mesh nodes");
        double k0 = floor(lo[a] / res - 0.5) - 1, k1 = ceil(hi[a] / res - 0.5) + 1;
        if (k1 - k0 + 1 > 100000) return vp_error_set(VP_ERR_MEM, "voxelize: %g mm voxels give too large a grid", res);
        dims[a] = (int)(k1 - k0 + 1);
        g->origin_mm[a] = (k0 + 0.5) * res;
        g->spacing_mm[a] = res;
    }
    g->nx = dims[0], g->ny = dims[1], g->nz = dims[2];
    return VP_OK;
}
