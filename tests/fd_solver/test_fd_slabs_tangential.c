/* Current ALONG a thin, highly conducting layer (a CSF-like slab, 2 S/m, 1.5 voxels thick,
 * between two poor conductors 0.0275 and 0.0756 S/m, the head phantom's brain and skull), with
 * the sub-voxel faces of fd_solver/face_geometry.c and face_moved.c: what the grid's tangential
 * conductance is against the continuum's. test_fd_slabs and test_fd_thin_layers check current
 * through layers; this is the other direction, the one a thin CSF shunts.
 *  1. A planar slab tilted by theta in the x-z plane, the box's x and z boundaries held at the
 *     exact potential phi = -(x cos theta + z sin theta) (a uniform field along the layer, the
 *     continuum solution in every layer), y without faces beyond the box (J_y = 0 is exact).
 *     The current through the x-planes of the box's middle half, less the poor conductors'
 *     exact share, over the slab's exact sigma t w: the grid's tangential slab conductance,
 *     averaged over offsets of the slab from the grid.
 *  2. A cylindrical shell (axis y) of the same layer round a poor core in a uniform transverse
 *     field (boundary held at the exact solution, (A r + B / r) cos theta in each layer): the
 *     core's field against the analytic one, the 2-D analogue of the brain field under the
 *     CSF (docs/validation.md).
 * Prints the table of docs/validation.md ("Tangential conduction of a thin layer") with
 * `test_fd_slabs_tangential table`; the test asserts what holds exactly (a homogeneous box is
 * exact for any tilt; a slab normal to the grid axis conducts as its cells' rows) and the
 * measured ranges. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "face_geom_internal.h"
#include "face_layers.h"
#include "face_links.h"
#include "vp_face_geom.h"
#include "vp_fd_system.h"
#include "vp_test.h"

#define H 1e-3 /* m; geometry in voxel units (mm) */

static const float SIG_LO = 0.0275f, SIG_SLAB = 2.0f, SIG_HI = 0.0756f; /* brain, CSF, skull (S/m) */

typedef struct {
    int n[3];
    int cyl;          /* 0: tilted slab, field along it; 1: cylindrical shell; 2: tilted slab, current across it */
    double theta;     /* slab tilt (rad) */
    double c[3];      /* slab: a point on its lower face; cylinder: axis point (x, z) */
    double t, r;      /* thickness; cylinder inner radius (voxels) */
    float sig[4];     /* by tissue id: 0 unused, 1 below/core, 2 slab/shell, 3 above/outside */
    double A[3], B[3]; /* cylinder: phi = (A r + B / r) cos(angle) in layer l */
} layer_case;

static int print_deficits; /* `slab ... deficits`: where the tangential conductance goes */
static int no_links;       /* `... nolinks`: the sub-voxel faces without the edge links */
static int no_layers;      /* `... nolayers`: without the layers between the centres */

static size_t cidx(const layer_case *L, int i, int j, int k) { return (size_t)i + L->n[0] * ((size_t)j + L->n[1] * (size_t)k); }

/* field f (0: lower interface, 1: upper) at voxel centre (i, k): negative below / inside */
static double field_value(const layer_case *L, int f, double x, double z)
{
    const double dx = x - L->c[0], dz = z - L->c[2];
    if (L->cyl == 1) return sqrt(dx * dx + dz * dz) - (L->r + f * L->t);
    return -sin(L->theta) * dx + cos(L->theta) * dz - f * L->t;
}

static double phi_exact(const layer_case *L, double x, double z)
{
    if (!L->cyl) return -(x * cos(L->theta) + z * sin(L->theta));
    if (L->cyl == 2) { /* unit current density along the normal: phi(s), s the height above the lower face */
        const double sn = field_value(L, 0, x, z);
        return sn < 0 ? -sn / L->sig[1] : sn < L->t ? -sn / L->sig[2] : -L->t / L->sig[2] - (sn - L->t) / L->sig[3];
    }
    const double dx = x - L->c[0], dz = z - L->c[2], r = sqrt(dx * dx + dz * dz);
    const int l = r < L->r ? 0 : r < L->r + L->t ? 1 : 2;
    return r > 0 ? (L->A[l] * r + L->B[l] / r) * (dx / r) : 0;
}

