/* vp_mmesh_extract / vp_surface_extract: every tissue surface of the sphere phantom and of random
 * label volumes (where every tetrahedron configuration occurs) is a closed, outward,
 * intersection-free 2-manifold; no two tissue surfaces cross; where tissues A and B touch, every
 * face of A's surface is the same triangle, reversed, in B's surface; every voxel centre is inside
 * its own tissue's surface; enclosed volumes match the voxel counts; node kinds are consistent with
 * the junction rule, and HC smoothing of the shared mesh keeps corners fixed and every tissue
 * surface clean and crossing-free. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "vp_phantom.h"
#include "vp_surface.h"
#include "vp_test.h"

static void expect_clean(const vp_mesh *m, const char *what)
{
    vp_mesh_report r;
    VP_CHECK_OK(vp_mesh_check(m, &r));
    if (vp_mesh_report_defects(&r)) {
        fprintf(stderr,
                "%s: %d tris: boundary %lld nonmanifold e %lld v %lld dup %lld degen %lld incons %lld self %lld "
                "inward %d vol %g\n",
                what, r.triangles, (long long)r.boundary_edges, (long long)r.nonmanifold_edges,
                (long long)r.nonmanifold_vertices, (long long)r.duplicate_faces, (long long)r.degenerate_faces,
                (long long)r.inconsistent_edges, (long long)r.self_intersections, r.inward_components,
                r.signed_volume_mm3);
    }
    VP_CHECK(vp_mesh_report_defects(&r) == 0);
}

static int cmp_tri(const void *a, const void *b) { return memcmp(a, b, 3 * sizeof(double) * 3); }

/* Faces of a as coordinate triples rotated to start at the smallest node, sorted; reverse = 1 lists
 * them reversed. */
static double *face_list(const vp_mesh *m, int reverse, int32_t *n)
{
    double *F = malloc(sizeof(double) * 9 * (size_t)(m->nt ? m->nt : 1));
    for (int32_t f = 0; f < m->nt; f++) {
        int32_t t[3] = {m->t[3 * f], m->t[3 * f + (reverse ? 2 : 1)], m->t[3 * f + (reverse ? 1 : 2)]};
        int s = 0;
        for (int k = 1; k < 3; k++)
            if (memcmp(m->P + 3 * (size_t)t[k], m->P + 3 * (size_t)t[s], sizeof(double) * 3) < 0) s = k;
        for (int k = 0; k < 3; k++) memcpy(F + 9 * (size_t)f + 3 * k, m->P + 3 * (size_t)t[(s + k) % 3], sizeof(double) * 3);
    }
    qsort(F, (size_t)m->nt, sizeof(double) * 9, cmp_tri);
    *n = m->nt;
    return F;
}

