/* Fields at voxel centres from the solved potential, computed row by row when asked (nothing is
 * stored: metrics, figures and writers each take the rows they need), and the power pass that
 * gives the dissipated power and the exact voltage responses.
 * Per axis, J_a at a voxel is sigma times the potential difference to its same-tissue neighbours
 * (the central difference inside a tissue; one-sided where the other neighbour is another
 * tissue, air or an electrode face), and where neither neighbour is of its tissue (thin layers)
 * the current density through the face whose conductance is nearer the voxel's own tissue's
 * (the mean of the two faces where they are alike, or one side is air or an electrode);
 * E = J / sigma. Both are NaN outside the solve (air, non-conducting tissue, parts without an
 * electrode). Through a face inside a tissue J is sigma dphi / h even where the face also holds
 * a neighbouring layer's moved conductance (that current is the layer's); elsewhere this is the
 * face current density of the conserved system, read on the voxel's own side of every interface.
 * Voltage response (docs/solver.md): with fixed electrode currents, P = I^T Z I and
 * dP/dsigma_k = -sum_faces (dphi)^2 dg/dsigma_k (adjoint/Tellegen), so
 * S_k = -(sigma_k/V0) dV0/dsigma_k = sigma_k sum_faces (dphi)^2 dg/dsigma_k / P; the power of a
 * face is split between its tissues in the same proportions (power_W = S P). */
#include "face_layers.h"
#include "solve_electrodes.h"
#include "solve_part.h"
#include "face_links.h"
#include "vp_face_geom.h"
#include "vp_metrics_box.h"
#include "vp_solve.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

double vp_solution_phi(const vp_solution *sol, size_t cell)
{
    size_t x = vp_fd_system_index(sol->sys, cell);
    return x ? sol->phi[x] : NAN;
}

/* A boundary-condition face: the current (A) leaving `cell` through its face on side dir of axis. */
typedef struct {
    size_t cell;
    int8_t axis, dir;
    double out_A;
} bc_flux;

/* An edge link's current through one of its cells, as the cell's J takes it: a current I from
 * link cell A to C = A + d (d: a unit step along two axes) moves I |d| through the cells, half of
 * it in each, J += I d_a / (2 A_a) along each axis a, as a face's current I counts half in each
 * of its two cells' mean. */
typedef struct {
    size_t cell;
    float dJ[3];
} link_flux;

struct vp_field_rows {
    const vp_solution *sol;
    bc_flux *bc;  /* sorted by cell */
    size_t nbc;
    link_flux *lk; /* sorted by cell */
    size_t nlk;
    double area[3];
    int general_only; /* every cell through cell_general (vp_field_rows_general_only) */
};

static int cmp_bc(const void *a, const void *b)
{
    size_t x = ((const bc_flux *)a)->cell, y = ((const bc_flux *)b)->cell;
    return (x > y) - (x < y);
}

/* Current leaving the body through electrode e's face i: the Dirichlet conductance times the
 * drop to the electrode (voltage BC), or the face's share of the injected current. */
static double bc_out(const vp_solution *sol, int e, size_t i, double atot)
{
    const vp_pad *p = &sol->el[e].pad;
    const vp_bc_face *f = &p->outer[i];
    const vp_grid *g = &sol->dom.grid;
    double A = vp_face_area_m2(g, f->axis);
    if (sol->bc == VP_BC_CURRENT) return -sol->el[e].spec.current_A * A / atot;
    return vp_electrode_outer_g(sol, sol->sigma_of_id, e, i) * (sol->phi[sol->el[e].outer_x[i]] - sol->el[e].voltage_V);
}

static int cmp_lk(const void *a, const void *b)
{
    size_t x = ((const link_flux *)a)->cell, y = ((const link_flux *)b)->cell;
    return (x > y) - (x < y);
}

/* fr->lk from the solve's links that carried current (the system's, with their cells in the
 * domain from sol->links) */
