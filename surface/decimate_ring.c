/* Rings and junctions of the decimator's mesh: the node sets around a node (over all its faces or
 * one tissue's), the junction rule of an edge (vp_surface.h) and the worst quality of a fan. */
#include "decimate_internal.h"

static int runs(const int32_t *t, int32_t a, int32_t b)
{
    return (t[0] == a && t[1] == b) || (t[1] == a && t[2] == b) || (t[2] == a && t[0] == b);
}

/* The header's rule (as vp_mmesh_edges): a regular edge has exactly two faces, with the same
 * ordered side pair, running it opposite ways. */
int vp_dec_is_junction(const dctx *D, int32_t u, int32_t v)
{
    int32_t e[3];
    if (edge_faces(D, u, v, e, 3) != 2) return 1;
    const uint16_t *a = D->side + 2 * (size_t)e[0], *b = D->side + 2 * (size_t)e[1];
    return a[0] != b[0] || a[1] != b[1] || runs(tri(D, e[0]), u, v) == runs(tri(D, e[1]), u, v);
}

int vp_dec_ring_tissue(const dctx *D, int32_t n, int T, int32_t *out, int cap)
{
    int k = 0;
    const flist *l = &D->vf[n];
    for (int32_t i = 0; i < l->n; i++) {
        if (T >= 0 && !has_tissue(D->side + 2 * (size_t)l->f[i], T)) continue;
        const int32_t *t = tri(D, l->f[i]);
        for (int j = 0; j < 3; j++) {
            int32_t w = t[j];
            if (w == n) continue;
            int seen = 0;
            for (int q = 0; q < k; q++) seen |= out[q] == w;
            if (!seen && k < cap) out[k++] = w;
        }
    }
    return k;
}

/* Without the search for repeats when n is regular: each edge at n then has two faces running it
 * opposite ways, so each neighbour follows n in exactly one face (the topological tests' rings,
 * whose order does not matter and which the flat stage asks for at every node). */
int vp_dec_ring_set(const dctx *D, int32_t n, int32_t *out, int cap)
{
    if (D->kind[n] != VP_MM_REGULAR) return vp_dec_ring(D, n, out, cap);
    const flist *l = &D->vf[n];
    if (l->n > cap) return cap;
    for (int32_t i = 0; i < l->n; i++) out[i] = follows(tri(D, l->f[i]), n);
    return l->n;
}

double vp_dec_fan_quality(const dctx *D, int32_t n)
{
    double q = 1;
    const flist *l = &D->vf[n];
    for (int32_t i = 0; i < l->n; i++) {
        const int32_t *t = tri(D, l->f[i]);
        q = mn(q, vp_tri_quality_inl(pos(D, t[0]), pos(D, t[1]), pos(D, t[2])));
    }
    return q;
}
