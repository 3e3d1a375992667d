/* `bench_mesh_sdf RES_MM MESH...`: each mesh's level set as voxelize writes it
 * (vp_mesh_sdf_field: exact distance within 2 voxels, sign from the ray parity) against
 * OpenVDB's tools::meshToUnsignedDistanceField (udf_bridge.h) on the same grid and band: CPU
 * seconds of each (all cores: OpenMP and TBB), the largest difference of |value| over the voxels
 * both hold, the voxels within our band that OpenVDB leaves inactive, and at up to 300 voxels
 * where the two differ by more than 0.01 mm the distance by brute force over every triangle
 * (projection onto the plane, else the nearest edge: written for this bench). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "udf_bridge.h"
#include "vp_mesh_io.h"
#include "vp_voxelize.h"

static double cpu_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static double seg_dist2(const double *p, const double *a, const double *b)
{
    double t = 0, l = 0, s = 0;
    for (int x = 0; x < 3; x++) t += (b[x] - a[x]) * (p[x] - a[x]), l += (b[x] - a[x]) * (b[x] - a[x]);
    t = l > 0 ? fmin(1, fmax(0, t / l)) : 0;
    for (int x = 0; x < 3; x++) s += (a[x] + t * (b[x] - a[x]) - p[x]) * (a[x] + t * (b[x] - a[x]) - p[x]);
    return s;
}

static double brute_dist(const vp_mesh *m, const double *p)
{
    double best = INFINITY;
    for (int32_t f = 0; f < m->nt; f++) {
        const double *V[3] = {m->P + 3 * (size_t)m->t[3 * f], m->P + 3 * (size_t)m->t[3 * f + 1],
                              m->P + 3 * (size_t)m->t[3 * f + 2]};
        double u[3], v[3], n[3], q[3];
        for (int x = 0; x < 3; x++) u[x] = V[1][x] - V[0][x], v[x] = V[2][x] - V[0][x];
        n[0] = u[1] * v[2] - u[2] * v[1], n[1] = u[2] * v[0] - u[0] * v[2], n[2] = u[0] * v[1] - u[1] * v[0];
        double nn = n[0] * n[0] + n[1] * n[1] + n[2] * n[2], d = 0;
        for (int x = 0; x < 3; x++) d += (p[x] - V[0][x]) * n[x];
        d /= nn;
        for (int x = 0; x < 3; x++) q[x] = p[x] - d * n[x];
        int in = 1;
        for (int e = 0; e < 3; e++) { /* q on the inner side of every edge */
            const double *a = V[e], *b = V[(e + 1) % 3];
            double w[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, z[3] = {q[0] - a[0], q[1] - a[1], q[2] - a[2]};
            double c[3] = {w[1] * z[2] - w[2] * z[1], w[2] * z[0] - w[0] * z[2], w[0] * z[1] - w[1] * z[0]};
            in &= c[0] * n[0] + c[1] * n[1] + c[2] * n[2] >= 0;
        }
        double s = in ? d * d * nn : fmin(seg_dist2(p, V[0], V[1]), fmin(seg_dist2(p, V[1], V[2]), seg_dist2(p, V[2], V[0])));
        best = fmin(best, s);
    }
    return sqrt(best);
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: %s RES_MM MESH...\n", argv[0]);
        return 2;
    }
    const double res = atof(argv[1]);
    const int n = argc - 2;
    vp_mesh *ms = calloc((size_t)n, sizeof *ms);
    const vp_mesh **mp = calloc((size_t)n, sizeof *mp);
    for (int i = 0; i < n; i++) {
        if (vp_mesh_read(argv[2 + i], &ms[i])) {
            fprintf(stderr, "%s\n", vp_error_message());
            return 1;
        }
        mp[i] = &ms[i];
    }
    vp_grid g;
    if (vp_voxelize_grid_for(mp, n, res, &g)) return 1;
    const size_t nv = vp_grid_count(&g);
    uint8_t *mask = malloc(nv);
    float *udf = malloc(nv * sizeof *udf);
    double t_ours = 0, t_vdb = 0, worst = 0, e_ours = 0, e_vdb = 0;
    size_t both = 0, missing = 0;
    int nbrute = 0;
    for (int i = 0; i < n; i++) {
        vp_geometry geo;
        const int dims[3] = {g.nx, g.ny, g.nz};
        int fi;
        double c0 = cpu_now(), tv = 0;
        if (vp_mesh_inside_mask(&ms[i], &g, mask, argv[2 + i]) || vp_geometry_init(&geo, dims, 2 * res)) return 1;
        c0 = cpu_now();
        if (vp_mesh_sdf_field(&ms[i], &g, mask, &geo, "m", &fi)) return 1;
        t_ours += cpu_now() - c0;
        if (bench_udf_openvdb(&ms[i], &g, 2.0f, udf, &tv)) return 1;
        t_vdb += tv;
        for (int k = 0; k < g.nz; k++)
            for (int j = 0; j < g.ny; j++)
                for (int x = 0; x < g.nx; x++) {
                    const float ours = fabsf(vp_levelset_get(&geo.field[fi].ls, x, j, k)), v = udf[vp_grid_index(&g, x, j, k)];
                    if (ours >= 0.999 * geo.band_mm) continue; /* beyond our band (clamped) */
                    if (isnan(v)) {
                        missing++;
                        continue;
                    }
                    both++;
                    worst = fmax(worst, fabs(v - ours));
                    if (fabs(v - ours) > 0.01 && nbrute < 300) {
                        double p[3];
                        vp_grid_to_world(&g, x, j, k, p);
                        const double d = brute_dist(&ms[i], p);
                        e_ours = fmax(e_ours, fabs(d - ours)), e_vdb = fmax(e_vdb, fabs(d - v));
                        nbrute++;
                    }
                }
        vp_geometry_free(&geo);
    }
    printf("%g mm, %d meshes: CPU ours %.3f s, OpenVDB %.3f s (%.2f x ours); %zu voxels in both bands, largest "
           "difference %.4f mm; %zu in our band inactive in OpenVDB's; brute force at %d voxels differing by > 0.01 mm: "
           "ours off by %.2g mm at most, OpenVDB's by %.4f mm\n",
           res, n, t_ours, t_vdb, t_vdb / t_ours, both, worst, missing, nbrute, e_ours, e_vdb);
    for (int i = 0; i < n; i++) vp_mesh_free(&ms[i]);
    free(ms), free(mp), free(mask), free(udf);
    return 0;
}