/* The cylinder's coefficients for a unit applied field along x: phi -> -x far away; phi and
 * sigma dphi/dr continuous at both radii (B[0] = 0, A[2] = -1), solved by Gaussian elimination. */
static void cylinder_coefficients(layer_case *L)
{
    const double a = L->r, b = L->r + L->t, s0 = L->sig[1], s1 = L->sig[2], s2 = L->sig[3];
    /* unknowns A0, A1, B1, B2 */
    double M[4][5] = {{a, -a, -1 / a, 0, 0},
                      {s0, -s1, s1 / (a * a), 0, 0},
                      {0, b, 1 / b, -1 / b, -b},
                      {0, s1, -s1 / (b * b), s2 / (b * b), -s2}};
    for (int p = 0; p < 4; p++) {
        int best = p;
        for (int q = p + 1; q < 4; q++)
            if (fabs(M[q][p]) > fabs(M[best][p])) best = q;
        for (int c = 0; c < 5; c++) {
            double x = M[p][c];
            M[p][c] = M[best][c], M[best][c] = x;
        }
        for (int q = 0; q < 4; q++) {
            if (q == p) continue;
            double f = M[q][p] / M[p][p];
            for (int c = 0; c < 5; c++) M[q][c] -= f * M[p][c];
        }
    }
    L->A[0] = M[0][4] / M[0][0], L->B[0] = 0;
    L->A[1] = M[1][4] / M[1][1], L->B[1] = M[2][4] / M[2][2];
    L->A[2] = -1, L->B[2] = M[3][4] / M[3][3];
}

typedef struct {
    double ratio;   /* slab: grid tangential slab conductance / exact; cylinder: core field / exact */
    double raw;     /* slab: total x-plane current / exact total */
    double lin;     /* slab: the ratio with the exact potential at the cell centres instead of the solve's */
} layer_result;