static int link_fluxes(const vp_solution *sol, vp_field_rows *fr)
{
    if (!sol->links || !sol->sys) return 0;
    const size_t *a, *c, *src;
    const float *g;
    const size_t n = vp_fd_system_links(sol->sys, &a, &c, &g, &src);
    if (!n) return 0;
    if (!(fr->lk = malloc(2 * n * sizeof *fr->lk))) return -1;
    const vp_grid *gr = &sol->dom.grid;
    const size_t nx = (size_t)gr->nx, nxy = nx * (size_t)gr->ny;
    for (size_t q = 0; q < n; q++) {
        const double I = g[q] * (sol->phi[a[q]] - sol->phi[c[q]]);
        if (!(g[q] > 0) || !isfinite(I)) continue;
        const size_t xa = sol->links->a[src[q]], xc = sol->links->c[src[q]];
        const long d[3] = {(long)(xc % nx) - (long)(xa % nx), (long)(xc / nx % (size_t)gr->ny) - (long)(xa / nx % (size_t)gr->ny),
                           (long)(xc / nxy) - (long)(xa / nxy)};
        link_flux f = {xa, {0, 0, 0}};
        for (int e = 0; e < 3; e++) f.dJ[e] = (float)(0.5 * I * (double)d[e] / fr->area[e]);
        fr->lk[fr->nlk++] = f;
        f.cell = xc;
        fr->lk[fr->nlk++] = f;
    }
    qsort(fr->lk, fr->nlk, sizeof *fr->lk, cmp_lk);
    return 0;
}

vp_status vp_field_rows_init(const vp_solution *sol, vp_field_rows **out)
{
    vp_field_rows *fr = calloc(1, sizeof *fr);
    size_t n = 0;
    for (int e = 0; e < sol->n_el; e++) n += sol->el[e].pad.n_outer;
    if (fr) fr->bc = malloc((n ? n : 1) * sizeof *fr->bc);
    if (!fr || !fr->bc) {
        free(fr);
        return vp_error_set(VP_ERR_MEM, "fields: out of memory");
    }
    fr->sol = sol;
    for (int a = 0; a < 3; a++) fr->area[a] = vp_face_area_m2(&sol->dom.grid, a);
    for (int e = 0; e < sol->n_el; e++) {
        const vp_pad *p = &sol->el[e].pad;
        double atot = 0;
        for (size_t i = 0; i < p->n_outer; i++) atot += fr->area[p->outer[i].axis];
        for (size_t i = 0; i < p->n_outer; i++)
            fr->bc[fr->nbc++] = (bc_flux){p->outer[i].cell, p->outer[i].axis, p->outer[i].dir, bc_out(sol, e, i, atot)};
    }
    qsort(fr->bc, fr->nbc, sizeof *fr->bc, cmp_bc);
    if (link_fluxes(sol, fr)) {
        vp_field_rows_free(fr);
        return vp_error_set(VP_ERR_MEM, "fields: out of memory");
    }
    *out = fr;
    return VP_OK;
}

void vp_field_rows_general_only(vp_field_rows *fr, int on)
{
    fr->general_only = on;
}

void vp_field_rows_free(vp_field_rows *fr)
{
    if (!fr) return;
    free(fr->bc), free(fr->lk);
    free(fr);
}

/* Two faces' conductances count as alike within this ratio (log): the thin-layer rule of
 * vp_field_rows_get then averages them. */
#define LIKE_LOG 0.1

/* A row of the solve as the field pass reads it: potential and face conductances of its stored
 * span (len 0: no stored cell). */
typedef struct {
    int i0, len;
    const double *phi;
    const float *g[3];
} row_view;

static void row_at(const vp_solution *sol, int j, int k, row_view *r)
{
    const vp_grid *g = &sol->dom.grid;
    r->len = 0;
    if (j < 0 || k < 0 || j >= g->ny || k >= g->nz) return;
    size_t first;
    int i0;
    int len = vp_fd_system_row_span(sol->sys, j, k, &i0, &first);
    if (!len) return;
    const float *gg[3];
    vp_fd_system_row(sol->sys, j, k, &i0, gg);
    r->i0 = i0, r->len = len, r->phi = sol->phi + first;
    for (int a = 0; a < 3; a++) r->g[a] = gg[a];
}

static inline double row_phi(const row_view *r, int i)
{
    return i >= r->i0 && i < r->i0 + r->len ? r->phi[i - r->i0] : NAN;
}

/* What the field pass of one row (j, k) reads: the row and its four neighbour rows, the labels
 * (cell i of the row is lab[lrow + i]; unsigned arithmetic: lrow wraps below 0 when the box
 * starts past i = 0) and their strides, face area over centre distance (m) per axis */