int main(void)
{
    /* spheres: three tissues, 2 mm */
    double radii[3] = {40, 46, 52}, sigma[3] = {0.3, 0.01, 0.4};
    vp_labels L;
    VP_CHECK_OK(vp_phantom_sphere(radii, sigma, NULL, 3, 2.0, &L));
    vp_mesh ms[3];
    for (int id = 1; id <= 3; id++) {
        VP_CHECK_OK(vp_surface_extract(L.labels, &L.grid, (uint16_t)id, &ms[id - 1]));
        expect_clean(&ms[id - 1], "sphere shell");
        /* enclosed volume close to the voxel volume (the separating surface cuts convex corners) */
        size_t n = 0;
        for (size_t x = 0; x < vp_grid_count(&L.grid); x++) n += L.labels[x] == id;
        double vv = n * vp_grid_voxel_mm3(&L.grid);
        fprintf(stderr, "shell %d: %d faces, volume %.0f vs voxels %.0f mm^3\n", id, ms[id - 1].nt, vp_mesh_volume(&ms[id - 1]),
                vv);
        VP_CHECK_REL(vp_mesh_volume(&ms[id - 1]), vv, 0.03);
    }
    int64_t x = -1;
    VP_CHECK_OK(vp_mesh_intersections(&ms[0], &ms[1], &x));
    VP_CHECK(x == 0);
    VP_CHECK_OK(vp_mesh_intersections(&ms[1], &ms[2], &x));
    VP_CHECK(x == 0);
    /* the whole-grid extraction gives each tissue the same surface as the per-tissue call */
    vp_mmesh sm;
    VP_CHECK_OK(vp_mmesh_extract(L.labels, &L.grid, &sm));
    for (int id = 1; id <= 3; id++) {
        vp_mesh t;
        VP_CHECK_OK(vp_mmesh_tissue(&sm, (uint16_t)id, &t));
        VP_CHECK(t.nt == ms[id - 1].nt && t.np == ms[id - 1].np);
        int32_t na, nb;
        double *A = face_list(&t, 0, &na), *B = face_list(&ms[id - 1], 0, &nb);
        VP_CHECK(na == nb && memcmp(A, B, sizeof(double) * 9 * (size_t)na) == 0);
        free(A), free(B), vp_mesh_free(&t);
    }
    /* nested shells: no junctions, every node regular */
    uint8_t *kind = malloc((size_t)sm.m.np);
    VP_CHECK_OK(vp_mmesh_node_kinds(&sm, kind));
    int nonreg = 0;
    for (int32_t v = 0; v < sm.m.np; v++) nonreg += kind[v] != VP_MM_REGULAR;
    VP_CHECK(nonreg == 0);
    free(kind), vp_mmesh_free(&sm);
    for (int i = 0; i < 3; i++) vp_mesh_free(&ms[i]);
    vp_labels_free(&L);

    /* random noise of 4 tissues and the background (0, which also surrounds the grid): the hardest
     * topology (every configuration occurs) */
    vp_grid g = {14, 13, 12, {1, 1, 1}, {0, 0, 0}};
    uint16_t *ids = malloc(vp_grid_count(&g) * sizeof(uint16_t));
    srand(7);
    for (size_t i = 0; i < vp_grid_count(&g); i++) ids[i] = (uint16_t)(rand() % 5);
    vp_mmesh mm;
    VP_CHECK_OK(vp_mmesh_extract(ids, &g, &mm));
    vp_mesh rm[5];
    const vp_mesh *rp[4];
    VP_CHECK_OK(vp_mmesh_tissue(&mm, 0, &rm[0])); /* the background: unbounded, not checked */
    for (int id = 1; id < 5; id++) {
        VP_CHECK_OK(vp_mmesh_tissue(&mm, (uint16_t)id, &rm[id]));
        expect_clean(&rm[id], "random labels");
        rp[id - 1] = &rm[id];
        /* every voxel centre of the grid: inside its own tissue's surface, outside the others' */
        int wrong = 0;
        for (int k = 0; k < g.nz; k++)
                for (int j = 0; j < g.ny; j++)
                for (int i = 0; i < g.nx; i++) {
                    /* off the lattice, whose diagonals hold nodes the parity rays would graze */
                    double p[3] = {i + 0.0123, j + 0.0071, k + 0.0037};
                    int in = vp_mesh_point_inside(&rm[id], p);
                    wrong += in != (ids[vp_grid_index(&g, i, j, k)] == id);
                }
        VP_CHECK(wrong == 0);
    }
    int64_t counts[16];
    VP_CHECK_OK(vp_mesh_crossings(rp, 4, counts));
    for (int a = 0; a < 4; a++)
        for (int b = a; b < 4; b++) {
            if (counts[a * 4 + b])
                fprintf(stderr, "tissues %d and %d cross in %lld face pairs\n", a + 1, b + 1, (long long)counts[a * 4 + b]);
            VP_CHECK(counts[a * 4 + b] == 0);
        }
    /* shared faces: the faces of mm between a and b, seen from a, are faces of a and, reversed, of b */
    for (int a = 1; a < 5; a++)
        for (int b = 0; b < 5; b++) {
            if (a == b) continue;
            int32_t na, nb;
            double *A = face_list(&rm[a], 0, &na), *B = face_list(&rm[b], 1, &nb);
            /* count A's faces found in reversed B by merging the sorted lists */
            int32_t i = 0, j = 0, common = 0;
            while (i < na && j < nb) {
                int c = cmp_tri(A + 9 * (size_t)i, B + 9 * (size_t)j);
                if (c == 0) common++, i++, j++;
                else if (c < 0) i++;
                else j++;
            }
            int32_t expect = 0;
            for (int32_t f = 0; f < mm.m.nt; f++)
                expect += (mm.side[2 * f] == a && mm.side[2 * f + 1] == b) || (mm.side[2 * f] == b && mm.side[2 * f + 1] == a);
            VP_CHECK(expect > 0 && common == expect);
            free(A), free(B);
        }
    /* node kinds: a curve node has exactly two junction edges, so every junction curve through
     * curve nodes continues; corners exist where three or more curves meet */
    uint8_t *k2 = malloc((size_t)mm.m.np);
    VP_CHECK_OK(vp_mmesh_node_kinds(&mm, k2));
    int nk[3] = {0, 0, 0};
    for (int32_t v = 0; v < mm.m.np; v++) nk[k2[v]]++;
    fprintf(stderr, "random: %d faces, nodes regular %d curve %d corner %d\n", mm.m.nt, nk[0], nk[1], nk[2]);
    VP_CHECK(nk[0] > 0 && nk[1] > 0 && nk[2] > 0);
    /* smoothing of the shared mesh: corners stay, curve nodes move along their curve (towards their
     * two curve neighbours only), and no tissue surface gets a defect or a crossing */
    double *P0 = malloc(sizeof(double) * 3 * (size_t)mm.m.np);
    memcpy(P0, mm.m.P, sizeof(double) * 3 * (size_t)mm.m.np);
    VP_CHECK_OK(vp_mmesh_smooth(&mm, VP_SMOOTH_HC, 2, NAN, NAN));
    int corner_moved = 0, moved = 0;
    for (int32_t v = 0; v < mm.m.np; v++) {
        int same = !memcmp(P0 + 3 * (size_t)v, mm.m.P + 3 * (size_t)v, sizeof(double) * 3);
        corner_moved += k2[v] == VP_MM_CORNER && !same;
        moved += !same;
    }
    fprintf(stderr, "HC x2: %d of %d nodes moved, %d corners moved\n", moved, mm.m.np, corner_moved);
    VP_CHECK(corner_moved == 0 && moved > mm.m.np / 2);
    for (int id = 1; id < 5; id++) {
        vp_mesh_free(&rm[id]);
        VP_CHECK_OK(vp_mmesh_tissue(&mm, (uint16_t)id, &rm[id]));
        expect_clean(&rm[id], "random labels after HC x2");
    }
    VP_CHECK_OK(vp_mesh_crossings(rp, 4, counts));
    for (int a = 0; a < 4; a++)
        for (int b = a; b < 4; b++) VP_CHECK(counts[a * 4 + b] == 0);
    free(P0), free(k2);
    for (int i = 0; i < 5; i++) vp_mesh_free(&rm[i]);
    vp_mmesh_free(&mm);
    free(ids);
    VP_TEST_END();
}