static layer_result solve_case(const layer_case *L, vp_face_scheme scheme)
{
    const int NX = L->n[0], NY = L->n[1], NZ = L->n[2];
    /* the geometry one voxel beyond the box on every side (the domain's cell (i,j,k) is its voxel
     * (i+1, j+1, k+1)): the faces on the box's sides read the level sets there, as a solve's
     * domain, grown by a margin, reads the volume's */
    const int gn[3] = {NX + 2, NY + 2, NZ + 2};
    vp_geometry geo;
    VP_CHECK_OK(vp_geometry_init(&geo, gn, 3.0));
    const int lo[3] = {0, 0, 0}, hi[3] = {gn[0] - 1, gn[1] - 1, gn[2] - 1};
    int fi[2];
    VP_CHECK_OK(vp_geometry_add_field(&geo, "lower", lo, hi, 1e4f, &fi[0]));
    VP_CHECK_OK(vp_geometry_add_field(&geo, "upper", lo, hi, 1e4f, &fi[1]));
    const int nb[3] = {(gn[0] + 7) / 8, (gn[1] + 7) / 8, (gn[2] + 7) / 8};
    for (int f = 0; f < 2; f++)
        for (int bk = 0; bk < nb[2]; bk++)
            for (int bj = 0; bj < nb[1]; bj++)
                for (int bi = 0; bi < nb[0]; bi++) {
                    float *b = vp_levelset_alloc_block(&geo.field[f].ls, bi, bj, bk);
                    for (int q = 0; q < 512; q++) {
                        const int i = 8 * bi + q % 8, k = 8 * bk + q / 64;
                        b[q] = (float)field_value(L, f, i - 1, k - 1);
                    }
                }
    vp_geom_cond below = {(uint8_t)fi[0], 0, 0.0f}, inside = {(uint8_t)fi[1], 0, 0.0f};
    VP_CHECK_OK(vp_geometry_add_rule(&geo, 1, 1, &below));
    VP_CHECK_OK(vp_geometry_add_rule(&geo, 2, 1, &inside));
    VP_CHECK_OK(vp_geometry_add_rule(&geo, 3, 0, NULL));
    VP_CHECK_OK(vp_geometry_finish(&geo, NULL));
    const size_t nc = (size_t)NX * NY * NZ;
    vp_domain d;
    memset(&d, 0, sizeof d);
    d.grid = (vp_grid){NX, NY, NZ, {1, 1, 1}, {0, 0, 0}};
    d.off[0] = d.off[1] = d.off[2] = 1;
    d.labels = calloc(nc, sizeof(uint16_t));
    d.owner = calloc(nc, 1);
    d.pad_id = 4;
    float sig_of[5] = {0, L->sig[1], L->sig[2], L->sig[3], 2.0f};
    float *sigma = malloc(sizeof(float) * nc);
    float v[VP_GEOM_MAX_FIELDS];
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++)
            for (int i = 0; i < NX; i++) {
                vp_geometry_values(&geo, i + 1, j + 1, k + 1, v);
                d.labels[cidx(L, i, j, k)] = vp_geometry_tissue(&geo, v);
                sigma[cidx(L, i, j, k)] = sig_of[d.labels[cidx(L, i, j, k)]];
            }
    vp_face_geom fg;
    vp_face_geom_init(&fg, &geo, &d, sig_of);
    /* the edge links, and the faces round them, as the solve makes them (fd_solver/face_links.c) */
    vp_face_links lk;
    memset(&lk, 0, sizeof lk);
    float *lg = NULL;
    uint64_t *keys = NULL;
    if (scheme == VP_FACES_SUBVOXEL && !no_links) {
        VP_CHECK_OK(vp_face_links_build(&geo, &d, sig_of, &lk));
        lg = malloc((lk.n + 1) * sizeof *lg);
        vp_face_links_g(&lk, sig_of, lg);
        VP_CHECK_OK(vp_face_links_faces(&lk, lg, &d, &keys, &fg.nlinked));
        fg.linked = keys;
    }
    /* the layers between the centres, as the solve makes them (fd_solver/face_layers.c) */
    vp_face_layer *ly = NULL;
    if (scheme == VP_FACES_SUBVOXEL && !no_layers) {
        VP_CHECK_OK(vp_face_layers_build(&fg, &ly, &fg.nlayers));
        fg.layers = ly, fg.layered = 1;
    }
    vp_fd_subvoxel sv;
    memset(&sv, 0, sizeof sv);
    sv.face_g = vp_face_geom_face_g;
    sv.face_ctx = &fg;
    vp_fd_system *s = NULL;
    const double h[3] = {H, H, H}, Aoh = H;
    VP_CHECK_OK(vp_fd_system_create(&s, L->n, h, sigma, scheme, scheme == VP_FACES_SUBVOXEL ? &sv : NULL));
    layer_result res = {NAN, NAN, NAN};
    if (!s) goto out;
    if (lk.n) VP_CHECK_OK(vp_fd_system_set_links(s, lk.n, lk.a, lk.c, lg));
    /* x and z boundaries: the outer half cell to the exact potential at the boundary face */
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++)
            for (int i = 0; i < NX; i++) {
                const size_t c = cidx(L, i, j, k);
                const double g = 2 * sigma[c] * Aoh;
                if (i == 0) VP_CHECK_OK(vp_fd_system_add_dirichlet(s, c, g, phi_exact(L, -0.5, k)));
                if (i == NX - 1) VP_CHECK_OK(vp_fd_system_add_dirichlet(s, c, g, phi_exact(L, NX - 0.5, k)));
                if (k == 0) VP_CHECK_OK(vp_fd_system_add_dirichlet(s, c, g, phi_exact(L, i, -0.5)));
                if (k == NZ - 1) VP_CHECK_OK(vp_fd_system_add_dirichlet(s, c, g, phi_exact(L, i, NZ - 0.5)));
            }
    if (print_deficits && scheme == VP_FACES_SUBVOXEL) {
        /* per axis over the middle (one y row), per unit length of the row: the series
         * conductances, the deficits the cut faces have, and what the faces received or kept */
        double ser[3] = {0}, avail[3] = {0}, placed[3] = {0}, plain[3] = {0};
        int ncut[3] = {0}, nrecv[3] = {0};
        for (int k = 1; k < NZ - 2; k++)
            for (int i = NX / 4; i < 3 * NX / 4; i++)
                for (int a = 0; a < 3; a += 2) {
                    const int j = 1;
                    vp_face_comp C;
                    vp_face_geom_compose(&fg, i, j, k, a, &C);
                    double r = 0;
                    for (int q = 0; q < C.n; q++) r += C.p[q].len / sig_of[C.p[q].tissue];
                    const double gs = C.aperture * fg.Aoh[a] / r, g = vp_face_geom_g(&fg, a, &C, sig_of);
                    ser[a] += gs / Aoh, placed[a] += (g - gs) / Aoh;
                    if (C.nd) nrecv[a]++;
                    if (C.n == 1) plain[a] += gs / Aoh;
                    vp_fg_vals vp = {0}, vq = {0};
                    vp_fg_donor dg;
                    vp_fg_donor_make(&fg, i, j, k, a, &C, &vp, &vq, &dg);
                    if (!dg.valid) continue;
                    double mean = 0;
                    for (int q = 0; q < dg.nw; q++) mean += dg.w[q].len * sig_of[dg.w[q].tissue];
                    const double D = dg.coef * (mean - 1 / r);
                    if (D > 0) avail[a] += D / Aoh, ncut[a]++;
                }
        for (int a = 0; a < 3; a += 2)
            printf("axis %d: series %.3f (faces of one tissue %.3f), deficits %.3f on %d cut faces, placed %.3f (%d receivers)\n",
                   a, ser[a], plain[a], avail[a], ncut[a], placed[a], nrecv[a]);
    }
    vp_fd_solve_opts o;
    vp_fd_solve_opts_default(&o);
    o.tol = 1e-11;
    o.max_iter = 2000;
    double *phi = malloc(sizeof(double) * nc);
    vp_fd_stats st;
    VP_CHECK_OK(vp_fd_solve(s, &o, phi, &st));
    if (!L->cyl) {
        /* current through the x-planes between i and i + 1 over the middle half, per unit
         * field; exact: sum over the column of sigma cos(theta) dz, the slab's share sigma t */
        const double ct = cos(L->theta);
        double I = 0, Il = 0;
        int np = 0;
        for (int i = NX / 4; i < 3 * NX / 4; i++, np++)
            for (int k = 0; k < NZ; k++)
                for (int j = 0; j < NY; j++) {
                    const size_t c = cidx(L, i, j, k);
                    I += vp_fd_system_face(s, 0, c) * (phi[c] - phi[c + 1]) / Aoh;
                    Il += vp_fd_system_face(s, 0, c) * (phi_exact(L, i, k) - phi_exact(L, i + 1, k)) / Aoh;
                }
        /* and the links across those planes (a link's cells are a and c, a < c in storage) */
        for (size_t q = 0; q < lk.n; q++) {
            const int ia = (int)(lk.a[q] % NX), ic = (int)(lk.c[q] % NX), ka = (int)(lk.a[q] / ((size_t)NX * NY)),
                      kc = (int)(lk.c[q] / ((size_t)NX * NY));
            if (ia == ic || (ia < ic ? ia : ic) < NX / 4 || (ia < ic ? ia : ic) >= 3 * NX / 4) continue;
            const double sgn = ia < ic ? 1 : -1;
            I += sgn * lg[q] * (phi[lk.a[q]] - phi[lk.c[q]]) / Aoh;
            Il += sgn * lg[q] * (phi_exact(L, ia, ka) - phi_exact(L, ic, kc)) / Aoh;
        }
        I /= np * NY, Il /= np * NY;
        /* exact, per plane x = i + 1/2: the slab's lower face at z0 = c_z + tan(theta) (x - c_x),
         * its upper at z0 + t / cos(theta), the column from -1/2 to NZ - 1/2 */
        double poor = 0;
        for (int i = NX / 4; i < 3 * NX / 4; i++) {
            const double z0 = L->c[2] + tan(L->theta) * (i + 0.5 - L->c[0]), z1 = z0 + L->t / ct;
            poor += ct * (L->sig[1] * (z0 + 0.5) + L->sig[3] * (NZ - 0.5 - z1));
        }
        poor /= np;
        const double slab = L->sig[2] * L->t;
        res.raw = I;
        res.ratio = (I - poor) / slab;
        res.lin = (Il - poor) / slab;
    } else if (L->cyl == 2) {
        /* the current through the z-planes a quarter and three quarters up, over the middle half
         * in x, against the exact J_z = cos(theta) per unit area */
        double I = 0;
        int np = 0;
        for (int kk = 0; kk < 2; kk++) {
            const int k = kk ? 3 * NZ / 4 : NZ / 4;
            for (int i = NX / 4; i < 3 * NX / 4; i++, np++)
                for (int j = 0; j < NY; j++) {
                    const size_t c = cidx(L, i, j, k);
                    I += vp_fd_system_face(s, 2, c) * (phi[c] - phi[c + (size_t)NX * NY]) / Aoh;
                }
            for (size_t q = 0; q < lk.n; q++) { /* the links across that plane */
                const int ka = (int)(lk.a[q] / ((size_t)NX * NY)), kc = (int)(lk.c[q] / ((size_t)NX * NY));
                const int ia = (int)(lk.a[q] % NX);
                if (ka == kc || (ka < kc ? ka : kc) != k || ia < NX / 4 || ia >= 3 * NX / 4) continue;
                I += (ka < kc ? 1 : -1) * lg[q] * (phi[lk.a[q]] - phi[lk.c[q]]) / Aoh;
            }
        }
        res.ratio = res.raw = I / (np * NY) / cos(L->theta);
    } else {
        /* the core's field: least-squares slope of phi along x over the cells well inside it */
        double sx = 0, sxx = 0, sp = 0, spx = 0;
        int n = 0;
        for (int k = 0; k < NZ; k++)
            for (int i = 0; i < NX; i++) {
                const double dx = i - L->c[0], dz = k - L->c[2];
                if (dx * dx + dz * dz > 0.64 * L->r * L->r) continue;
                const double p = phi[cidx(L, i, NY / 2, k)];
                sx += dx, sxx += dx * dx, sp += p, spx += p * dx, n++;
            }
        const double slope = (spx - sx * sp / n) / (sxx - sx * sx / n);
        res.ratio = slope / L->A[0];
        res.raw = -L->A[0]; /* the exact core field per unit applied field */
    }
    free(phi);