typedef struct {
    const vp_field_rows *fr;
    const uint16_t *lab;
    size_t row, lrow, sy, sz;
    row_view R, Ym, Yp, Zm, Zp;
    double aoh[3];
} row_pass;

/* The edge links' currents through grid cell c added to its J (and E = J / sigma: inv = 1 / sigma) */
static void link_add(const vp_field_rows *fr, size_t c, float inv, float *Jc, float *Ec)
{
    size_t lo = 0, hi = fr->nlk;
    while (lo < hi) {
        const size_t m = lo + (hi - lo) / 2;
        if (fr->lk[m].cell < c) lo = m + 1;
        else hi = m;
    }
    for (; lo < fr->nlk && fr->lk[lo].cell == c; lo++)
        for (int a = 0; a < 3; a++) {
            Jc[a] += fr->lk[lo].dJ[a];
            if (Ec) Ec[a] = Jc[a] * inv;
        }
}

/* J (and E) of stored cell i of the row, any case: lo is the first boundary face of a cell >= i,
 * and is moved past cell i's */
static void cell_general(const row_pass *x, int i, size_t *plo, float *Jc, float *Ec)
{
    const vp_field_rows *fr = x->fr;
    const vp_solution *sol = fr->sol;
    const vp_grid *g = &sol->dom.grid;
    const uint16_t *lab = x->lab;
    const row_view *R = &x->R;
    const size_t c = x->row + (size_t)i, lc = x->lrow + (size_t)i; /* the cell in the grid, in the labels */
    size_t lo = *plo;
    double pc = row_phi(R, i);
    if (!isfinite(pc)) {
        for (int a = 0; a < 3; a++) {
            Jc[a] = NAN;
            if (Ec) Ec[a] = NAN;
        }
        while (lo < fr->nbc && fr->bc[lo].cell <= c) lo++;
        *plo = lo;
        return;
    }
    const int t = i - R->i0;
    /* face currents (A) in the + direction of each axis through the cell's + and - faces */
    double fp[3] = {0, 0, 0}, fm[3] = {0, 0, 0};
    double gp[3] = {0, 0, 0}, gm[3] = {0, 0, 0}; /* the two faces' conductances (S), 0: no face */
    int sp[3] = {0, 0, 0}, sm[3] = {0, 0, 0};
    double pn = row_phi(R, i + 1), pm = row_phi(R, i - 1);
    if (isfinite(pn)) gp[0] = R->g[0][t], fp[0] = gp[0] * (pc - pn), sp[0] = lab[lc + 1] == lab[lc];
    if (isfinite(pm)) gm[0] = R->g[0][t - 1], fm[0] = gm[0] * (pm - pc), sm[0] = lab[lc - 1] == lab[lc];
    const row_view *nb[2][2] = {{&x->Ym, &x->Yp}, {&x->Zm, &x->Zp}};
    const size_t st[2] = {x->sy, x->sz};
    for (int q = 0; q < 2; q++) {
        const row_view *M = nb[q][0], *P = nb[q][1];
        double pp = row_phi(P, i), pq = row_phi(M, i);
        if (isfinite(pp))
            gp[1 + q] = R->g[1 + q][t], fp[1 + q] = gp[1 + q] * (pc - pp), sp[1 + q] = lab[lc + st[q]] == lab[lc];
        if (isfinite(pq))
            gm[1 + q] = M->g[1 + q][i - M->i0], fm[1 + q] = gm[1 + q] * (pq - pc), sm[1 + q] = lab[lc - st[q]] == lab[lc];
    }
    const double sc = sol->sigma_of_id[lab[lc]];
    for (int a = 0; a < 3; a++) {
        /* a face between two cells of the tissue that carries more than the tissue's own
         * sigma A / h carries a neighbouring layer's moved tangential conductance
         * (docs/solver.md, "Sub-voxel interfaces"): that current is the layer's, and the
         * tissue's own is sigma A / h times the potential difference */
        const double gs = sc * x->aoh[a];
        if (sp[a] && gp[a] > gs) fp[a] *= gs / gp[a];
        if (sm[a] && gm[a] > gs) fm[a] *= gs / gm[a];
    }
    for (; lo < fr->nbc && fr->bc[lo].cell <= c; lo++) {
        if (fr->bc[lo].cell != c) continue;
        const bc_flux *b = &fr->bc[lo];
        if (b->dir > 0) fp[b->axis] += b->out_A, gp[b->axis] = 0;
        else fm[b->axis] -= b->out_A, gm[b->axis] = 0; /* leaving through the - face: a current in the - direction */
    }
    *plo = lo;
    const float inv = 1.0f / sol->sigma_of_id[lab[lc]];
    for (int a = 0; a < 3; a++) {
        double dp = fp[a] / fr->area[a], dm = fm[a] / fr->area[a];
        double Ja = sp[a] == sm[a] ? 0.5 * (dp + dm) : sp[a] ? dp : dm;
        if (!sp[a] && !sm[a] && gp[a] > 0 && gm[a] > 0) {
            /* a layer one voxel thin along a, between two other tissues: a current across it
             * passes both faces alike, a current along it (axis a tangential) passes the
             * face towards a better conductor as that conductor's current (grey matter
             * beside CSF). The face whose conductance is nearer sigma A / h of the voxel's
             * own tissue is right in both cases. */
            const double g0 = sol->sigma_of_id[lab[lc]] * fr->area[a] / (g->spacing_mm[a] * 1e-3);
            const double lp = fabs(log(gp[a] / g0)), lm = fabs(log(gm[a] / g0));
            if (fabs(lp - lm) > LIKE_LOG) Ja = lp < lm ? dp : dm;
        }
        Jc[a] = (float)Ja;
        if (Ec) Ec[a] = (float)Ja * inv;
    }
    if (fr->nlk) link_add(fr, c, inv, Jc, Ec);
}

