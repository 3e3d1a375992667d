/* Mesh smoothing on the umbrella (neighbour mean) operator: plain Laplacian (study Eq. 2.12),
 * Taubin lambda/mu (Taubin 1995) and the HC algorithm (Vollmer, Mencl & Mueller 1999), which
 * pushes the Laplacian result back towards the original and previous positions so that the
 * volume barely shrinks (alpha 0.1, beta 0.6 as in the study, ch. 3). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "mesh_topology.h"
#include "vp_surface.h"

/* Neighbour lists (CSR) from the unique edges. */
static vp_status neighbours(const vp_mesh *m, int32_t **start_out, int32_t **nb_out)
{
    size_t n = 3 * (size_t)m->nt;
    uint64_t *key = malloc(sizeof(uint64_t) * 2 * (n ? n : 1));
    int64_t *val = malloc(sizeof(int64_t) * 2 * (n ? n : 1));
    int32_t *start = calloc((size_t)m->np + 1, sizeof(int32_t));
    if (!key || !val || !start) {
        free(key), free(val), free(start);
        return vp_error_set(VP_ERR_MEM, "smooth: out of memory");
    }
    for (size_t h = 0; h < n; h++) {
        int32_t a = m->t[h], b = m->t[3 * (h / 3) + (h % 3 + 1) % 3];
        key[2 * h] = ((uint64_t)(uint32_t)a << 32) | (uint32_t)b, val[2 * h] = b;
        key[2 * h + 1] = ((uint64_t)(uint32_t)b << 32) | (uint32_t)a, val[2 * h + 1] = a;
    }
    vp_status s = vp_sort_keys(key, val, 2 * n);
    size_t w = 0;
    for (size_t i = 0; !s && i < 2 * n; i++)
        if (i == 0 || key[i] != key[i - 1]) key[w] = key[i], val[w] = val[i], w++;
    int32_t *nb = malloc(sizeof(int32_t) * (w ? w : 1));
    if (!s && !nb) s = vp_error_set(VP_ERR_MEM, "smooth: out of memory");
    for (size_t i = 0; !s && i < w; i++) {
        start[(key[i] >> 32) + 1]++;
        nb[i] = (int32_t)val[i];
    }
    for (int32_t v = 0; !s && v < m->np; v++) start[v + 1] += start[v];
    free(key), free(val);
    if (s) {
        free(start), free(nb);
        return s;
    }
    *start_out = start, *nb_out = nb;
    return VP_OK;
}

static void umbrella(const double *P, int32_t np, const int32_t *start, const int32_t *nb, double *Q)
{
#pragma omp parallel for schedule(static)
    for (int32_t v = 0; v < np; v++) {
        int32_t a = start[v], b = start[v + 1];
        double s[3] = {0, 0, 0};
        for (int32_t i = a; i < b; i++)
            for (int k = 0; k < 3; k++) s[k] += P[3 * (size_t)nb[i] + k];
        for (int k = 0; k < 3; k++) Q[3 * (size_t)v + k] = b > a ? s[k] / (b - a) : P[3 * (size_t)v + k];
    }
}

static void relax(double *P, const double *Q, int32_t np, double f)
{
#pragma omp parallel for schedule(static)
    for (int32_t i = 0; i < 3 * np; i++) P[i] += f * (Q[i] - P[i]);
}

vp_status vp_mesh_smooth(vp_mesh *m, vp_smooth_method method, int iters, double p1, double p2)
{
    if (iters < 0) return vp_error_set(VP_ERR_ARG, "smooth: negative iteration count %d", iters);
    if (iters == 0 || m->nt == 0) return VP_OK;
    int32_t *start, *nb;
    vp_status s = neighbours(m, &start, &nb);
    if (s) return s;
    size_t n3 = 3 * (size_t)m->np;
    double *Q = malloc(sizeof(double) * n3), *O = NULL, *B = NULL;
    if (method == VP_SMOOTH_HC) {
        O = malloc(sizeof(double) * n3), B = malloc(sizeof(double) * n3);
        if (O) memcpy(O, m->P, sizeof(double) * n3);
    }
    if (!Q || (method == VP_SMOOTH_HC && (!O || !B))) {
        free(Q), free(O), free(B), free(start), free(nb);
        return vp_error_set(VP_ERR_MEM, "smooth: out of memory");
    }
    double *P = m->P;
    for (int it = 0; it < iters; it++) {
        if (method == VP_SMOOTH_LAPLACE) {
            umbrella(P, m->np, start, nb, Q);
            relax(P, Q, m->np, isnan(p1) ? 0.5 : p1);
        } else if (method == VP_SMOOTH_TAUBIN) {
            umbrella(P, m->np, start, nb, Q);
            relax(P, Q, m->np, isnan(p1) ? 0.5 : p1);
            umbrella(P, m->np, start, nb, Q);
            relax(P, Q, m->np, isnan(p2) ? -0.53 : p2);
        } else {
            double alpha = isnan(p1) ? 0.1 : p1, beta = isnan(p2) ? 0.6 : p2;
            umbrella(P, m->np, start, nb, Q); /* q: Laplacian of p */
#pragma omp parallel for schedule(static)
            for (size_t i = 0; i < n3; i++) B[i] = Q[i] - (alpha * O[i] + (1 - alpha) * P[i]);
#pragma omp parallel for schedule(static)
            for (int32_t v = 0; v < m->np; v++) {
                int32_t a = start[v], b = start[v + 1];
                double sb[3] = {0, 0, 0};
                for (int32_t i = a; i < b; i++)
                    for (int k = 0; k < 3; k++) sb[k] += B[3 * (size_t)nb[i] + k];
                for (int k = 0; k < 3; k++) {
                    size_t x = 3 * (size_t)v + k;
                    P[x] = Q[x] - (beta * B[x] + (b > a ? (1 - beta) * sb[k] / (b - a) : 0));
                }
            }
        }
    }
    free(Q), free(O), free(B), free(start), free(nb);
    return VP_OK;
}

vp_status vp_smooth_parse(const char *spec, vp_smooth_method *method, int *iters)
{
    char name[32];
    const char *colon = strchr(spec, ':');
    size_t n = colon ? (size_t)(colon - spec) : strlen(spec);
    if (n >= sizeof name) n = sizeof name - 1;
    memcpy(name, spec, n), name[n] = '\0';
    if (!strcasecmp(name, "hc")) *method = VP_SMOOTH_HC;
    else if (!strcasecmp(name, "taubin")) *method = VP_SMOOTH_TAUBIN;
    else if (!strcasecmp(name, "laplace") || !strcasecmp(name, "laplacian")) *method = VP_SMOOTH_LAPLACE;
    else return vp_error_set(VP_ERR_ARG, "--smooth: unknown method '%s' (hc, taubin, laplace)", name);
    *iters = 2;
    if (colon) {
        char *e;
        long k = strtol(colon + 1, &e, 10);
        if (*e || k < 0 || k > 10000) return vp_error_set(VP_ERR_ARG, "--smooth: bad iteration count in '%s'", spec);
        *iters = (int)k;
    }
    return VP_OK;
}