out:
    vp_face_links_free(&lk);
    free(lg), free(keys), free(ly);
    vp_fd_system_free(s);
    free(sigma), free(d.labels), free(d.owner);
    vp_geometry_free(&geo);
    return res;
}

static layer_case slab_case(double theta_deg, double offset, double t, const float *sig)
{
    layer_case L;
    memset(&L, 0, sizeof L);
    L.n[0] = 48, L.n[1] = 3, L.n[2] = 48;
    L.theta = theta_deg * M_PI / 180;
    L.c[0] = 24.0, L.c[2] = 23.0 + offset;
    L.t = t;
    memcpy(L.sig, sig, sizeof L.sig);
    return L;
}

/* the 4head sphere's brain radius 75 mm and CSF 3 mm at h mm, centre offset by off voxels */
static layer_case cylinder_case(double h, double off)
{
    layer_case L;
    memset(&L, 0, sizeof L);
    L.cyl = 1;
    L.r = 75 / h, L.t = 3 / h;
    const int half = (int)ceil(1.3 * (L.r + L.t)) + 1;
    L.n[0] = L.n[2] = 2 * half, L.n[1] = 3;
    L.c[0] = half - 0.5 + off, L.c[2] = half - 0.5 + 0.61 * off;
    L.sig[1] = SIG_LO, L.sig[2] = SIG_SLAB, L.sig[3] = SIG_HI;
    cylinder_coefficients(&L);
    return L;
}

