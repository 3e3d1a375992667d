/* The extracted interfaces moved onto a sub-voxel geometry (vp_mmesh_fit_geometry): marching
 * tetrahedra put every node that separates two voxel centres at the midpoint of their edge, half a
 * voxel from either whatever the true interface is; where the level sets say where along that edge
 * the tissue changes, the node goes there.
 *
 * Why the surfaces stay valid: the nodes of the separating surface inside a Kuhn tetrahedron are
 * its edges' points, its faces' centroids and its own centroid, and its pieces are faces of the
 * tetrahedron's barycentric subdivision (extract.c). Moving an edge's point along the edge, strictly
 * inside it, deforms that subdivision into another valid one (each face stays star-shaped about its
 * centroid, the tetrahedron about its own), so the pieces stay inside their tetrahedron, disjoint,
 * and every tetrahedron sharing the edge moves the same node: no face can cross another, the
 * topology is the labels', and every voxel centre stays inside its own tissue's surface. Centroid
 * nodes (where three or more tissues meet) stay where they are. */
#include <math.h>

#include "vp_surface.h"

/* Where along the edge from centre a (label la) to centre b (label lb) the tissue changes, as a
 * fraction of the edge, or -1 where the geometry does not say. Where it begins with la's tissue and
 * ends with lb's: the single crossing, or the middle of what lies between the two (a layer thinner
 * than the edge that the labels miss). Where the whole edge is one of the two tissues (mostly a voxel
 * the surface's sealing gave to a one-voxel shell, 24,311 on the 2 mm head): the change lies beyond
 * the other end, so 1 or 0 (the clamp then keeps the node a quarter edge from it); left at their
 * midpoints, the head's 142,802 such nodes between air and skin were half-voxel bumps on the fitted
 * skin that held its decimation at 18,690 triangles. Other mismatches keep the midpoint (an edge
 * whose geometry begins or ends in a third tissue, as from a voxel a closed shell relabelled to the
 * tissue beside it). */
static double edge_crossing(const vp_geometry *geo, const int a[3], const int b[3], uint16_t la, uint16_t lb)
{
    float va[VP_GEOM_MAX_FIELDS], vb[VP_GEOM_MAX_FIELDS];
    vp_geom_piece p[VP_GEOM_MAX_PIECES];
    vp_geometry_values(geo, a[0], a[1], a[2], va);
    vp_geometry_values(geo, b[0], b[1], b[2], vb);
    const int n = vp_geometry_compose(geo, va, vb, p);
    if (n == 1) return p[0].tissue == la ? 1.0 : p[0].tissue == lb ? 0.0 : -1;
    if (p[0].tissue != la || p[n - 1].tissue != lb) return -1;
    return 0.5 * (p[0].len + (1.0 - p[n - 1].len));
}

vp_status vp_mmesh_fit_geometry(vp_mmesh *mm, const uint16_t *lab, const vp_grid *g, const vp_geometry *geo, double tmin,
                                int64_t *moved)
{
    if (moved) *moved = 0;
    if (geo->n[0] != g->nx || geo->n[1] != g->ny || geo->n[2] != g->nz)
        return vp_error_set(VP_ERR_ARG, "surface: the geometry's grid (%d x %d x %d) is not the labels' (%d x %d x %d)",
                            geo->n[0], geo->n[1], geo->n[2], g->nx, g->ny, g->nz);
    if (geo->released) return vp_error_set(VP_ERR_INTERNAL, "surface: the geometry's values were released");
    if (!(tmin > 0 && tmin < 0.5)) return vp_error_set(VP_ERR_ARG, "surface: tmin %g is not in (0, 1/2)", tmin);
    int64_t nm = 0;
#pragma omp parallel for schedule(dynamic, 4096) reduction(+ : nm)
    for (int32_t v = 0; v < mm->m.np; v++) {
        double *P = mm->m.P + 3 * (size_t)v, ijk[3];
        vp_grid_to_index(g, P, ijk);
        /* an edge's midpoint: every coordinate a multiple of 1/2, some not integral (triangle and
         * tetrahedron centroids have thirds and quarters); the Kuhn edges run from a corner to one
         * whose coordinates are all at least as large (extract.c), so the half-integral axes step +1 */
        int a[3], b[3], ok = 1, axes = 0;
        for (int d = 0; d < 3 && ok; d++) {
            const double h2 = 2.0 * ijk[d], r = nearbyint(h2);
            if (fabs(h2 - r) > 1e-6) ok = 0;
            const long q = (long)r;
            a[d] = (int)((q - (q & 1)) / 2), b[d] = a[d] + (int)(q & 1);
            axes += (int)(q & 1);
            if (a[d] < 0 || b[d] >= (d == 0 ? g->nx : d == 1 ? g->ny : g->nz)) ok = 0;
        }
        if (!ok || !axes) continue;
        const uint16_t la = lab[vp_grid_index(g, a[0], a[1], a[2])], lb = lab[vp_grid_index(g, b[0], b[1], b[2])];
        if (la == lb) continue;
        double t = edge_crossing(geo, a, b, la, lb);
        if (t < 0) continue;
        t = t < tmin ? tmin : t > 1 - tmin ? 1 - tmin : t;
        vp_grid_to_world(g, a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2]), P);
        nm++;
    }
    if (moved) *moved = nm;
    return VP_OK;
}
