/* Electrode pads grown from the skin: the position is projected onto the nearest conducting
 * surface cell, the footprint (rectangle or disc in the tangent plane, turned by the pad angle) selects the
 * connected skin faces beneath it, and pad cells are grown outward into the air to the pad
 * thickness (Euclidean distance to the nearest contact face, propagated cell to cell as in
 * Danielsson's vector distance transform), so the pad is conformal to the skin with no gap. */
#include "vp_electrode.h"
#include "vp_log.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static const int NB[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static int normalise3(double *a)
{
    double n = sqrt(dot3(a, a));
    if (!(n > 1e-12)) return 0;
    for (int i = 0; i < 3; i++) a[i] /= n;
    return 1;
}

static double hmin_of(const vp_grid *g) { return fmin(g->spacing_mm[0], fmin(g->spacing_mm[1], g->spacing_mm[2])); }
static double hmax_of(const vp_grid *g) { return fmax(g->spacing_mm[0], fmax(g->spacing_mm[1], g->spacing_mm[2])); }
/* How far a position may lie from the skin it is projected onto (mm). */
static double projection_reach(double hmax) { return fmax(10.0, 2 * hmax); }
/* The radius of the body cells the outward normal is taken from (mm). */
static double normal_radius(double hmax) { return fmax(8.0, 3 * hmax); }
/* The half-width of the pad's local box around its skin cell (mm). */
static double box_reach(const vp_pad_spec *spec, double hmax)
{
    double half = spec->shape == VP_PAD_DISC ? 0.5 * spec->size_mm[0] : 0.5 * hypot(spec->size_mm[0], spec->size_mm[1]);
    return half + spec->thickness_mm + 3 * hmax;
}

int vp_pad_margin(const vp_grid *g, double thickness_mm)
{
    int layers = thickness_mm > 0 ? (int)ceil(thickness_mm / hmin_of(g)) + 1 : 0;
    return layers + 2;
}

void vp_pad_free(vp_pad *pad)
{
    free(pad->pad);
    free(pad->contact);
    if (pad->outer != pad->contact) free(pad->outer);
    memset(pad, 0, sizeof *pad);
}

typedef struct {
    const vp_pad_spec *spec;
    double s[3], t1[3], t2[3], n[3];
} footprint;

static int in_footprint(const footprint *f, const double x[3])
{
    double r[3] = {x[0] - f->s[0], x[1] - f->s[1], x[2] - f->s[2]};
    double u = dot3(r, f->t1), v = dot3(r, f->t2);
    if (f->spec->shape == VP_PAD_DISC) {
        double rad = 0.5 * f->spec->size_mm[0];
        return u * u + v * v <= rad * rad;
    }
    return fabs(u) <= 0.5 * f->spec->size_mm[0] && fabs(v) <= 0.5 * f->spec->size_mm[1];
}

static inline int is_conducting_body(const vp_domain *d, const float *sigma_of_id, uint16_t id)
{
    return id != 0 && id != d->pad_id && sigma_of_id[id] > 0;
}

/* Where grid cell (i, j, k) of d is stored: the whole grid's index, or its window's (win_n). */
static inline size_t at(const vp_domain *d, int i, int j, int k)
{
    if (!d->win_n[0]) return vp_grid_index(&d->grid, i, j, k);
    return (size_t)(i - d->win_lo[0]) +
           (size_t)d->win_n[0] * ((size_t)(j - d->win_lo[1]) + (size_t)d->win_n[1] * (size_t)(k - d->win_lo[2]));
}

/* The cells d holds along each axis (lo .. hi): the grid, or its window. */
static void held(const vp_domain *d, int lo[3], int hi[3])
{
    const int dims[3] = {d->grid.nx, d->grid.ny, d->grid.nz};
    for (int a = 0; a < 3; a++)
        lo[a] = d->win_n[0] ? d->win_lo[a] : 0, hi[a] = d->win_n[0] ? d->win_lo[a] + d->win_n[a] - 1 : dims[a] - 1;
}