static const double OFFSETS[] = {0.0, 0.2, 0.4, 0.6, 0.8};
#define NOFF (sizeof OFFSETS / sizeof OFFSETS[0])

/* mean, min and max over the offsets of the slab conductance ratio */
static void slab_row(double theta, double t, vp_face_scheme scheme, double out[4])
{
    const float sig[4] = {0, SIG_LO, SIG_SLAB, SIG_HI};
    out[0] = 0, out[1] = INFINITY, out[2] = -INFINITY, out[3] = 0;
    for (size_t q = 0; q < NOFF; q++) {
        layer_case L = slab_case(theta, OFFSETS[q], t, sig);
        const layer_result x = solve_case(&L, scheme);
        const double r = x.ratio;
        out[0] += r / NOFF, out[1] = fmin(out[1], r), out[2] = fmax(out[2], r), out[3] += x.lin / NOFF;
    }
}

static void cylinder_row(double h, vp_face_scheme scheme, double out[3])
{
    out[0] = 0, out[1] = INFINITY, out[2] = -INFINITY;
    static const double off[] = {0.0, 0.25, 0.5};
    for (int q = 0; q < 3; q++) {
        layer_case L = cylinder_case(h, off[q]);
        const double r = solve_case(&L, scheme).ratio;
        out[0] += r / 3, out[1] = fmin(out[1], r), out[2] = fmax(out[2], r);
    }
}

