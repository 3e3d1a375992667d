/* Test geometry: an icosphere (the icosahedron subdivided, nodes on the sphere), the closed
 * mesh whose chord error the tests know (icosphere_chord). */
#ifndef VP_TEST_ICOSPHERE_H
#define VP_TEST_ICOSPHERE_H

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "vp_mesh.h"

/* Icosphere of radius r about c: the icosahedron subdivided `level` times, nodes on the sphere,
 * faces outward. */
static inline void icosphere(vp_mesh *m, double r, const double c[3], int level)
{
    const double t = (1 + sqrt(5.0)) / 2;
    double P0[12][3] = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                        {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    int T0[20][3] = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                     {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                     {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
    int np = 12, nt = 20;
    int cap_p = 12 + 30 * (1 << (2 * level)), cap_t = 20 << (2 * level);
    double *P = malloc(sizeof(double) * 3 * (size_t)cap_p);
    int *T = malloc(sizeof(int) * 3 * (size_t)cap_t);
    memcpy(P, P0, sizeof P0);
    memcpy(T, T0, sizeof T0);
    for (int l = 0; l < level; l++) {
        int *T2 = malloc(sizeof(int) * 3 * (size_t)nt * 4);
        /* midpoint cache: (a, b) -> node, by linear search over the level's new nodes (small) */
        int *ka = malloc(sizeof(int) * 3 * (size_t)nt), *kb = malloc(sizeof(int) * 3 * (size_t)nt),
            *kv = malloc(sizeof(int) * 3 * (size_t)nt), nk = 0;
        for (int f = 0; f < nt; f++) {
            int v[3] = {T[3 * f], T[3 * f + 1], T[3 * f + 2]}, mid[3];
            for (int e = 0; e < 3; e++) {
                int a = v[e] < v[(e + 1) % 3] ? v[e] : v[(e + 1) % 3], b = v[e] ^ v[(e + 1) % 3] ^ a, found = -1;
                for (int q = 0; q < nk && found < 0; q++)
                    if (ka[q] == a && kb[q] == b) found = kv[q];
                if (found < 0) {
                    for (int k = 0; k < 3; k++) P[3 * np + k] = 0.5 * (P[3 * a + k] + P[3 * b + k]);
                    ka[nk] = a, kb[nk] = b, kv[nk++] = found = np++;
                }
                mid[e] = found;
            }
            int q[4][3] = {{v[0], mid[0], mid[2]}, {v[1], mid[1], mid[0]}, {v[2], mid[2], mid[1]}, {mid[0], mid[1], mid[2]}};
            memcpy(T2 + 12 * f, q, sizeof q);
        }
        free(ka), free(kb), free(kv);
        free(T);
        T = T2, nt *= 4;
    }
    vp_mesh_init(m);
    vp_mesh_alloc(m, np, nt, 0);
    for (int i = 0; i < np; i++) {
        double *p = P + 3 * i, l = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        for (int k = 0; k < 3; k++) m->P[3 * i + k] = c[k] + r * p[k] / l;
    }
    for (int i = 0; i < 3 * nt; i++) m->t[i] = T[i];
    free(P), free(T);
}

/* Largest distance between mesh m and the sphere of radius r about the origin (the Hausdorff
 * distance, when every face is acute and the mesh is star-shaped about the centre, as an
 * icosphere is): the nodes' largest | |p| - r | and the faces' largest r - (their plane's distance
 * to the centre), the nearest point of an acute face being the foot of the perpendicular. The
 * distance to m then differs from the distance to the sphere by at most this at every point. */
static inline double icosphere_chord(const vp_mesh *m, double r)
{
    double h = 0;
    for (int32_t v = 0; v < m->np; v++) {
        const double *p = m->P + 3 * (size_t)v;
        h = fmax(h, fabs(sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) - r));
    }
    for (int32_t f = 0; f < m->nt; f++) {
        const double *a = m->P + 3 * (size_t)m->t[3 * f], *b = m->P + 3 * (size_t)m->t[3 * f + 1],
                     *c = m->P + 3 * (size_t)m->t[3 * f + 2];
        double u[3], w[3], n[3];
        for (int k = 0; k < 3; k++) u[k] = b[k] - a[k], w[k] = c[k] - a[k];
        n[0] = u[1] * w[2] - u[2] * w[1], n[1] = u[2] * w[0] - u[0] * w[2], n[2] = u[0] * w[1] - u[1] * w[0];
        double ln = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        h = fmax(h, r - fabs(n[0] * a[0] + n[1] * a[1] + n[2] * a[2]) / ln);
        /* acute: every corner's two edges make a positive dot product */
        const double *q[3] = {a, b, c};
        for (int e = 0; e < 3; e++) {
            const double *o = q[e], *x = q[(e + 1) % 3], *y = q[(e + 2) % 3];
            double d = 0;
            for (int k = 0; k < 3; k++) d += (x[k] - o[k]) * (y[k] - o[k]);
            if (!(d > 0)) return INFINITY; /* the bound does not hold: no test may pass with it */
        }
    }
    return h;
}

#endif