/* The common cells, most of a head's: their six neighbours stored (cells i .. e - 1 lie where the
 * row stores i - 1 .. i + 1 and the four neighbour rows store i, and have no boundary face: the
 * caller's run), finite and of their tissue. For them cell_general has sp = sm = 1 on every axis
 * and no boundary flux, and its J_a is 0.5 (fp / A + fm / A) with fp = g+ (pc - pn),
 * fm = g- (pm - pc), each times gs / g where g > gs: the same operations in the same order here,
 * so the same bits. The views' pointers and offsets are kept out of the loop, and gs and 1/sigma
 * per run of a tissue. J and E as vp_field_rows_get's (cell i0 first); returns the first cell of
 * i .. e - 1 that is not such a cell (e: none). */
static int common_run(const row_pass *x, int i, int e, int i0, float *J, float *E)
{
    const double *pr = x->R.phi, *pym = x->Ym.phi, *pyp = x->Yp.phi, *pzm = x->Zm.phi, *pzp = x->Zp.phi;
    const int oR = x->R.i0, oym = x->Ym.i0, oyp = x->Yp.i0, ozm = x->Zm.i0, ozp = x->Zp.i0;
    const float *gx = x->R.g[0], *gy = x->R.g[1], *gz = x->R.g[2], *gym = x->Ym.g[1], *gzm = x->Zm.g[2];
    const uint16_t *lab = x->lab;
    const size_t lrow = x->lrow;
    const ptrdiff_t sy = (ptrdiff_t)x->sy, sz = (ptrdiff_t)x->sz;
    const float *sig = x->fr->sol->sigma_of_id;
    const double area[3] = {x->fr->area[0], x->fr->area[1], x->fr->area[2]};
    int cl = -1; /* the tissue of gs and inv (none yet) */
    double gs[3] = {0, 0, 0};
    float inv = 0;
    for (; i < e; i++) {
        const int t = i - oR;
        const double pc = pr[t];
        const double dp[3] = {pc - pr[t + 1], pc - pyp[i - oyp], pc - pzp[i - ozp]};
        const double dm[3] = {pr[t - 1] - pc, pym[i - oym] - pc, pzm[i - ozm] - pc};
        /* a NaN or infinite potential among the seven makes the sum NaN or infinite (a sum that
         * overflows from finite ones only sends the cell to the general code) */
        if (!isfinite(dp[0] + dp[1] + dp[2] + dm[0] + dm[1] + dm[2])) break;
        const uint16_t *l = lab + (lrow + (size_t)i), l0 = l[0]; /* the sum first: lrow may wrap */
        if ((l[1] ^ l0) | (l[-1] ^ l0) | (l[sy] ^ l0) | (l[-sy] ^ l0) | (l[sz] ^ l0) | (l[-sz] ^ l0)) break;
        if (l0 != cl) {
            const double sc = sig[l0];
            for (int a = 0; a < 3; a++) gs[a] = sc * x->aoh[a];
            inv = 1.0f / sig[l0], cl = l0;
        }
        const double gp[3] = {gx[t], gy[t], gz[t]}, gm[3] = {gx[t - 1], gym[i - oym], gzm[i - ozm]};
        float *Jc = J + 3 * (size_t)(i - i0), *Ec = E ? E + 3 * (size_t)(i - i0) : NULL;
        for (int a = 0; a < 3; a++) {
            double fp = gp[a] * dp[a], fm = gm[a] * dm[a];
            if (gp[a] > gs[a]) fp *= gs[a] / gp[a];
            if (gm[a] > gs[a]) fm *= gs[a] / gm[a];
            const double Ja = 0.5 * (fp / area[a] + fm / area[a]);
            Jc[a] = (float)Ja;
            if (Ec) Ec[a] = (float)Ja * inv;
        }
    }
    return i;
}