/* Nearest conducting body cell with a face to the air (label 0). */
static int nearest_surface_cell(const vp_domain *d, const float *sigma_of_id, const double p[3], int best[3],
                                double *best_d2)
{
    const vp_grid *g = &d->grid;
    double bd = DBL_MAX;
    int bi[3] = {-1, -1, -1}, lo[3], hi[3];
    /* the cells whose six neighbours are held: on the whole grid all but its outer layer */
    held(d, lo, hi);
    for (int a = 0; a < 3; a++) lo[a] += 1, hi[a] -= 1;
#pragma omp parallel
    {
        double td = DBL_MAX;
        int ti[3] = {-1, -1, -1};
#pragma omp for collapse(2) nowait
        for (int k = lo[2]; k <= hi[2]; k++)
            for (int j = lo[1]; j <= hi[1]; j++) {
                double x[3];
                vp_grid_to_world(g, 0, j, k, x);
                double dy = x[1] - p[1], dz = x[2] - p[2];
                double dyz = dy * dy + dz * dz;
                if (dyz >= td) continue;
                for (int i = lo[0]; i <= hi[0]; i++) {
                    uint16_t id = d->labels[at(d, i, j, k)];
                    if (!is_conducting_body(d, sigma_of_id, id)) continue;
                    double dx = g->origin_mm[0] + i * g->spacing_mm[0] - p[0];
                    double d2 = dx * dx + dyz;
                    if (d2 >= td) continue;
                    int surf = 0;
                    for (int f = 0; f < 6 && !surf; f++)
                        surf = d->labels[at(d, i + NB[f][0], j + NB[f][1], k + NB[f][2])] == 0;
                    if (surf) td = d2, ti[0] = i, ti[1] = j, ti[2] = k;
                }
            }
#pragma omp critical
        if (td < bd || (td == bd && ti[0] >= 0 && vp_grid_index(g, ti[0], ti[1], ti[2]) < vp_grid_index(g, bi[0], bi[1], bi[2])))
            bd = td, bi[0] = ti[0], bi[1] = ti[1], bi[2] = ti[2];
    }
    if (bi[0] < 0) return 0;
    memcpy(best, bi, sizeof bi);
    *best_d2 = bd;
    return 1;
}

/* Outward normal at skin point s: away from the centroid of the body cells within radius r. */
static void surface_normal(const vp_domain *d, const double s[3], double r, double n[3])
{
    const vp_grid *g = &d->grid;
    double q[3];
    vp_grid_to_index(g, s, q);
    int lo[3], hi[3], hl[3], hh[3];
    held(d, hl, hh);
    for (int a = 0; a < 3; a++) {
        lo[a] = (int)fmax(hl[a], floor(q[a] - r / g->spacing_mm[a]));
        hi[a] = (int)fmin(hh[a], ceil(q[a] + r / g->spacing_mm[a]));
    }
    double sum[3] = {0, 0, 0};
    double cnt = 0;
    for (int k = lo[2]; k <= hi[2]; k++)
        for (int j = lo[1]; j <= hi[1]; j++)
            for (int i = lo[0]; i <= hi[0]; i++) {
                uint16_t id = d->labels[at(d, i, j, k)];
                if (id == 0 || id == d->pad_id) continue;
                double x[3];
                vp_grid_to_world(g, i, j, k, x);
                double e[3] = {x[0] - s[0], x[1] - s[1], x[2] - s[2]};
                if (dot3(e, e) > r * r) continue;
                for (int a = 0; a < 3; a++) sum[a] += e[a];
                cnt++;
            }
    for (int a = 0; a < 3; a++) n[a] = cnt > 0 ? -sum[a] / cnt : 0;
    if (!normalise3(n)) n[0] = 0, n[1] = 0, n[2] = 1;
}

