/* The mesh report of `voxphantom check`: manifold test (study 2.1: every edge in exactly two
 * faces, every node's faces one fan), orientation, outward normals by signed volume and by ray
 * parity (2.3.8), self-intersections, and the quality columns of Table 4.1 (q = 2 r_in/r_out). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_topology.h"
#include "vp_surface.h"
#include "vp_vec3.h"

double vp_tri_quality(const double *A, const double *B, const double *C) { return vp_tri_quality_inl(A, B, C); }

static double tri_area(const double *a, const double *b, const double *c, double n[3])
{
    vp_v3_normal(a, b, c, n);
    return 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

double vp_mesh_volume(const vp_mesh *m)
{
    double v = 0;
    for (int32_t f = 0; f < m->nt; f++) {
        const double *a = m->P + 3 * (size_t)m->t[3 * f], *b = m->P + 3 * (size_t)m->t[3 * f + 1],
                     *c = m->P + 3 * (size_t)m->t[3 * f + 2];
        v += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
    }
    return v / 6.0;
}

double vp_mesh_area(const vp_mesh *m)
{
    double s = 0, n[3];
    for (int32_t f = 0; f < m->nt; f++)
        s += tri_area(m->P + 3 * (size_t)m->t[3 * f], m->P + 3 * (size_t)m->t[3 * f + 1], m->P + 3 * (size_t)m->t[3 * f + 2], n);
    return s;
}

int64_t vp_mesh_report_defects(const vp_mesh_report *r)
{
    return r->boundary_edges + r->nonmanifold_edges + r->nonmanifold_vertices + r->duplicate_faces +
           r->degenerate_faces + r->inconsistent_edges + r->self_intersections + r->inward_components +
           (r->signed_volume_mm3 < 0) + (r->triangles == 0);
}

static int face_degenerate(const vp_mesh *m, int32_t f, double scale2)
{
    const int32_t *t = m->t + 3 * (size_t)f;
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return 1;
    double n[3];
    return tri_area(m->P + 3 * (size_t)t[0], m->P + 3 * (size_t)t[1], m->P + 3 * (size_t)t[2], n) <= 1e-14 * scale2;
}

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

vp_status vp_mesh_check(const vp_mesh *m, vp_mesh_report *r)
{
    memset(r, 0, sizeof *r);
    r->triangles = m->nt, r->nodes = m->np;
    if (m->nt == 0) return VP_OK;
    vp_topo T;
    vp_status s = vp_topo_build(m, &T);
    if (s) return s;
    r->boundary_edges = T.n_boundary, r->nonmanifold_edges = T.n_nonmanifold, r->inconsistent_edges = T.n_inconsistent;

    /* bounding box scale for the zero-area test */
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int32_t v = 0; v < m->np; v++)
        for (int a = 0; a < 3; a++) lo[a] = fmin(lo[a], m->P[3 * v + a]), hi[a] = fmax(hi[a], m->P[3 * v + a]);
    double diag2 = 0;
    for (int a = 0; a < 3; a++) diag2 += (hi[a] - lo[a]) * (hi[a] - lo[a]);

    /* quality, area, degenerate and duplicate faces */
    r->q_min = 1;
    uint64_t *fk = malloc(sizeof(uint64_t) * 2 * (size_t)m->nt);
    if (!fk) {
        vp_topo_free(&T);
        return vp_error_set(VP_ERR_MEM, "check: out of memory");
    }
    for (int32_t f = 0; f < m->nt; f++) {
        const int32_t *t = m->t + 3 * (size_t)f;
        const double *a = m->P + 3 * (size_t)t[0], *b = m->P + 3 * (size_t)t[1], *c = m->P + 3 * (size_t)t[2];
        double n[3];
        r->area_mm2 += tri_area(a, b, c, n);
        double q = vp_tri_quality(a, b, c);
        r->q_mean += q;
        if (q < r->q_min) r->q_min = q;
        int bin = (int)(q * VP_QHIST_BINS);
        r->q_hist[bin >= VP_QHIST_BINS ? VP_QHIST_BINS - 1 : bin]++;
        r->degenerate_faces += face_degenerate(m, f, diag2);
        int32_t s3[3] = {t[0], t[1], t[2]};
        for (int i = 0; i < 2; i++)
            for (int j = 0; j < 2 - i; j++)
                if (s3[j] > s3[j + 1]) {
                    int32_t x = s3[j];
                    s3[j] = s3[j + 1], s3[j + 1] = x;
                }
        /* two 64-bit words per face: pack into one sortable key pair via a hash + exact recheck */
        fk[2 * f] = ((uint64_t)(uint32_t)s3[0] << 32) | (uint32_t)s3[1];
        fk[2 * f + 1] = (uint32_t)s3[2];
    }
    r->q_mean /= m->nt;
    r->mean_area_mm2 = r->area_mm2 / m->nt;
    {
        uint64_t *k = malloc(sizeof(uint64_t) * (size_t)m->nt);
        int64_t *idx = malloc(sizeof(int64_t) * (size_t)m->nt);
        if (!k || !idx) {
            free(k), free(idx), free(fk), vp_topo_free(&T);
            return vp_error_set(VP_ERR_MEM, "check: out of memory");
        }
        for (int32_t f = 0; f < m->nt; f++) k[f] = fk[2 * f], idx[f] = fk[2 * f + 1];
        s = vp_sort_keys(k, idx, (size_t)m->nt);
        for (int32_t i = 0; !s && i < m->nt;) {
            int32_t j = i;
            while (j < m->nt && k[j] == k[i]) j++;
            if (j - i > 1) { /* same first two nodes: compare the third */
                qsort(idx + i, (size_t)(j - i), sizeof(int64_t), cmp_u64);
                for (int32_t q = i + 1; q < j; q++) r->duplicate_faces += idx[q] == idx[q - 1];
            }
            i = j;
        }
        free(k), free(idx);
    }
    free(fk);
    if (s) {
        vp_topo_free(&T);
        return s;
    }

    /* non-manifold nodes and unused nodes */
    int32_t *start, *list;
    if ((s = vp_node_faces(m, &start, &list))) {
        vp_topo_free(&T);
        return s;
    }
    int32_t maxdeg = 0;
    for (int32_t v = 0; v < m->np; v++) maxdeg = start[v + 1] - start[v] > maxdeg ? start[v + 1] - start[v] : maxdeg;
    int32_t *scratch = malloc(sizeof(int32_t) * (size_t)(maxdeg + 1));
    if (!scratch) s = vp_error_set(VP_ERR_MEM, "check: out of memory");
    for (int32_t v = 0; !s && v < m->np; v++) {
        int nf = start[v + 1] - start[v];
        if (nf == 0) r->unused_nodes++;
        else if (vp_node_fans(m, v, list + start[v], nf, scratch) > 1) r->nonmanifold_vertices++;
    }
    free(scratch), free(start), free(list);

    /* components, genus, inward normals per closed component */
    int32_t *comp = NULL;
    int nc = 0;
    if (!s) s = vp_topo_components(m, &T, &comp, &nc);
    r->components = nc;
    r->signed_volume_mm3 = vp_mesh_volume(m);
    int closed = T.n_boundary == 0 && T.n_nonmanifold == 0 && r->nonmanifold_vertices == 0;
    if (!s && closed) {
        /* chi = V - E + F per component; genus = (2 - chi)/2 summed */
        int64_t *V = calloc((size_t)nc, sizeof(int64_t)), *F = calloc((size_t)nc, sizeof(int64_t));
        int32_t *best = malloc(sizeof(int32_t) * (size_t)nc);
        double *barea = calloc((size_t)nc, sizeof(double));
        int32_t *vcomp = malloc(sizeof(int32_t) * (size_t)(m->np ? m->np : 1));
        if (!V || !F || !best || !barea || !vcomp) s = vp_error_set(VP_ERR_MEM, "check: out of memory");
        for (int32_t v = 0; !s && v < m->np; v++) vcomp[v] = -1;
        for (int32_t f = 0; !s && f < m->nt; f++) {
            F[comp[f]]++;
            double n[3];
            const int32_t *t = m->t + 3 * (size_t)f;
            double ar = tri_area(m->P + 3 * (size_t)t[0], m->P + 3 * (size_t)t[1], m->P + 3 * (size_t)t[2], n);
            if (ar > barea[comp[f]]) barea[comp[f]] = ar, best[comp[f]] = f;
            for (int k = 0; k < 3; k++)
                if (vcomp[t[k]] < 0) vcomp[t[k]] = comp[f], V[comp[f]]++;
        }
        for (int c = 0; !s && c < nc; c++) {
            int64_t chi = V[c] - 3 * F[c] / 2 + F[c];
            r->genus += (long)((2 - chi) / 2);
            /* ray parity from just outside the largest face of the component */
            const int32_t *t = m->t + 3 * (size_t)best[c];
            double n[3], p[3];
            double ar = tri_area(m->P + 3 * (size_t)t[0], m->P + 3 * (size_t)t[1], m->P + 3 * (size_t)t[2], n);
            double len = 2 * ar, eps = 1e-3 * sqrt(ar);
            for (int a = 0; a < 3; a++)
                p[a] = (m->P[3 * (size_t)t[0] + a] + m->P[3 * (size_t)t[1] + a] + m->P[3 * (size_t)t[2] + a]) / 3 +
                       eps * n[a] / len;
            if (vp_mesh_point_inside(m, p)) r->inward_components++;
        }
        free(V), free(F), free(best), free(barea), free(vcomp);
    }
    free(comp);
    vp_topo_free(&T);
    if (!s) s = vp_mesh_self_intersections(m, &r->self_intersections);
    return s;
}