static inline int imax(int a, int b) { return a > b ? a : b; }
static inline int imin(int a, int b) { return a < b ? a : b; }

void vp_field_rows_get(const vp_field_rows *fr, int j, int k, int i0, int i1, float *J, float *E)
{
    const vp_solution *sol = fr->sol;
    const vp_grid *g = &sol->dom.grid;
    row_pass x = {.fr = fr, .row = vp_grid_index(g, 0, j, k)};
    /* the labels of the domain or of this rank's box of it (solve_part.h) */
    const vp_geometry *vg;
    int vlo[3];
    const vp_domain *vd = vp_solve_domain_view(sol, &vg, vlo);
    x.lab = vd->labels;
    x.sy = (size_t)vd->grid.nx, x.sz = (size_t)vd->grid.nx * vd->grid.ny;
    x.lrow = vp_grid_index(&vd->grid, 0, j - vlo[1], k - vlo[2]) - (size_t)vlo[0];
    const row_view *R = &x.R;
    row_at(sol, j, k, &x.R);
    row_at(sol, j - 1, k, &x.Ym), row_at(sol, j + 1, k, &x.Yp), row_at(sol, j, k - 1, &x.Zm), row_at(sol, j, k + 1, &x.Zp);
    /* the cells outside the row's stored span are outside the solve: NaN without a look at
     * their neighbours, and the walk below covers the span's cells in i0 .. i1 - 1 only */
    const int s0 = R->len && R->i0 > i0 ? R->i0 : i0, s1 = !R->len ? i0 : R->i0 + R->len < i1 ? R->i0 + R->len : i1;
    const int e0 = imin(s0, i1), e1 = imax(s1, e0); /* the span's cells asked: e0 .. e1 - 1 */
    const int gap[2][2] = {{i0, e0}, {e1, i1}}; /* before and after them */
    for (int q = 0; q < 2; q++)
        for (size_t c = 3 * (size_t)(gap[q][0] - i0); c < 3 * (size_t)(gap[q][1] - i0); c++) {
            J[c] = NAN;
            if (E) E[c] = NAN;
        }
    /* the boundary faces of the span's cells, in cell order */
    size_t lo = 0, hi = fr->nbc;
    while (lo < hi) {
        size_t m = lo + (hi - lo) / 2;
        if (fr->bc[m].cell < x.row + (size_t)(s0 > 0 ? s0 : 0)) lo = m + 1;
        else hi = m;
    }
    for (int a = 0; a < 3; a++) x.aoh[a] = fr->area[a] / (g->spacing_mm[a] * 1e-3);
    /* the run [f0, f1) of cells whose six neighbours are all stored (empty where a row is) */
    const row_view *nbr[4] = {&x.Ym, &x.Yp, &x.Zm, &x.Zp};
    int f0 = imax(s0, R->i0 + 1), f1 = imin(s1, R->i0 + R->len - 1);
    for (int q = 0; q < 4; q++) {
        if (!nbr[q]->len) f1 = f0;
        f0 = imax(f0, nbr[q]->i0), f1 = imin(f1, nbr[q]->i0 + nbr[q]->len);
    }
    for (int i = s0; i < s1; i++) {
        if (!fr->general_only && i >= f0 && i < f1) {
            /* the run of common cells up to f1 or the next cell with a boundary face (lo's is
             * of a cell >= this one) */
            const size_t b = lo < fr->nbc ? fr->bc[lo].cell : SIZE_MAX;
            const int e = b < x.row + (size_t)f1 ? (int)(b - x.row) : f1;
            if ((i = common_run(&x, i, e, i0, J, E)) >= s1) break;
        }
        cell_general(&x, i, &lo, J + 3 * (size_t)(i - i0), E ? E + 3 * (size_t)(i - i0) : NULL);
    }
}