/* a resistive slab (0.01 S/m, t voxels) between a scalp (0.465) and a CSF (2.0), current across */
static void across_row(double theta, double t, vp_face_scheme scheme, double out[3])
{
    const float sig[4] = {0, 0.465f, 0.01f, 2.0f};
    out[0] = 0, out[1] = INFINITY, out[2] = -INFINITY;
    for (size_t q = 0; q < NOFF; q++) {
        layer_case L = slab_case(theta, OFFSETS[q], t, sig);
        L.cyl = 2;
        const double r = solve_case(&L, scheme).ratio;
        out[0] += r / NOFF, out[1] = fmin(out[1], r), out[2] = fmax(out[2], r);
    }
}

static void print_table(void)
{
    static const double thetas[] = {0, 10, 20, 30, 45};
    printf("| slab | theta (deg) | subvoxel mean | subvoxel min..max | subvoxel, exact phi | harmonic mean | harmonic min..max |\n");
    printf("|---|---|---|---|---|---|---|\n");
    for (int a = 0; a < 4; a++) {
        const double t = a == 0 ? 0.75 : a == 1 ? 1.0 : a == 2 ? 1.5 : 2.0;
        for (size_t b = 0; b < sizeof thetas / sizeof thetas[0]; b++) {
            double sv[4], hm[4];
            slab_row(thetas[b], t, VP_FACES_SUBVOXEL, sv);
            slab_row(thetas[b], t, VP_FACES_HARMONIC, hm);
            printf("| %.2f vox | %.0f | %.3f | %.3f..%.3f | %.3f | %.3f | %.3f..%.3f |\n", t, thetas[b], sv[0], sv[1], sv[2],
                   sv[3], hm[0], hm[1], hm[2]);
        }
    }
    printf("\n| resistive slab, current across | theta (deg) | subvoxel mean | min..max | harmonic mean | min..max |\n");
    printf("|---|---|---|---|---|---|\n");
    for (int a = 0; a < 2; a++) {
        const double t = a == 0 ? 1.5 : 3.0;
        for (size_t b = 0; b < sizeof thetas / sizeof thetas[0]; b++) {
            double sv[3], hm[3];
            across_row(thetas[b], t, VP_FACES_SUBVOXEL, sv);
            across_row(thetas[b], t, VP_FACES_HARMONIC, hm);
            printf("| %.1f vox | %.0f | %.4f | %.4f..%.4f | %.4f | %.4f..%.4f |\n", t, thetas[b], sv[0], sv[1], sv[2], hm[0],
                   hm[1], hm[2]);
        }
    }
    printf("\n| cylinder h (mm) | core field / exact subvoxel | min..max | harmonic | min..max |\n|---|---|---|---|---|\n");
    for (int q = 0; q < 3; q++) {
        const double h = q == 0 ? 4 : q == 1 ? 2 : 1;
        double sv[3], hm[3];
        cylinder_row(h, VP_FACES_SUBVOXEL, sv);
        cylinder_row(h, VP_FACES_HARMONIC, hm);
        printf("| %.0f | %.3f | %.3f..%.3f | %.3f | %.3f..%.3f |\n", h, sv[0], sv[1], sv[2], hm[0], hm[1], hm[2]);
    }
}