static void make_frame(const double n[3], double angle_deg, double t1[3], double t2[3])
{
    /* t1 points "up" (superior) in the tangent plane, or anterior where the normal is vertical */
    double ref[3] = {0, 0, 1};
    if (fabs(n[2]) > 0.9) ref[0] = 0, ref[1] = 1, ref[2] = 0;
    double rn = dot3(ref, n);
    double a[3] = {ref[0] - rn * n[0], ref[1] - rn * n[1], ref[2] - rn * n[2]};
    normalise3(a);
    double b[3] = {n[1] * a[2] - n[2] * a[1], n[2] * a[0] - n[0] * a[2], n[0] * a[1] - n[1] * a[0]};
    double c = cos(angle_deg * M_PI / 180), s = sin(angle_deg * M_PI / 180);
    for (int i = 0; i < 3; i++) {
        t1[i] = c * a[i] + s * b[i];
        t2[i] = -s * a[i] + c * b[i];
    }
}

typedef struct {
    int lo[3], n[3];
} box;

static inline size_t box_index(const box *b, int i, int j, int k)
{
    return (size_t)(i - b->lo[0]) + (size_t)b->n[0] * ((size_t)(j - b->lo[1]) + (size_t)b->n[1] * (size_t)(k - b->lo[2]));
}

static inline int in_box(const box *b, int i, int j, int k)
{
    return i >= b->lo[0] && j >= b->lo[1] && k >= b->lo[2] && i < b->lo[0] + b->n[0] && j < b->lo[1] + b->n[1] &&
           k < b->lo[2] + b->n[2];
}

static void face_centre(const vp_grid *g, int i, int j, int k, int f, double x[3])
{
    vp_grid_to_world(g, i, j, k, x);
    for (int a = 0; a < 3; a++) x[a] += 0.5 * NB[f][a] * g->spacing_mm[a];
}

static vp_status push_face(vp_bc_face **arr, size_t *n, size_t *cap, size_t cell, int f)
{
    if (*n == *cap) {
        size_t nc = *cap ? 2 * *cap : 256;
        vp_bc_face *r = realloc(*arr, nc * sizeof **arr);
        if (!r) return vp_error_set(VP_ERR_MEM, "pad: out of memory");
        *arr = r, *cap = nc;
    }
    (*arr)[*n].cell = cell;
    (*arr)[*n].axis = (int8_t)(f / 2);
    (*arr)[*n].dir = (int8_t)NB[f][f / 2];
    (*n)++;
    return VP_OK;
}

static vp_status overlap_error(const char *what, int other)
{
    return vp_error_set(VP_ERR_ARG, "%s: the pad overlaps or touches the pad of electrode %d (move it or make the pads smaller)",
                        what, other);
}

/* 1 + the index of another electrode whose pad has a cell within r mm of p, else 0. */
static int pad_near(const vp_domain *d, uint8_t me, const double p[3], double r)
{
    const vp_grid *g = &d->grid;
    int lo[3], hi[3], hl[3], hh[3];
    held(d, hl, hh);
    for (int a = 0; a < 3; a++) {
        double q = (p[a] - g->origin_mm[a]) / g->spacing_mm[a], w = r / g->spacing_mm[a];
        lo[a] = (int)fmax(hl[a], floor(q - w)), hi[a] = (int)fmin(hh[a], ceil(q + w));
        if (lo[a] > hi[a]) return 0;
    }
    for (int k = lo[2]; k <= hi[2]; k++)
        for (int j = lo[1]; j <= hi[1]; j++)
            for (int i = lo[0]; i <= hi[0]; i++) {
                uint8_t o = d->owner[at(d, i, j, k)];
                double x[3];
                vp_grid_to_world(g, i, j, k, x);
                double e[3] = {x[0] - p[0], x[1] - p[1], x[2] - p[2]};
                if (o && o != me && dot3(e, e) <= r * r) return o;
            }
    return 0;
}

/* What the steps of vp_pad_build share: the domain, the footprint, the local box around it and
 * the box's work arrays. */
typedef struct {
    vp_domain *d;
    const float *sigma_of_id;
    const vp_grid *g;
    const vp_pad_spec *spec;
    const char *what;
    uint8_t me; /* the owner mark of this pad's cells */
    double hmin, hmax;
    int sc[3]; /* the conducting surface cell nearest the position */
    footprint fp;
    box b;
    size_t nb;           /* cells in b */
    uint8_t *cmask;      /* candidate contact faces (bit f) */
    uint8_t *reached;    /* 1 contact cell, 2 pad cell */
    float *dist;         /* distance to the nearest contact face, mm */
    int32_t *src;        /* that face */
    size_t *queue;
    size_t capc, capo, capp; /* capacities of pad->contact, ->outer, ->pad */
} pad_work;