/* One row of the power pass per tissue: name, id, conductivity; row_of[id] = the row (-1: none). */
static void metric_rows_init(vp_solution *sol, int16_t *row_of)
{
    for (int i = 0; i < 65536; i++) row_of[i] = -1;
    for (int r = 0; r < sol->tissues.n; r++) {
        row_of[sol->tissues.rows[r].id] = (int16_t)r;
        vp_metric_row *m = &sol->metrics.tissue[r];
        snprintf(m->name, sizeof m->name, "%s", sol->tissues.rows[r].name);
        m->id = sol->tissues.rows[r].id;
        m->sigma = sol->sigma_of_id[m->id];
        m->S_fd = NAN;
    }
}

/* sens[row of t] += w sigma_t dg/dsigma_t for each tissue t of the sub-voxel face from domain
 * cell (i, fr's row) along axis a */
static void face_sens(const vp_face_geom *fg, vp_face_row *fr, int i, int a, double w, const int16_t *row_of, double *sens)
{
    uint16_t tis[VP_GEOM_MAX_PIECES];
    double sdg[VP_GEOM_MAX_PIECES];
    const int ntis = vp_face_geom_row_sdg(fg, fr, i, a, tis, sdg);
    for (int q = 0; q < ntis; q++) sens[row_of[tis[q]]] += w * sdg[q];
}

/* The conducting faces between cells: acc[t (nr + 1) + r] += tissue r's sigma dP/dsigma and
 * acc[t (nr + 1) + nr] += the power of the faces of block t of the rows (POWER_BLOCKS fixed
 * blocks, added in order by the caller: the same sums on any number of threads) */
