/* Decimation of multi-material surfaces (vp_mmesh_decimate): every tissue's surface stays a closed
 * 2-manifold without crossings, reaches its target, stays within 2 voxels (Hausdorff) and 2 % (volume)
 * of the original, and junction curves stay curves: (a) an analytic sphere split by the plane z = 0
 * into tissues 1 and 2 (the junction circle and the disk must stay exactly in the plane); (b) voxels:
 * a ball split by the plane x = 0 into 1 and 2 inside a shell of 3, through vp_mmesh_extract
 * (junction nodes stay in the slab around the plane where the extraction put them, and near the
 * original junction polyline); (c) random labels: every tissue stays a closed 2-manifold without
 * crossings; (d) the whole-mesh passes evaluate their candidates in parallel batches: batches of 3
 * and 64 give the output of batches of 1 (each candidate evaluated just before it is taken) to the
 * bit; (e) a mesh large enough for the slabs gives the same output on 1, 3 and 5 threads; (f) a
 * sphere of one tissue keeps its volume to float rounding (every collapse on its volume plane),
 * where the quadric optimum alone left the coarse mesh on the chords, about 1 % inside. */
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_topology.h"
#include "vp_surface.h"
#include "vp_test.h"
#include "vp_test_icosphere.h"

/* Junction edges of mm by the header's rule, found independently: (u, v) pairs into *je. */
static int junction_edges(const vp_mmesh *mm, int32_t **je)
{
    const vp_mesh *m = &mm->m;
    int32_t n = 0, cap = 1024;
    *je = malloc(sizeof(int32_t) * 2 * (size_t)cap);
    /* quadratic search over faces sharing a node is fine at these sizes: bucket faces by node */
    int32_t *cnt = calloc((size_t)m->np + 1, sizeof(int32_t)), *lst = malloc(sizeof(int32_t) * 3 * (size_t)m->nt);
    for (int32_t f = 0; f < m->nt; f++)
        for (int k = 0; k < 3; k++) cnt[m->t[3 * f + k] + 1]++;
    for (int32_t v = 0; v < m->np; v++) cnt[v + 1] += cnt[v];
    int32_t *fill = malloc(sizeof(int32_t) * (size_t)m->np);
    memcpy(fill, cnt, sizeof(int32_t) * (size_t)m->np);
    for (int32_t f = 0; f < m->nt; f++)
        for (int k = 0; k < 3; k++) lst[fill[m->t[3 * f + k]]++] = f;
    for (int32_t f = 0; f < m->nt; f++)
        for (int k = 0; k < 3; k++) {
            int32_t a = m->t[3 * f + k], b = m->t[3 * f + (k + 1) % 3];
            if (a > b) a = b, b = m->t[3 * f + k];
            int nf = 0, same = 1, ab = 0, ba = 0, lowest = 1;
            for (int32_t i = cnt[a]; i < cnt[a + 1]; i++) {
                const int32_t *t = m->t + 3 * lst[i];
                if (t[0] != b && t[1] != b && t[2] != b) continue;
                nf++;
                lowest &= lst[i] >= f; /* each edge once: from its lowest face */
                if (mm->side[2 * lst[i]] != mm->side[2 * f] || mm->side[2 * lst[i] + 1] != mm->side[2 * f + 1]) same = 0;
                if ((t[0] == a && t[1] == b) || (t[1] == a && t[2] == b) || (t[2] == a && t[0] == b)) ab++;
                else ba++;
            }
            if (!lowest || (nf == 2 && same && ab == 1 && ba == 1)) continue;
            if (n == cap) cap *= 2, *je = realloc(*je, sizeof(int32_t) * 2 * (size_t)cap);
            (*je)[2 * n] = a, (*je)[2 * n + 1] = b, n++;
        }
    free(cnt), free(lst), free(fill);
    return n;
}