/* The grid indices of box cell q. */
static void box_cell(const box *b, size_t q, int *i, int *j, int *k)
{
    *i = b->lo[0] + (int)(q % b->n[0]);
    *j = b->lo[1] + (int)((q / b->n[0]) % b->n[1]);
    *k = b->lo[2] + (int)(q / ((size_t)b->n[0] * b->n[1]));
}

/* The grid indices of cell c. */
static void grid_cell(const vp_grid *g, size_t c, int *i, int *j, int *k)
{
    *i = (int)(c % g->nx), *j = (int)((c / g->nx) % g->ny), *k = (int)(c / ((size_t)g->nx * g->ny));
}

/* 1 when p lies within tol of the grid's extent glo .. ghi (mm, the outer faces of its cells). */
static int on_grid(const vp_grid *g, const double p[3], double tol, double glo[3], double ghi[3])
{
    const int gn[3] = {g->nx, g->ny, g->nz};
    int on = 1;
    for (int a = 0; a < 3; a++) {
        glo[a] = g->origin_mm[a] - 0.5 * g->spacing_mm[a];
        ghi[a] = g->origin_mm[a] + (gn[a] - 0.5) * g->spacing_mm[a];
        on &= p[a] >= glo[a] - tol && p[a] <= ghi[a] + tol;
    }
    return on;
}

/* 1. project onto the skin: the nearest surface cell, the normal there, the footprint's centre
 * and frame; the pad's placement and nominal area */
static vp_status pad_place(pad_work *w, const double p_mm[3], vp_pad *pad)
{
    const vp_grid *g = w->g;
    const vp_pad_spec *spec = w->spec;
    /* a position beyond the grid by more than the projection's reach can only be a mistake (and
     * 1e308 would overflow the distances) */
    double tol = projection_reach(w->hmax), glo[3], ghi[3];
    if (!on_grid(g, p_mm, tol, glo, ghi))
        return vp_error_set(VP_ERR_ARG,
                            "%s: position (%g, %g, %g) mm is outside the grid (x %.1f to %.1f, y %.1f to %.1f, "
                            "z %.1f to %.1f mm)",
                            w->what, p_mm[0], p_mm[1], p_mm[2], glo[0], ghi[0], glo[1], ghi[1], glo[2], ghi[2]);
    double d2;
    int found = nearest_surface_cell(w->d, w->sigma_of_id, p_mm, w->sc, &d2);
    if (!found || sqrt(d2) > tol) {
        /* the skin here may be covered by a pad already: then the electrodes share a place */
        int other = pad_near(w->d, w->me, p_mm, tol);
        if (other)
            return vp_error_set(VP_ERR_ARG, "%s: the pads overlap: position (%.1f, %.1f, %.1f) mm lies under the pad of "
                                "electrode %d (give the electrodes different positions)",
                                w->what, p_mm[0], p_mm[1], p_mm[2], other);
        if (!found) return vp_error_set(VP_ERR_ARG, "%s: the volume has no conducting skin", w->what);
        return vp_error_set(VP_ERR_ARG, "%s: position (%.1f, %.1f, %.1f) mm is off the body (the skin is %.1f mm away)",
                            w->what, p_mm[0], p_mm[1], p_mm[2], sqrt(d2));
    }
    footprint *fp = &w->fp;
    fp->spec = spec;
    vp_grid_to_world(g, w->sc[0], w->sc[1], w->sc[2], fp->s);
    surface_normal(w->d, fp->s, normal_radius(w->hmax), fp->n);
    /* the footprint centre: p moved along the normal onto the outer face of that cell, so that a
     * position between voxel centres keeps its place in the tangent plane */
    double x[3] = {fp->s[0], fp->s[1], fp->s[2]};
    double r[3] = {p_mm[0] - x[0], p_mm[1] - x[1], p_mm[2] - x[2]};
    double off = dot3(r, fp->n) - 0.5 * w->hmin;
    for (int a = 0; a < 3; a++) fp->s[a] = p_mm[a] - off * fp->n[a];
    make_frame(fp->n, spec->angle_deg, fp->t1, fp->t2);
    memcpy(pad->skin_mm, fp->s, sizeof fp->s);
    memcpy(pad->normal, fp->n, sizeof fp->n);
    memcpy(pad->t1, fp->t1, sizeof fp->t1);
    memcpy(pad->t2, fp->t2, sizeof fp->t2);
    pad->area_m2 = spec->shape == VP_PAD_DISC ? M_PI * 0.25 * spec->size_mm[0] * spec->size_mm[0] * 1e-6
                                              : spec->size_mm[0] * spec->size_mm[1] * 1e-6;
    return VP_OK;
}