enum { POWER_BLOCKS = 64 };
static vp_status interior_power(const vp_solution *sol, const int16_t *row_of, const int lo[3], const int hi[3], double *acc)
{
    const vp_grid *g = &sol->dom.grid;
    const int nr = sol->tissues.n;
    /* the labels and the geometry of the domain or of this rank's box of it (solve_part.h):
     * grid cell (i, j, k) is the box's cell (i, j, k) - vlo */
    const vp_geometry *vg;
    int vlo[3];
    const vp_domain *vd = vp_solve_domain_view(sol, &vg, vlo);
    const size_t stride[3] = {1, (size_t)vd->grid.nx, (size_t)vd->grid.nx * vd->grid.ny};
    const uint16_t *lab = vd->labels;
    const float *sig = sol->sigma_of_id;
    const vp_fd_system *sys = sol->sys;
    vp_face_geom fgm;
    const vp_face_geom *fg = NULL;
    vp_face_layer *own_layers = NULL;
    vp_status st;
    if (vg && sol->faces == VP_FACES_SUBVOXEL) {
        vp_face_geom_init(&fgm, vg, vd, sol->sigma_of_id);
        vp_face_geom_use_cache(&fgm, vd == &sol->dom ? sol->face_cache : NULL);
        fgm.linked = sol->link_faces, fgm.nlinked = sol->n_link_faces;
        fg = &fgm;
        /* the layers between the centres: the domain's, made with its face cache, or those of
         * the cells vd holds (a rank's box: its margin holds every cut face beside the box's
         * faces) */
        fgm.layered = 1;
        if (vd == &sol->dom && sol->face_cache) fgm.layers = sol->layers, fgm.nlayers = sol->n_layers;
        else if ((st = vp_face_layers_build(&fgm, &own_layers, &fgm.nlayers))) return st;
        else fgm.layers = own_layers;
    }
    /* every conducting face once, as the + face of its lower cell: a face inside one tissue gives
     * that tissue sigma dg/dsigma summed over both sides = g (g is homogeneous of degree 1 in the
     * two conductivities), so only faces between tissues ask for the split */
    const size_t ny = hi[1] > lo[1] ? (size_t)(hi[1] - lo[1]) : 0, nrow = hi[2] > lo[2] ? ny * (size_t)(hi[2] - lo[2]) : 0;
    const size_t bs = nrow / POWER_BLOCKS + 1;
#pragma omp parallel for schedule(dynamic, 1)
    for (size_t blk = 0; blk < POWER_BLOCKS; blk++) {
        double *sens = acc + blk * (size_t)(nr + 1);
        double ptot = sens[nr]; /* the block's power, kept out of memory (the same sum: no tissue's row is nr) */
        for (size_t rw = blk * bs; rw < nrow && rw < blk * bs + bs; rw++) {
            const int j = lo[1] + (int)(rw % ny), k = lo[2] + (int)(rw / ny);
            row_view R, nbr[2];
            row_at(sol, j, k, &R);
            if (!R.len) continue;
            row_at(sol, j + 1, k, &nbr[0]), row_at(sol, j, k + 1, &nbr[1]);
            vp_face_row fr; /* the row's faces in the cache, walked in order */
            if (fg) vp_face_geom_row(fg, j - vlo[1], k - vlo[2], &fr);
            const size_t row = vp_grid_index(g, 0, j, k);
            const size_t lrow = vp_grid_index(&vd->grid, 0, j - vlo[1], k - vlo[2]) - (size_t)vlo[0];
            /* the stored cells of the row within lo[0] .. hi[0] - 1 */
            const int t0 = lo[0] > R.i0 ? lo[0] - R.i0 : 0, t1 = hi[0] - R.i0 < R.len ? hi[0] - R.i0 : R.len;
            for (int t = t0; t < t1; t++) {
                const int i = R.i0 + t;
                const size_t c = row + (size_t)i, lc = lrow + (size_t)i; /* in the grid, in the labels */
                double pc = R.phi[t];
                if (!isfinite(pc)) continue;
                for (int a = 0; a < 3; a++) {
                    double gp = R.g[a][t], pn = a == 0 ? row_phi(&R, i + 1) : row_phi(&nbr[a - 1], i);
                    if (!(gp > 0) || !isfinite(pn)) continue;
                    const size_t nb = lc + stride[a];
                    double d = pc - pn, w = d * d;
                    ptot += gp * w;
                    if (fg) {
                        face_sens(fg, &fr, i - vlo[0], a, w, row_of, sens);
                    } else if (lab[nb] == lab[lc]) {
                        sens[row_of[lab[lc]]] += gp * w;
                    } else {
                        sens[row_of[lab[lc]]] += w * vp_fd_system_face_dsigma(sys, a, c, 0) * sig[lab[lc]];
                        sens[row_of[lab[nb]]] += w * vp_fd_system_face_dsigma(sys, a, c, 1) * sig[lab[nb]];
                    }
                }
            }
        }
        sens[nr] = ptot;
    }
    free(own_layers);
    return VP_OK;
}

/* The edge links' power (fd_solver/face_links.c) added to *P and to their tissue's acc[r]: a link
 * of tissue t has g = sigma_t w, so sigma_t dP/dsigma_t of it is its power. A link belongs to
 * the box of its first cell. */
static void link_power(const vp_solution *sol, const int16_t *row_of, const int lo[3], const int hi[3], double *acc,
                       double *P)
{
    if (!sol->links || !sol->sys) return;
    const size_t *a, *c, *src;
    const float *g;
    const size_t n = vp_fd_system_links(sol->sys, &a, &c, &g, &src);
    const vp_grid *gr = &sol->dom.grid;
    for (size_t q = 0; q < n; q++) {
        const size_t x = sol->links->a[src[q]];
        const int i = (int)(x % (size_t)gr->nx), j = (int)(x / (size_t)gr->nx % (size_t)gr->ny),
                  k = (int)(x / ((size_t)gr->nx * gr->ny));
        if (!(g[q] > 0) || i < lo[0] || j < lo[1] || k < lo[2] || i >= hi[0] || j >= hi[1] || k >= hi[2]) continue;
        const double d = sol->phi[a[q]] - sol->phi[c[q]], pw = g[q] * d * d;
        if (!isfinite(pw)) continue;
        *P += pw;
        acc[row_of[sol->links->t[src[q]]]] += pw;
    }
}