static double seg_dist(const double *p, const double *a, const double *b)
{
    double d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
    double dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2], t = dd > 0 ? (w[0] * d[0] + w[1] * d[1] + w[2] * d[2]) / dd : 0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    double r = 0;
    for (int k = 0; k < 3; k++) r += (w[k] - t * d[k]) * (w[k] - t * d[k]);
    return sqrt(r);
}

/* Decimates mm to targets and checks every tissue 1..nt_ids against the original. Returns the
 * decimated mesh in *out (caller frees). voxel_mm: the length behind the 2-voxel bound. */
static void decimate_and_check(const vp_mmesh *orig, const int32_t *target, int max_id, double voxel_mm, vp_mmesh *out)
{
    vp_mmesh mm;
    vp_mmesh_init(&mm);
    VP_CHECK_OK(vp_mesh_copy(&mm.m, &orig->m));
    mm.side = malloc(2 * sizeof(uint16_t) * (size_t)orig->m.nt);
    memcpy(mm.side, orig->side, 2 * sizeof(uint16_t) * (size_t)orig->m.nt);
    vp_decimate_report r;
    VP_CHECK_OK(vp_mmesh_decimate(&mm, target, max_id, NULL, &r));
    fprintf(stderr, "mm mesh %d -> %d faces, q_min %.3f -> %.3f\n", r.nt_before, r.nt_after, r.q_min_before, r.q_min_after);
    VP_CHECK(r.q_min_after >= fmin(0.2, r.q_min_before) - 1e-9);
    vp_mesh *S = calloc((size_t)max_id + 1, sizeof(vp_mesh));
    const vp_mesh **Sp = calloc((size_t)max_id + 1, sizeof(vp_mesh *));
    for (int T = 1; T <= max_id; T++) {
        vp_mesh o;
        VP_CHECK_OK(vp_mmesh_tissue(orig, (uint16_t)T, &o));
        VP_CHECK_OK(vp_mmesh_tissue(&mm, (uint16_t)T, &S[T]));
        Sp[T - 1] = &S[T];
        vp_mesh_report rep;
        VP_CHECK_OK(vp_mesh_check(&S[T], &rep));
        double hd, v0 = vp_mesh_volume(&o), v1 = vp_mesh_volume(&S[T]);
        VP_CHECK_OK(vp_mesh_hausdorff(&S[T], &o, &hd));
        fprintf(stderr, "tissue %d: %d -> %d faces (target %d), defects %lld, Hausdorff %.3f mm, volume %.1f -> %.1f mm^3\n",
                T, o.nt, S[T].nt, target[T], (long long)vp_mesh_report_defects(&rep), hd, v0, v1);
        VP_CHECK(vp_mesh_report_defects(&rep) == 0);
        VP_CHECK(S[T].nt <= target[T] && S[T].nt >= target[T] - 4);
        VP_CHECK(hd <= 2 * voxel_mm);
        VP_CHECK(fabs(v1 - v0) <= 0.02 * fabs(v0));
        vp_mesh_free(&o);
    }
    int64_t *cnt = calloc((size_t)max_id * (size_t)max_id, sizeof(int64_t));
    VP_CHECK_OK(vp_mesh_crossings(Sp, max_id, cnt));
    int64_t crossings = 0;
    for (int i = 0; i < max_id * max_id; i++) crossings += cnt[i];
    fprintf(stderr, "crossings between and within the %d tissue surfaces: %lld\n", max_id, (long long)crossings);
    VP_CHECK(crossings == 0);
    free(cnt);
    for (int T = 1; T <= max_id; T++) vp_mesh_free(&S[T]);
    free(S), free(Sp);
    *out = mm;
}

/* (a) UV sphere of radius R (nl latitude bands, nlon longitudes), equator at z = 0, and the disk
 * z = 0 (nd rings) sharing the equator's nodes: lower half tissue 1, upper half tissue 2. */