/* 2. local box holding the footprint, the curvature under it and the pad, and its arrays */
static vp_status pad_box(pad_work *w)
{
    const vp_grid *g = w->g;
    const vp_pad_spec *spec = w->spec;
    double reach = box_reach(spec, w->hmax);
    const int dims[3] = {g->nx, g->ny, g->nz};
    int hl[3], hh[3];
    held(w->d, hl, hh);
    for (int a = 0; a < 3; a++) {
        int r = (int)ceil(reach / g->spacing_mm[a]);
        w->b.lo[a] = w->sc[a] - r < 0 ? 0 : w->sc[a] - r;
        int h = w->sc[a] + r > dims[a] - 1 ? dims[a] - 1 : w->sc[a] + r;
        w->b.n[a] = h - w->b.lo[a] + 1;
        /* the box and the neighbours of its cells must be held (vp_pad_window's window) */
        if (w->b.lo[a] - (w->b.lo[a] > 0) < hl[a] || h + (h < dims[a] - 1) > hh[a])
            return vp_error_set(VP_ERR_INTERNAL, "%s: the pad's box reaches past the window of the domain held", w->what);
    }
    w->nb = (size_t)w->b.n[0] * w->b.n[1] * w->b.n[2];
    w->cmask = calloc(w->nb, 1);
    w->reached = calloc(w->nb, 1);
    w->queue = malloc(w->nb * sizeof(size_t));
    if (!w->cmask || !w->reached || !w->queue) return vp_error_set(VP_ERR_MEM, "%s: out of memory for the pad", w->what);
    return VP_OK;
}

/* 3. candidate faces: conducting surface cells whose air face looks along the normal and
 * whose face centre lies in the footprint */
static void pad_candidates(pad_work *w)
{
    const vp_grid *g = w->g;
    const vp_domain *d = w->d;
    const box *b = &w->b;
    for (int k = b->lo[2]; k < b->lo[2] + b->n[2]; k++)
        for (int j = b->lo[1]; j < b->lo[1] + b->n[1]; j++)
            for (int i = b->lo[0]; i < b->lo[0] + b->n[0]; i++) {
                if (!is_conducting_body(d, w->sigma_of_id, d->labels[at(d, i, j, k)])) continue;
                uint8_t m = 0;
                for (int f = 0; f < 6; f++) {
                    int ii = i + NB[f][0], jj = j + NB[f][1], kk = k + NB[f][2];
                    uint16_t nid = d->labels[at(d, ii, jj, kk)];
                    if (nid != 0 && nid != d->pad_id) continue;
                    double e[3] = {NB[f][0], NB[f][1], NB[f][2]};
                    if (dot3(e, w->fp.n) <= 0) continue;
                    double x[3];
                    face_centre(g, i, j, k, f, x);
                    if (in_footprint(&w->fp, x)) m |= (uint8_t)(1u << f);
                }
                w->cmask[box_index(b, i, j, k)] = m;
            }
}

/* The seed of the contact: the projected cell, or where its air faces look away from the normal
 * the candidate nearest the footprint centre; SIZE_MAX when there is no candidate. */