int main(int argc, char **argv)
{
    for (int q = 0; q < 2; q++) { /* (either order) */
        if (argc > 1 && !strcmp(argv[argc - 1], "nolinks")) no_links = 1, argc--;
        if (argc > 1 && !strcmp(argv[argc - 1], "nolayers")) no_layers = 1, argc--;
    }
    if (argc > 2 && !strcmp(argv[1], "slab")) { /* one case: slab THETA [T [OFFSET [deficits|harmonic]]] */
        const float sig[4] = {0, SIG_LO, SIG_SLAB, SIG_HI};
        layer_case L = slab_case(atof(argv[2]), argc > 4 ? atof(argv[4]) : 0, argc > 3 ? atof(argv[3]) : 1.5, sig);
        print_deficits = argc > 5 && !strcmp(argv[5], "deficits");
        layer_result r = solve_case(&L, argc > 5 && !strcmp(argv[5], "harmonic") ? VP_FACES_HARMONIC : VP_FACES_SUBVOXEL);
        printf("ratio %.4f (exact phi %.4f)\n", r.ratio, r.lin);
        VP_TEST_END();
    }
    if (argc > 2 && !strcmp(argv[1], "cyl")) { /* one cylinder resolution: cyl H [harmonic] */
        double r[3];
        cylinder_row(atof(argv[2]), argc > 3 ? VP_FACES_HARMONIC : VP_FACES_SUBVOXEL, r);
        printf("core field / exact %.4f (%.4f..%.4f)\n", r[0], r[1], r[2]);
        VP_TEST_END();
    }
    if (argc > 2 && !strcmp(argv[1], "across")) { /* across THETA T [harmonic] */
        double r[3];
        across_row(atof(argv[2]), argc > 3 ? atof(argv[3]) : 1.5, argc > 4 ? VP_FACES_HARMONIC : VP_FACES_SUBVOXEL, r);
        printf("through-current / exact %.4f (%.4f..%.4f)\n", r[0], r[1], r[2]);
        VP_TEST_END();
    }
    if (argc > 1 && !strcmp(argv[1], "table")) {
        print_table();
        VP_TEST_END();
    }
    /* a homogeneous box is exact at any tilt: the linear potential solves the grid's equations */
    const float same[4] = {0, 0.3f, 0.3f, 0.3f};
    for (int th = 0; th <= 45; th += 15) {
        layer_case L = slab_case(th, 0.3, 1.5, same);
        layer_result r = solve_case(&L, VP_FACES_SUBVOXEL);
        VP_CHECK_REL(r.ratio, 1.0, 1e-6);
    }
    /* a grid-aligned slab conducts along itself as the rows of cells whose centres it holds */
    const float sig[4] = {0, SIG_LO, SIG_SLAB, SIG_HI};
    for (size_t q = 0; q < NOFF; q++) {
        layer_case L = slab_case(0, OFFSETS[q], 1.5, sig);
        const layer_result r = solve_case(&L, VP_FACES_SUBVOXEL);
        double rows = 0; /* the exact column is sigma over lengths; the grid's, sigma of each centre */
        for (int k = 0; k < L.n[2]; k++) {
            const double z = k - L.c[2];
            rows += z < 0 ? SIG_LO : z < L.t ? SIG_SLAB : SIG_HI;
        }
        VP_CHECK_REL(r.raw, rows, 1e-6);
    }
    /* a 1.5-voxel layer tilted 10-30 degrees keeps at least 89% of its tangential conductance
     * (0.91-0.97 measured, the harmonic faces 0.59-0.78) */
    for (int th = 10; th <= 30; th += 10) {
        double r[4];
        slab_row(th, 1.5, VP_FACES_SUBVOXEL, r);
        printf("slab 1.5 voxels at %d degrees: tangential conductance %.3f of the slab's (%.3f..%.3f)\n", th, r[0], r[1], r[2]);
        VP_CHECK(r[0] >= 0.89);
    }
    /* a layer one voxel thin, whose cells touch only through edges between the staircase's steps,
     * conducts along itself through the edge links: 0.98-0.99 of the slab at 10-30 degrees
     * (0.89-1.06 over the offsets) and 1.09 at 45 (0.97-1.27); without the links 0.50-0.82 */
    for (int th = 10; th <= 45; th += th == 30 ? 15 : 10) {
        double r[4];
        slab_row(th, 1.0, VP_FACES_SUBVOXEL, r);
        printf("slab 1 voxel at %d degrees: tangential conductance %.3f of the slab's (%.3f..%.3f)\n", th, r[0], r[1], r[2]);
        if (th < 45) VP_CHECK(r[0] >= 0.95 && r[0] <= 1.05 && r[1] >= 0.88 && r[2] <= 1.08);
        else VP_CHECK(r[0] >= 0.95 && r[0] <= 1.15);
    }
    /* a layer of 0.75 voxels, which falls between the centres where its steps skip a column,
     * conducts along itself through the faces beside the nearer centre: 0.77-0.84 of the slab at
     * 10-30 degrees (0.74-0.88 over the offsets); without them 0.30-0.58 */
    for (int th = 10; th <= 30; th += 10) {
        double r[4];
        slab_row(th, 0.75, VP_FACES_SUBVOXEL, r);
        printf("slab 0.75 voxels at %d degrees: tangential conductance %.3f of the slab's (%.3f..%.3f)\n", th, r[0], r[1],
               r[2]);
        VP_CHECK(r[0] >= 0.75 && r[1] >= 0.7 && r[2] <= 1.0);
    }
    /* and a resistive layer between conductors keeps its through-resistance within 2% (the
     * harmonic faces: 7% too little at 10-30 degrees) */
    for (int th = 10; th <= 45; th += 35) {
        double r[3];
        across_row(th, 1.5, VP_FACES_SUBVOXEL, r);
        printf("resistive slab 1.5 voxels at %d degrees: through-current %.4f of the exact (%.4f..%.4f)\n", th, r[0], r[1],
               r[2]);
        VP_CHECK(r[1] >= 0.98 && r[2] <= 1.02);
    }
    /* the core under the shell at 2 mm: within 2.5% of the analytic field at every offset
     * (1.002-1.017 measured, harmonic 1.079-1.096) */
    double c[3];
    cylinder_row(2, VP_FACES_SUBVOXEL, c);
    printf("cylinder at 2 mm: core field %.4f of the exact (%.4f..%.4f)\n", c[0], c[1], c[2]);
    VP_CHECK(c[1] >= 0.975 && c[2] <= 1.025);
    VP_TEST_END();
}