static void split_sphere(double R, int nlon, int nl, int nd, vp_mmesh *mm)
{
    int nrings = nl - 1, eq = nl / 2 - 1; /* ring index of the equator */
    int32_t np = 2 + nrings * nlon + (nd - 1) * nlon + 1;
    int32_t nt = 2 * nlon * (nl - 1) + nlon * (2 * nd - 1);
    vp_mmesh_init(mm);
    VP_CHECK_OK(vp_mesh_alloc(&mm->m, np, nt, 0));
    mm->side = malloc(2 * sizeof(uint16_t) * (size_t)nt);
    double *P = mm->m.P;
    int32_t south = 0, north = 1, base = 2, dbase = 2 + nrings * nlon, centre = np - 1;
    P[0] = 0, P[1] = 0, P[2] = -R, P[3] = 0, P[4] = 0, P[5] = R;
    for (int i = 0; i < nrings; i++) {
        double th = -M_PI / 2 + M_PI * (i + 1) / nl;
        for (int j = 0; j < nlon; j++) {
            double ph = 2 * M_PI * j / nlon, *p = P + 3 * (base + i * nlon + j);
            p[0] = R * cos(th) * cos(ph), p[1] = R * cos(th) * sin(ph), p[2] = i == eq ? 0 : R * sin(th);
        }
    }
    for (int r = 1; r < nd; r++) /* disk ring r at radius R r / nd, ring nd is the equator */
        for (int j = 0; j < nlon; j++) {
            double ph = 2 * M_PI * j / nlon, *p = P + 3 * (dbase + (r - 1) * nlon + j);
            p[0] = R * r / nd * cos(ph), p[1] = R * r / nd * sin(ph), p[2] = 0;
        }
    P[3 * centre] = P[3 * centre + 1] = P[3 * centre + 2] = 0;
    int32_t f = 0;
#define RING(i, j) (base + (i) * nlon + ((j) % nlon))
#define DISK(r, j) ((r) == 0 ? centre : (r) == nd ? RING(eq, j) : dbase + ((r) - 1) * nlon + ((j) % nlon))
#define FACE(a, b, c, s0, s1) \
    (mm->m.t[3 * f] = (a), mm->m.t[3 * f + 1] = (b), mm->m.t[3 * f + 2] = (c), mm->side[2 * f] = (s0), mm->side[2 * f + 1] = (s1), f++)
    for (int j = 0; j < nlon; j++) { /* outward (counter-clockwise from outside) */
        FACE(south, RING(0, j + 1), RING(0, j), 1, 0);
        FACE(north, RING(nrings - 1, j), RING(nrings - 1, j + 1), 2, 0);
        for (int i = 0; i + 1 < nrings; i++) {
            int tis = i < eq ? 1 : 2;
            FACE(RING(i, j), RING(i, j + 1), RING(i + 1, j + 1), tis, 0);
            FACE(RING(i, j), RING(i + 1, j + 1), RING(i + 1, j), tis, 0);
        }
        /* disk: normal +z, so tissue 1 (below) is behind */
        FACE(centre, DISK(1, j), DISK(1, j + 1), 1, 2);
        for (int r = 1; r < nd; r++) {
            FACE(DISK(r, j), DISK(r + 1, j), DISK(r + 1, j + 1), 1, 2);
            FACE(DISK(r, j), DISK(r + 1, j + 1), DISK(r, j + 1), 1, 2);
        }
    }
    VP_CHECK(f == nt);
}