static size_t contact_seed(const pad_work *w)
{
    size_t s0 = box_index(&w->b, w->sc[0], w->sc[1], w->sc[2]);
    if (w->cmask[s0]) return s0;
    double bd = DBL_MAX;
    for (size_t q = 0; q < w->nb; q++)
        if (w->cmask[q]) {
            int i, j, k;
            box_cell(&w->b, q, &i, &j, &k);
            double x[3];
            vp_grid_to_world(w->g, i, j, k, x);
            double e[3] = {x[0] - w->fp.s[0], x[1] - w->fp.s[1], x[2] - w->fp.s[2]};
            if (dot3(e, e) < bd) bd = dot3(e, e), s0 = q;
        }
    return bd == DBL_MAX ? SIZE_MAX : s0;
}

/* 4. the contact: candidate cells 26-connected to the projected point, and the area of skin the
 * pad really covers */
static vp_status pad_contact(pad_work *w, vp_pad *pad)
{
    const vp_grid *g = w->g;
    const vp_domain *d = w->d;
    const box *b = &w->b;
    vp_status st;
    size_t qh = 0, qt = 0, s0 = contact_seed(w);
    if (s0 == SIZE_MAX) return vp_error_set(VP_ERR_ARG, "%s: no skin under the pad footprint", w->what);
    w->reached[s0] = 1;
    w->queue[qt++] = s0;
    while (qh < qt) {
        size_t q = w->queue[qh++];
        int i, j, k;
        box_cell(b, q, &i, &j, &k);
        size_t c = vp_grid_index(g, i, j, k);
        const uint8_t oc = d->owner[at(d, i, j, k)];
        if (oc && oc != w->me) return overlap_error(w->what, oc);
        for (int f = 0; f < 6; f++) {
            if (!(w->cmask[q] >> f & 1)) continue;
            size_t nbc = at(d, i + NB[f][0], j + NB[f][1], k + NB[f][2]);
            if (d->labels[nbc] == d->pad_id) return overlap_error(w->what, d->owner[nbc]);
            if ((st = push_face(&pad->contact, &pad->n_contact, &w->capc, c, f))) return st;
        }
        for (int dk = -1; dk <= 1; dk++)
            for (int dj = -1; dj <= 1; dj++)
                for (int di = -1; di <= 1; di++) {
                    int ii = i + di, jj = j + dj, kk = k + dk;
                    if (!in_box(b, ii, jj, kk)) continue;
                    size_t r = box_index(b, ii, jj, kk);
                    if (w->cmask[r] && !w->reached[r]) w->reached[r] = 1, w->queue[qt++] = r;
                }
    }
    if (pad->n_contact == 0) return vp_error_set(VP_ERR_ARG, "%s: no skin under the pad footprint", w->what);
    /* each staircase face projected on the tangent plane */
    for (size_t i = 0; i < pad->n_contact; i++) {
        const vp_bc_face *f = &pad->contact[i];
        pad->contact_area_m2 += vp_face_area_m2(g, f->axis) * fabs(w->fp.n[f->axis]);
    }
    if (pad->contact_area_m2 < 0.8 * pad->area_m2)
        vp_log_warn("%s: the pad touches %.1f cm^2 of skin, less than 80%% of its %.1f cm^2 (does it hang over an edge?)",
                    w->what, pad->contact_area_m2 * 1e4, pad->area_m2 * 1e4);
    return VP_OK;
}

/* 5. grow the pad: air cells in the footprint within the thickness of the contact, by distance
 * to the nearest contact face propagated cell to cell (reached = 2) */