/* The electrode faces' power added to *P and to their tissues' acc[r]: a voltage electrode's
 * Dirichlet conductance (the pad's outer half cell) and a current electrode's outer half cell
 * between its face and its cell's centre, where the injected current I_f dissipates
 * I_f^2 h / (2 sigma A); sigma dP/dsigma of either is its power. */
static void electrode_power(const vp_solution *sol, const int16_t *row_of, const int lo[3], const int hi[3], double *acc,
                            double *P)
{
    const vp_grid *g = &sol->dom.grid;
    const float *sig = sol->sigma_of_id;
    for (int e = 0; e < sol->n_el; e++) {
        const vp_pad *p = &sol->el[e].pad;
        double atot = 0;
        for (size_t i = 0; i < p->n_outer; i++) atot += vp_face_area_m2(g, p->outer[i].axis);
        for (size_t i = 0; i < p->n_outer; i++) {
            const vp_bc_face *f = &p->outer[i];
            const int q[3] = {(int)(f->cell % (size_t)g->nx), (int)(f->cell / (size_t)g->nx % (size_t)g->ny),
                              (int)(f->cell / ((size_t)g->nx * g->ny))};
            if (q[0] < lo[0] || q[1] < lo[1] || q[2] < lo[2] || q[0] >= hi[0] || q[1] >= hi[1] || q[2] >= hi[2]) continue;
            const double A = vp_face_area_m2(g, f->axis), gs = vp_electrode_outer_g(sol, sig, e, i);
            double pw;
            if (sol->bc == VP_BC_VOLTAGE) {
                double d = sol->phi[sol->el[e].outer_x[i]] - sol->el[e].voltage_V;
                pw = gs * d * d;
            } else {
                double I = sol->el[e].spec.current_A * A / atot;
                pw = I * I / gs;
            }
            *P += pw;
            /* the half cell's tissues in series: each takes the power of its resistance */
            uint16_t t[VP_GEOM_MAX_PIECES];
            double share[VP_GEOM_MAX_PIECES];
            const int nt = vp_electrode_outer_shares(sol, sig, e, i, t, share);
            for (int q = 0; q < nt; q++) acc[row_of[t[q]]] += pw * share[q];
        }
    }
}

vp_status vp_solve_power(vp_solution *sol)
{
    const vp_grid *g = &sol->dom.grid;
    const int lo[3] = {0, 0, 0}, hi[3] = {g->nx, g->ny, g->nz};
    const vp_metrics_reduce one_box = {NULL, NULL, NULL};
    return vp_solve_power_box(sol, lo, hi, &one_box);
}

vp_status vp_solve_power_box(vp_solution *sol, const int lo[3], const int hi[3], const vp_metrics_reduce *red)
{
    const int nr = sol->tissues.n;
    free(sol->metrics.tissue);
    sol->metrics.tissue = calloc((size_t)nr, sizeof(vp_metric_row));
    int16_t *row_of = malloc(65536 * sizeof(int16_t));
    double *acc = calloc((size_t)POWER_BLOCKS * (nr + 1), sizeof(double)); /* per block: per tissue, total */
    if (!sol->metrics.tissue || !row_of || !acc) {
        free(row_of), free(acc);
        return vp_error_set(VP_ERR_MEM, "fields: out of memory for the power pass");
    }
    sol->metrics.n_tissue = nr;
    metric_rows_init(sol, row_of);
    vp_status st = interior_power(sol, row_of, lo, hi, acc);
    if (st) {
        free(row_of), free(acc);
        return st;
    }
    for (int t = 1; t < POWER_BLOCKS; t++)
        for (int r = 0; r < nr + 1; r++) acc[r] += acc[(size_t)t * (nr + 1) + r];
    electrode_power(sol, row_of, lo, hi, acc, &acc[nr]);
    link_power(sol, row_of, lo, hi, acc, &acc[nr]);
    if (red->sum) red->sum(red->ctx, acc, (size_t)nr + 1); /* the other boxes' faces */
    double P = acc[nr];
    sol->power_W = P;
    for (int r = 0; r < nr; r++) {
        sol->metrics.tissue[r].power_W = acc[r];
        sol->metrics.tissue[r].S = P > 0 ? acc[r] / P : NAN;
    }
    free(row_of), free(acc);
    return VP_OK;
}