int main(void)
{
    /* (a) analytic: the junction circle and the disk must stay exactly in the plane z = 0 */
    vp_mmesh A, Ad;
    double R = 15;
    split_sphere(R, 160, 80, 30, &A);
    int32_t *je0, *je1;
    int nj0 = junction_edges(&A, &je0);
    fprintf(stderr, "split sphere: %d faces, %d junction edges\n", A.m.nt, nj0);
    VP_CHECK(nj0 == 160);
    int32_t tga[3] = {0, 1500, 1500};
    decimate_and_check(&A, tga, 2, 1.0, &Ad);
    int nj1 = junction_edges(&Ad, &je1);
    double zmax = 0, rmin = R, rmax = 0;
    for (int i = 0; i < 2 * nj1; i++) {
        const double *p = Ad.m.P + 3 * je1[i];
        double r = sqrt(p[0] * p[0] + p[1] * p[1]);
        zmax = fmax(zmax, fabs(p[2])), rmin = fmin(rmin, r), rmax = fmax(rmax, r);
    }
    for (int32_t f = 0; f < Ad.m.nt; f++) /* the disk is flat: all of its nodes stay in the plane */
        if (Ad.side[2 * f] == 1 && Ad.side[2 * f + 1] == 2)
            for (int k = 0; k < 3; k++) zmax = fmax(zmax, fabs(Ad.m.P[3 * Ad.m.t[3 * f + k] + 2]));
    uint8_t *kind = malloc((size_t)Ad.m.np);
    VP_CHECK_OK(vp_mmesh_node_kinds(&Ad, kind));
    int ncurve = 0, ncorner = 0;
    for (int32_t v = 0; v < Ad.m.np; v++) ncurve += kind[v] == VP_MM_CURVE, ncorner += kind[v] == VP_MM_CORNER;
    fprintf(stderr, "junction after: %d edges, %d curve nodes, %d corners, |z| <= %.3g, radius %.3f..%.3f\n", nj1, ncurve,
            ncorner, zmax, rmin, rmax);
    VP_CHECK(nj1 >= 3 && nj1 < nj0);
    VP_CHECK(ncurve == nj1 && ncorner == 0); /* still one closed curve of curve nodes */
    VP_CHECK(zmax <= 1e-12);
    VP_CHECK(rmax <= R * (1 + 1e-6) && rmin >= R - 1.0); /* collapse points are float32 */
    free(kind), free(je0), free(je1);
    vp_mmesh_free(&A), vp_mmesh_free(&Ad);

    /* (b) voxels at 1 mm: ball r 12 split at x = 0 (1: x < 0, 2: x > 0) inside a shell of 3 to r 20 */
    vp_grid g = {48, 48, 48, {1, 1, 1}, {-23.5, -23.5, -23.5}};
    uint16_t *ids = calloc(vp_grid_count(&g), sizeof(uint16_t));
    for (int k = 0; k < g.nz; k++)
        for (int j = 0; j < g.ny; j++)
            for (int i = 0; i < g.nx; i++) {
                double p[3];
                vp_grid_to_world(&g, i, j, k, p);
                double r = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
                ids[vp_grid_index(&g, i, j, k)] = r <= 12 ? (p[0] < 0 ? 1 : 2) : r <= 20 ? 3 : 0;
            }
    vp_mmesh B, Bd;
    VP_CHECK_OK(vp_mmesh_extract(ids, &g, &B));
    free(ids);
    nj0 = junction_edges(&B, &je0);
    double xmax0 = 0;
    for (int i = 0; i < 2 * nj0; i++) xmax0 = fmax(xmax0, fabs(B.m.P[3 * je0[i]]));
    fprintf(stderr, "voxel ball: %d faces, %d junction edges, |x| <= %.4f on them\n", B.m.nt, nj0, xmax0);
    VP_CHECK(nj0 > 50 && xmax0 < 0.5);
    { /* the exact flat/crease stage alone: fewer faces, the same tissues (volumes, Hausdorff ~ 0) */
        vp_mmesh F;
        vp_mmesh_init(&F);
        VP_CHECK_OK(vp_mesh_copy(&F.m, &B.m));
        F.side = malloc(2 * sizeof(uint16_t) * (size_t)B.m.nt);
        memcpy(F.side, B.side, 2 * sizeof(uint16_t) * (size_t)B.m.nt);
        int64_t removed = 0;
        VP_CHECK_OK(vp_mmesh_flatten(&F, NULL, &removed));
        fprintf(stderr, "flatten: %d -> %d faces (%lld removed)\n", B.m.nt, F.m.nt, (long long)removed);
        VP_CHECK(removed == B.m.nt - F.m.nt && F.m.nt < B.m.nt / 2);
        for (int T = 1; T <= 3; T++) {
            vp_mesh a, b;
            vp_mesh_report rep;
            double hd;
            VP_CHECK_OK(vp_mmesh_tissue(&B, (uint16_t)T, &a));
            VP_CHECK_OK(vp_mmesh_tissue(&F, (uint16_t)T, &b));
            VP_CHECK_OK(vp_mesh_check(&b, &rep));
            VP_CHECK_OK(vp_mesh_hausdorff(&a, &b, &hd));
            VP_CHECK(vp_mesh_report_defects(&rep) == 0 && rep.self_intersections == 0);
            VP_CHECK_REL(vp_mesh_volume(&b), vp_mesh_volume(&a), 1e-9);
            VP_CHECK(hd < 1e-6);
            vp_mesh_free(&a), vp_mesh_free(&b);
        }
        vp_mmesh_free(&F);
    }
    int32_t tgb[4] = {0, 600, 600, 2000};
    decimate_and_check(&B, tgb, 3, 1.0, &Bd);
    nj1 = junction_edges(&Bd, &je1);
    double xmax = 0, dmax = 0;
    for (int i = 0; i < 2 * nj1; i++) {
        const double *p = Bd.m.P + 3 * je1[i];
        double d = INFINITY;
        for (int e = 0; e < nj0; e++) d = fmin(d, seg_dist(p, B.m.P + 3 * je0[2 * e], B.m.P + 3 * je0[2 * e + 1]));
        xmax = fmax(xmax, fabs(p[0])), dmax = fmax(dmax, d);
    }
    fprintf(stderr, "junction after: %d edges, |x| <= %.4f, distance to the original junction <= %.3f mm\n", nj1, xmax, dmax);
    VP_CHECK(nj1 >= 3 && nj1 < nj0);
    VP_CHECK(xmax <= xmax0 + 1e-5); /* chords of the junction stay in its slab (float32 points) */
    VP_CHECK(dmax <= 0.5);
    free(je0), free(je1);
    vp_mmesh_free(&B), vp_mmesh_free(&Bd);

    /* (c) random labels 0..3 (every junction configuration, tiny components, thin layers) down to
     * 10 % per tissue: every tissue still a closed, outward 2-manifold, no crossings anywhere (this
     * found components shrunk to inside-out tetrahedra) */
    vp_grid gn = {16, 16, 16, {1, 1, 1}, {0, 0, 0}};
    uint16_t *noise = calloc(vp_grid_count(&gn), sizeof(uint16_t));
    srand(7);
    for (int k = 1; k < 15; k++)
        for (int j = 1; j < 15; j++)
            for (int i = 1; i < 15; i++) noise[vp_grid_index(&gn, i, j, k)] = (uint16_t)(rand() % 4);
    vp_mmesh N;
    VP_CHECK_OK(vp_mmesh_extract(noise, &gn, &N));
    free(noise);
    int32_t tgn[4] = {0, 0, 0, 0};
    vp_mesh Sn[4];
    const vp_mesh *Snp[3];
    for (int T = 1; T <= 3; T++) {
        VP_CHECK_OK(vp_mmesh_tissue(&N, (uint16_t)T, &Sn[T]));
        tgn[T] = Sn[T].nt / 10;
        vp_mesh_free(&Sn[T]);
    }
    vp_decimate_report rn;
    VP_CHECK_OK(vp_mmesh_decimate(&N, tgn, 3, NULL, &rn));
    int64_t defects = 0, cn[9], crossings = 0;
    for (int T = 1; T <= 3; T++) {
        VP_CHECK_OK(vp_mmesh_tissue(&N, (uint16_t)T, &Sn[T]));
        Snp[T - 1] = &Sn[T];
        vp_mesh_report rep;
        VP_CHECK_OK(vp_mesh_check(&Sn[T], &rep));
        defects += vp_mesh_report_defects(&rep);
        VP_CHECK(Sn[T].nt < 5 * tgn[T]); /* well on the way, though topology stops it above 10 % */
    }
    VP_CHECK_OK(vp_mesh_crossings(Snp, 3, cn));
    for (int i = 0; i < 9; i++) crossings += cn[i];
    fprintf(stderr, "random labels: %d -> %d faces, tissues %d %d %d faces (targets %d %d %d), defects %lld, crossings %lld\n",
            rn.nt_before, rn.nt_after, Sn[1].nt, Sn[2].nt, Sn[3].nt, tgn[1], tgn[2], tgn[3], (long long)defects,
            (long long)crossings);
    VP_CHECK(defects == 0 && crossings == 0);
    for (int T = 1; T <= 3; T++) vp_mesh_free(&Sn[T]);
    vp_mmesh_free(&N);

    /* (d) blobs of three tissues in a shell (many junctions close together, so batch candidates
     * near a collapse taken before them, evaluated again, and candidates pushed in between) */
    vp_grid gb = {40, 40, 40, {1, 1, 1}, {0, 0, 0}};
    uint16_t *blobs = calloc(vp_grid_count(&gb), sizeof(uint16_t));
    srand(11);
    double ctr[12][3];
    for (int c = 0; c < 12; c++)
        for (int a = 0; a < 3; a++) ctr[c][a] = 8 + (rand() % 2400) / 100.0;
    for (int k = 2; k < 38; k++)
        for (int j = 2; j < 38; j++)
            for (int i = 2; i < 38; i++) {
                int best = 0;
                double d2 = INFINITY;
                for (int c = 0; c < 12; c++) {
                    double d = (i - ctr[c][0]) * (i - ctr[c][0]) + (j - ctr[c][1]) * (j - ctr[c][1]) + (k - ctr[c][2]) * (k - ctr[c][2]);
                    if (d < d2) d2 = d, best = c;
                }
                double r = sqrt((i - 19.5) * (i - 19.5) + (j - 19.5) * (j - 19.5) + (k - 19.5) * (k - 19.5));
                blobs[vp_grid_index(&gb, i, j, k)] = r < 17 ? (uint16_t)(1 + best % 3) : r < 18.5 ? 4 : 0;
            }
    int32_t tgd[5] = {0, 300, 300, 300, 600};
    vp_mmesh D1;
    const int sizes[3] = {1, 3, 64};
    for (int b = 0; b < 3; b++) {
        vp_mmesh Db;
        VP_CHECK_OK(vp_mmesh_extract(blobs, &gb, &Db));
        vp_decimate_opts bo = vp_decimate_defaults();
        bo.batch = sizes[b];
        vp_decimate_report rd;
        VP_CHECK_OK(vp_mmesh_decimate(&Db, tgd, 4, &bo, &rd));
        if (b == 0) {
            fprintf(stderr, "blobs: %d -> %d faces in batches of 1\n", rd.nt_before, rd.nt_after);
            VP_CHECK(rd.nt_after < rd.nt_before / 10);
            D1 = Db;
            continue;
        }
        int same = Db.m.np == D1.m.np && Db.m.nt == D1.m.nt &&
                   !memcmp(Db.m.P, D1.m.P, sizeof(double) * 3 * (size_t)D1.m.np) &&
                   !memcmp(Db.m.t, D1.m.t, sizeof(int32_t) * 3 * (size_t)D1.m.nt) &&
                   !memcmp(Db.side, D1.side, sizeof(uint16_t) * 2 * (size_t)D1.m.nt);
        fprintf(stderr, "blobs: batches of %d: %d faces, %s\n", sizes[b], Db.m.nt, same ? "the same mesh" : "a different mesh");
        VP_CHECK(same);
        vp_mmesh_free(&Db);
    }
    vp_mmesh_free(&D1);

    /* (e) the slab passes (the threshold lowered to 1000 faces for the blobs) give one mesh
     * whatever the number of threads: one thread takes every collapse itself; with three and five,
     * threads run out of slabs and help the slabs still going with their batch tests (tasks), which
     * must not change a collapse */
    {
        const int threads[3] = {1, 3, 5}, keep = omp_get_max_threads();
        vp_decimate_opts so = vp_decimate_defaults();
        so.slab_min = 1000;
        vp_mmesh E1;
        for (int r = 0; r < 3; r++) {
            vp_mmesh E;
            VP_CHECK_OK(vp_mmesh_extract(blobs, &gb, &E));
            omp_set_num_threads(threads[r]);
            int64_t flat;
            VP_CHECK_OK(vp_mmesh_flatten(&E, &so, &flat));
            vp_decimate_report re;
            VP_CHECK_OK(vp_mmesh_decimate(&E, tgd, 4, &so, &re));
            if (r == 0) {
                fprintf(stderr, "blobs on slabs: %lld faces flattened away, %d -> %d faces on 1 thread\n", (long long)flat,
                        re.nt_before, re.nt_after);
                VP_CHECK(flat > 0 && re.nt_before > 1000 && re.nt_after < re.nt_before / 4);
                E1 = E;
                continue;
            }
            int same = E.m.np == E1.m.np && E.m.nt == E1.m.nt && !memcmp(E.m.P, E1.m.P, sizeof(double) * 3 * (size_t)E1.m.np) &&
                       !memcmp(E.m.t, E1.m.t, sizeof(int32_t) * 3 * (size_t)E1.m.nt) &&
                       !memcmp(E.side, E1.side, sizeof(uint16_t) * 2 * (size_t)E1.m.nt);
            fprintf(stderr, "blobs on slabs, %d threads: %d faces, %s\n", threads[r], E.m.nt, same ? "the same mesh" : "a different mesh");
            VP_CHECK(same);
            vp_mmesh_free(&E);
        }
        omp_set_num_threads(keep);
        vp_mmesh_free(&E1);
    }
    free(blobs);

    { /* (f) one tissue, no junction: every collapse is of two regular nodes, on its volume plane */
        vp_mmesh S, Sd;
        vp_mmesh_init(&S);
        const double c[3] = {1.5, -2.0, 0.7};
        icosphere(&S.m, 15, c, 5);
        S.side = malloc(2 * sizeof(uint16_t) * (size_t)S.m.nt);
        for (int32_t f = 0; f < S.m.nt; f++) S.side[2 * f] = 1, S.side[2 * f + 1] = 0; /* outward: 1 behind */
        const int32_t tgs[2] = {0, 400};
        decimate_and_check(&S, tgs, 1, 1.0, &Sd);
        vp_mesh o, d;
        VP_CHECK_OK(vp_mmesh_tissue(&S, 1, &o));
        VP_CHECK_OK(vp_mmesh_tissue(&Sd, 1, &d));
        const double v0 = vp_mesh_volume(&o), v1 = vp_mesh_volume(&d);
        fprintf(stderr, "one-tissue sphere: %d -> %d faces, volume %.4f -> %.4f mm^3 (%+.2e)\n", o.nt, d.nt, v0, v1,
                v1 / v0 - 1);
        /* float32 collapse points move a node by at most 2^-24 of its coordinates (about 1e-6 mm
         * here) per collapse: far below 1e-5 of the volume over 20,000 collapses */
        VP_CHECK(fabs(v1 - v0) <= 1e-5 * v0);
        vp_mesh_free(&o), vp_mesh_free(&d);
        vp_mmesh_free(&S), vp_mmesh_free(&Sd);
    }
    VP_TEST_END();
}
