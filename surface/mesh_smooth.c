/* Mesh smoothing on the umbrella (neighbour mean) operator: plain Laplacian (study Eq. 2.12),
 * Taubin lambda/mu (Taubin 1995) and the HC algorithm (Vollmer, Mencl & Mueller 1999), which
 * pushes the Laplacian result back towards the original and previous positions so that the
 * volume barely shrinks (alpha 0.1, beta 0.6 as in the study, ch. 3). On a multi-material mesh
 * the junction rule holds (curve nodes follow their curve, corners stay), and nodes whose faces
 * would cross another face stay where they were (mesh_untangle.c). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "mesh_topology.h"
#include "vp_log.h"
#include "vp_memory.h"
#include "vp_surface.h"

/* Neighbour lists (CSR) under the junction rule: a regular node averages all its neighbours (they
 * are on its patch), a curve node only its two neighbours along the junction curve, a corner none. */
static vp_status neighbours(const vp_mmesh *mm, int32_t **start_out, int32_t **nb_out)
{
    uint64_t *key;
    uint8_t *junc;
    size_t ne;
    vp_status s = vp_mmesh_edges(mm, &key, &junc, &ne);
    if (s) return s;
    int32_t np = mm->m.np;
    int32_t *nj = vp_calloc_huge((size_t)np + 1, sizeof(int32_t)), *start = vp_calloc_huge((size_t)np + 2, sizeof(int32_t));
    int32_t *nb = vp_malloc_huge(sizeof(int32_t) * 2 * (ne ? ne : 1));
    if (!nj || !start || !nb) {
        free(key), free(junc), free(nj), free(start), free(nb);
        return vp_error_set(VP_ERR_MEM, "smooth: out of memory");
    }
    for (size_t e = 0; e < ne; e++)
        if (junc[e]) nj[key[e] >> 32]++, nj[key[e] & 0xffffffffu]++;
    /* a node takes neighbour w across edge e when it is regular, or a curve node and e a junction edge */
#define TAKES(v, e) (nj[v] == 0 || (nj[v] == 2 && junc[e]))
    for (size_t e = 0; e < ne; e++) {
        int32_t a = (int32_t)(key[e] >> 32), b = (int32_t)(key[e] & 0xffffffffu);
        if (TAKES(a, e)) start[a + 2]++;
        if (TAKES(b, e)) start[b + 2]++;
    }
    for (int32_t v = 0; v < np; v++) start[v + 2] += start[v + 1];
    for (size_t e = 0; e < ne; e++) {
        int32_t a = (int32_t)(key[e] >> 32), b = (int32_t)(key[e] & 0xffffffffu);
        if (TAKES(a, e)) nb[start[a + 1]++] = b;
        if (TAKES(b, e)) nb[start[b + 1]++] = a;
    }
#undef TAKES
    free(key), free(junc), free(nj);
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

vp_status vp_mmesh_smooth(vp_mmesh *mm, vp_smooth_method method, int iters, double p1, double p2)
{
    vp_mesh *m = &mm->m;
    if (iters < 0) return vp_error_set(VP_ERR_ARG, "smooth: negative iteration count %d", iters);
    if (iters == 0 || m->nt == 0) return VP_OK;
    int32_t *start, *nb;
    vp_status s = neighbours(mm, &start, &nb);
    if (s) return s;
    size_t n3 = 3 * (size_t)m->np;
    double *Q = vp_malloc_huge(sizeof(double) * n3), *O = vp_malloc_huge(sizeof(double) * n3), *B = NULL;
    if (O) memcpy(O, m->P, sizeof(double) * n3); /* the original: HC pulls back to it, untangling returns to it */
    if (method == VP_SMOOTH_HC) B = vp_malloc_huge(sizeof(double) * n3);
    if (!Q || !O || (method == VP_SMOOTH_HC && !B)) {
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
            for (size_t i = 0; i < n3; i++) B[i] = (Q[i] - P[i]) - alpha * (O[i] - P[i]); /* = q - (alpha o + (1-alpha) p), exactly 0 at a fixed node */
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
    /* no face may cross another after smoothing: the new positions are rounded to float32, what STL
     * files keep, so that the test sees the geometry that will be written; then the nodes of
     * crossing faces are put back */
#pragma omp parallel for schedule(static)
    for (size_t i = 0; i < n3; i++) P[i] = (double)(float)P[i];
    int64_t back = 0;
    double t0 = vp_time_now();
    s = vp_mesh_untangle(m, O, &back);
    vp_log_debug("smooth: untangling %.1f s", vp_time_now() - t0);
    if (!s && back) vp_log_debug("smooth: %lld node(s) kept in place to avoid crossings", (long long)back);
    free(Q), free(O), free(B), free(start), free(nb);
    return s;
}

/* A plain mesh is the multi-material mesh of one tissue against the outside: side pair (1, 0)
 * everywhere, so closed manifold parts are all regular and boundary or non-manifold edges are
 * curves the smoother keeps nodes on. */
vp_status vp_mesh_smooth(vp_mesh *m, vp_smooth_method method, int iters, double p1, double p2)
{
    if (iters < 0) return vp_error_set(VP_ERR_ARG, "smooth: negative iteration count %d", iters);
    if (iters == 0 || m->nt == 0) return VP_OK;
    vp_mmesh mm = {*m, vp_malloc_huge(sizeof(uint16_t) * 2 * (size_t)m->nt)};
    if (!mm.side) return vp_error_set(VP_ERR_MEM, "smooth: out of memory");
    for (int32_t f = 0; f < m->nt; f++) mm.side[2 * (size_t)f] = 1, mm.side[2 * (size_t)f + 1] = 0;
    vp_status s = vp_mmesh_smooth(&mm, method, iters, p1, p2);
    free(mm.side);
    return s;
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