static vp_status pad_grow(pad_work *w, const vp_pad *pad)
{
    const vp_grid *g = w->g;
    const box *b = &w->b;
    size_t nb = w->nb, *queue = w->queue;
    int layers = (int)lround(w->spec->thickness_mm / w->hmin);
    if (layers < 1) layers = 1;
    double tacc = layers * w->hmin;
    float *dist = w->dist = malloc(nb * sizeof(float));
    int32_t *src = w->src = malloc(nb * sizeof(int32_t));
    if (!dist || !src) return vp_error_set(VP_ERR_MEM, "%s: out of memory for the pad", w->what);
    for (size_t q = 0; q < nb; q++) dist[q] = INFINITY, src[q] = -1;
    /* a FIFO with re-insertion on improvement; cells can re-enter, so it is a ring */
    size_t cap = nb, head = 0, count = 0;
#define RING_PUSH(x)                                                   \
    do {                                                               \
        if (count < cap) queue[(head + count++) % cap] = (x);          \
    } while (0)
    for (size_t fi = 0; fi < pad->n_contact; fi++) {
        const vp_bc_face *cf = &pad->contact[fi];
        int f = 2 * cf->axis + (cf->dir < 0);
        int ci, cj, ck;
        grid_cell(g, cf->cell, &ci, &cj, &ck);
        int ii = ci + NB[f][0], jj = cj + NB[f][1], kk = ck + NB[f][2];
        if (!in_box(b, ii, jj, kk)) continue;
        size_t r = box_index(b, ii, jj, kk);
        float dd = (float)(0.5 * g->spacing_mm[cf->axis]);
        if (dd < dist[r]) {
            dist[r] = dd, src[r] = (int32_t)fi;
            RING_PUSH(r);
        }
    }
    while (count) {
        size_t q = queue[head];
        head = (head + 1) % cap, count--;
        int i, j, k;
        box_cell(b, q, &i, &j, &k);
        double x[3];
        vp_grid_to_world(g, i, j, k, x);
        if (!(dist[q] < tacc) || !in_footprint(&w->fp, x)) continue; /* visited, but not pad */
        w->reached[q] = 2;
        const vp_bc_face *cf = &pad->contact[src[q]];
        int ci, cj, ck;
        grid_cell(g, cf->cell, &ci, &cj, &ck);
        double fc[3];
        face_centre(g, ci, cj, ck, 2 * cf->axis + (cf->dir < 0), fc);
        for (int f = 0; f < 6; f++) {
            int ii = i + NB[f][0], jj = j + NB[f][1], kk = k + NB[f][2];
            if (!in_box(b, ii, jj, kk)) continue;
            if (w->d->labels[at(w->d, ii, jj, kk)] != 0) continue;
            size_t r = box_index(b, ii, jj, kk);
            double y[3];
            vp_grid_to_world(g, ii, jj, kk, y);
            double e[3] = {y[0] - fc[0], y[1] - fc[1], y[2] - fc[2]};
            float dd = (float)sqrt(dot3(e, e));
            if (dd < dist[r]) {
                dist[r] = dd, src[r] = src[q];
                if (w->reached[r] != 2) RING_PUSH(r);
            }
        }
    }
#undef RING_PUSH
    return VP_OK;
}

/* 6. pad cells, their outer faces (to air in the footprint beyond the thickness) and the check
 * that they neither overlap nor touch another pad */
static vp_status pad_cells(pad_work *w, vp_pad *pad)
{
    const vp_grid *g = w->g;
    const vp_domain *d = w->d;
    const box *b = &w->b;
    vp_status st;
    for (size_t q = 0; q < w->nb; q++) {
        if (w->reached[q] != 2) continue;
        int i, j, k;
        box_cell(b, q, &i, &j, &k);
        size_t c = vp_grid_index(g, i, j, k);
        if (pad->n_pad == w->capp) {
            w->capp = w->capp ? 2 * w->capp : 1024;
            size_t *r = realloc(pad->pad, w->capp * sizeof(size_t));
            if (!r) return vp_error_set(VP_ERR_MEM, "%s: out of memory for the pad", w->what);
            pad->pad = r;
        }
        pad->pad[pad->n_pad++] = c;
        for (int f = 0; f < 6; f++) {
            int ii = i + NB[f][0], jj = j + NB[f][1], kk = k + NB[f][2];
            size_t c2 = at(d, ii, jj, kk);
            if (d->owner[c2] && d->owner[c2] != w->me) return overlap_error(w->what, d->owner[c2]);
            if (d->labels[c2] != 0 || !in_box(b, ii, jj, kk)) continue;
            size_t r = box_index(b, ii, jj, kk);
            if (w->reached[r] == 2) continue;
            double y[3];
            vp_grid_to_world(g, ii, jj, kk, y);
            if (!in_footprint(&w->fp, y)) continue; /* the rim: no current */
            if ((st = push_face(&pad->outer, &pad->n_outer, &w->capo, c, f))) return st;
        }
    }
    if (pad->n_outer == 0)
        return vp_error_set(VP_ERR_ARG, "%s: the pad has no outer face (grid too coarse for the pad?)", w->what);
    return VP_OK;
}

/* 7. claim the cells: the pad's become pad_id, and both the pad's and the contact's are marked
 * as this electrode's */
static void pad_claim(pad_work *w, const vp_pad *pad)
{
    for (size_t i = 0; i < pad->n_pad; i++) {
        const size_t c = vp_domain_at(w->d, pad->pad[i]);
        w->d->labels[c] = w->d->pad_id;
        w->d->owner[c] = w->me;
    }
    for (size_t i = 0; i < pad->n_contact; i++) w->d->owner[vp_domain_at(w->d, pad->contact[i].cell)] = w->me;
}

vp_status vp_pad_build(vp_domain *d, const float *sigma_of_id, int index, const char *what, const double p_mm[3],
                       const vp_pad_spec *spec, vp_pad *pad)
{
    memset(pad, 0, sizeof *pad);
    if (index < 0 || index > 253) return vp_error_set(VP_ERR_ARG, "%s: too many electrodes (at most 254)", what);
    if (!(spec->size_mm[0] > 0) || (spec->shape == VP_PAD_RECT && !(spec->size_mm[1] > 0)) ||
        !(spec->thickness_mm >= 0) || !isfinite(spec->angle_deg))
        return vp_error_set(VP_ERR_ARG, "%s: pad size and thickness must be positive numbers", what);
    pad_work w = {.d = d, .sigma_of_id = sigma_of_id, .g = &d->grid, .spec = spec, .what = what,
                  .me = (uint8_t)(index + 1), .hmin = hmin_of(&d->grid), .hmax = hmax_of(&d->grid)};
    vp_status st = pad_place(&w, p_mm, pad);
    if (st) return st;
    st = pad_box(&w);
    if (!st) {
        pad_candidates(&w);
        st = pad_contact(&w, pad);
    }
    if (!st && spec->thickness_mm <= 0) {
        pad->outer = pad->contact;
        pad->n_outer = pad->n_contact;
    } else if (!st) {
        st = pad_grow(&w, pad);
        if (!st) st = pad_cells(&w, pad);
    }
    if (!st) pad_claim(&w, pad);
    free(w.cmask), free(w.reached), free(w.dist), free(w.src), free(w.queue);
    if (st) vp_pad_free(pad);
    return st;
}

int vp_pad_window(const vp_grid *g, const vp_pad_spec *spec, const double p_mm[3], double *reach_mm, int lo[3], int hi[3])
{
    const double hmax = hmax_of(g);
    /* the skin cell lies within the reach of p; around it the pad's box, the normal's ball and
     * (for the message of a position off the body) the pads within the projection's reach; one
     * cell more for the neighbours read, one for rounding */
    if (*reach_mm < projection_reach(hmax)) *reach_mm = projection_reach(hmax);
    const double r = *reach_mm + fmax(box_reach(spec, hmax), normal_radius(hmax));
    const int dims[3] = {g->nx, g->ny, g->nz};
    for (int a = 0; a < 3; a++) {
        const double q = (p_mm[a] - g->origin_mm[a]) / g->spacing_mm[a], w = r / g->spacing_mm[a] + 2;
        const double l = fmax(0, floor(q - w)), h = fmin(dims[a] - 1, ceil(q + w));
        lo[a] = (int)fmin(l, dims[a] - 1), hi[a] = (int)fmax(h, 0);
    }
    double glo[3], ghi[3];
    return on_grid(g, p_mm, projection_reach(hmax), glo, ghi);
}

int vp_pad_skin_distance(const vp_domain *d, const float *sigma_of_id, const double p_mm[3], double *d_mm)
{
    int c[3];
    double d2;
    const int found = nearest_surface_cell(d, sigma_of_id, p_mm, c, &d2);
    *d_mm = found ? sqrt(d2) : 0;
    return found;
}
