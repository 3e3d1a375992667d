/* Assembly of the finite-difference conduction system: crop to the conducting cells, row-span
 * storage, face conductances (harmonic mean of the two cell conductivities, i.e. two half-cell
 * resistors in series, or the sub-voxel line integral of 1/sigma, with the fractions != 1/2 kept
 * in a sparse sorted list), boundary-condition lists and the face and row queries the
 * application layer needs (fields, exact sensitivities). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "vp_log.h"
#include "vp_mg.h"

void vp_fd_solve_opts_default(vp_fd_solve_opts *o)
{
    memset(o, 0, sizeof *o);
    o->tol = 1e-8;
    o->max_iter = 200;
}

/* Full-box index -> storage index (0: not stored) */
static size_t full_to_store(const vp_fd_system *s, size_t cell, int ijk[3])
{
    size_t n0 = (size_t)s->nfull[0], n1 = (size_t)s->nfull[1];
    int i = (int)(cell % n0), j = (int)((cell / n0) % n1), k = (int)(cell / (n0 * n1));
    if (ijk) ijk[0] = i, ijk[1] = j, ijk[2] = k;
    return vp_mg_level_index(&s->fine, i - s->lo[0], j - s->lo[1], k - s->lo[2]);
}

/* The rows that hold the + neighbours of row r's cells along each axis (r itself, r + 1, r + n1),
 * for the neighbours' storage indices without a look-up per cell (vp_mg_level_index's values). */
typedef struct {
    size_t off[3];
    long a[3], len[3];
} row_nb;

static void row_nb_init(const vp_mg_level *L, size_t r, row_nb *q)
{
    const size_t m1 = (size_t)L->n[1], j = r % m1, k = r / m1;
    const size_t rn[3] = {r, j + 1 < m1 ? r + 1 : SIZE_MAX, k + 1 < (size_t)L->n[2] ? r + m1 : SIZE_MAX};
    for (int d = 0; d < 3; d++) {
        q->off[d] = rn[d] == SIZE_MAX ? 0 : L->off[rn[d]];
        q->a[d] = rn[d] == SIZE_MAX ? 0 : L->a[rn[d]];
        q->len[d] = rn[d] == SIZE_MAX ? 0 : (long)(L->off[rn[d] + 1] - L->off[rn[d]]);
    }
}

/* The storage index of the + neighbour along d of the row's cell at i (0: none stored). */
static inline size_t row_nb_index(const row_nb *q, int d, int i)
{
    const long x = (long)i + (d == 0) - q->a[d];
    return x >= 0 && x < q->len[d] ? q->off[d] + (size_t)x : 0;
}

/* Row r's faces between two conducting stored cells from a row model: want (the row's span)
 * gets bit d of cell t set for its face along d, and the model fills those faces' g. */
static void row_from_model(const vp_fd_system *s, vp_mg_level *L, size_t r, vp_fd_face_row_fn face_row,
                           const void *ctx, uint8_t *want)
{
    const size_t len = L->off[r + 1] - L->off[r], m1 = (size_t)L->n[1];
    if (!len) return;
    row_nb rq;
    row_nb_init(L, r, &rq);
    for (size_t t = 0; t < len; t++) {
        const size_t c = L->off[r] + t;
        want[t] = 0;
        if (!(s->sigma[c] > 0)) continue;
        for (int d = 0; d < 3; d++) {
            const size_t cn = row_nb_index(&rq, d, L->a[r] + (int)t);
            if (cn && s->sigma[cn] > 0) want[t] |= (uint8_t)(1u << d);
        }
    }
    float *const g[3] = {L->g[0] + L->off[r], L->g[1] + L->off[r], L->g[2] + L->off[r]};
    face_row(ctx, s->lo[0] + L->a[r], (int)len, s->lo[1] + (int)(r % m1), s->lo[2] + (int)(r / m1), want, g);
}

/* Conductance of a face of area A between centres h apart, interface at fraction f from cell 1:
 * the series resistance h (f/s1 + (1-f)/s2) / A; f = 1/2 gives the harmonic mean. */
static inline double face_g(double A_over_h, double s1, double s2, double f, double ap)
{
    if (!(s1 > 0) || !(s2 > 0) || !(ap > 0)) return 0;
    return ap * A_over_h / (f / s1 + (1 - f) / s2);
}

/* One face conductance per stored cell and axis, and the sparse list of the sub-voxel
 * fractions f != 1/2 (what dg/dsigma needs later). The fractions come from sv's arrays, or face
 * by face from sv->labels (vp_sv_face), so the solve never holds full-box sub-voxel arrays. Rows
 * go to the threads in chunks of ROWS_PER_CHUNK as they ask (a thread slowed by another process
 * takes fewer); each chunk notes its thread and where its entries start in that thread's list,
 * and the lists merge by a walk over the rows. */
#define ROWS_PER_CHUNK 16
typedef struct {
    uint32_t *key;
    float *val;
    size_t n, cap;
} frac_list;

static int frac_push(frac_list *l, uint32_t key, float f)
{
    if (l->n == l->cap) {
        size_t cap = l->cap ? 2 * l->cap : 4096;
        uint32_t *k = realloc(l->key, cap * sizeof *k);
        if (k) l->key = k;
        float *v = realloc(l->val, cap * sizeof *v);
        if (v) l->val = v;
        if (!k || !v) return 1;
        l->cap = cap;
    }
    l->key[l->n] = key;
    l->val[l->n++] = f;
    return 0;
}

static vp_status faces_build(vp_fd_system *s, const int n[3], const float *sigma, const vp_fd_subvoxel *sv,
                             const double Aoh[3])
{
    vp_mg_level *L = &s->fine;
    const size_t n0 = (size_t)n[0], n1 = (size_t)n[1], mrow = L->nrow, m1 = (size_t)L->n[1];
    const int *lo = s->lo;
    const int sub = s->scheme == VP_FACES_SUBVOXEL && sv;
    const int from_model = sub && sv->face_g;
    const int from_labels = sub && !from_model && sv->labels && !sv->frac[0] && !sv->frac[1] && !sv->frac[2] &&
                            !sv->aperture[0] && !sv->aperture[1] && !sv->aperture[2];
    vp_sv_ctx x;
    if (from_labels) {
        vp_status st = vp_sv_init(&x, n, sv->labels, sigma, sv->smooth_vox);
        if (st) return st;
    }
    if (sub && 3 * (L->ncell + 2) > (size_t)UINT32_MAX)
        return vp_error_set(VP_ERR_MEM, "solver: %zu cells are too many for sub-voxel faces", L->ncell);
    int nt = 1;
#ifdef _OPENMP
    nt = omp_get_max_threads();
#endif
    frac_list *lists = calloc((size_t)nt, sizeof *lists);
    size_t *rowcount = sub ? calloc(mrow + 1, sizeof *rowcount) : NULL;
    const size_t nchunk = mrow / ROWS_PER_CHUNK + 1;
    int *chunk_t = sub ? malloc(nchunk * sizeof *chunk_t) : NULL;
    size_t *chunk_at = sub ? malloc(nchunk * sizeof *chunk_at) : NULL;
    if (!lists || (sub && (!rowcount || !chunk_t || !chunk_at))) {
        free(lists), free(rowcount), free(chunk_t), free(chunk_at);
        return vp_error_set(VP_ERR_MEM, "solver: out of memory for %zu cells", L->ncell);
    }
    int badf = 0, oom = 0;
#pragma omp parallel reduction(| : badf, oom)
    {
        int me = 0;
#ifdef _OPENMP
        me = omp_get_thread_num();
#endif
        frac_list *my = &lists[me];
        /* a row's faces asked of the model at once (face_row): bit d of want[t], cell t's face along d */
        uint8_t *want = from_model && sv->face_row ? malloc((size_t)L->n[0] + 1) : NULL;
        if (from_model && sv->face_row && !want) oom = 1;
#pragma omp for schedule(dynamic, ROWS_PER_CHUNK)
        for (size_t r = 0; r < mrow; r++) {
            size_t len = L->off[r + 1] - L->off[r], before = my->n;
            if (sub && r % ROWS_PER_CHUNK == 0) chunk_t[r / ROWS_PER_CHUNK] = me, chunk_at[r / ROWS_PER_CHUNK] = my->n;
            if (want) { /* (no fractions: rowcount[r] stays 0) */
                row_from_model(s, L, r, sv->face_row, sv->face_ctx, want);
                continue;
            }
            int j = (int)(r % m1), k = (int)(r / m1);
            size_t f0 = (size_t)lo[0] + (size_t)L->a[r] + n0 * ((size_t)lo[1] + (size_t)j + n1 * ((size_t)lo[2] + (size_t)k));
            row_nb rq;
            row_nb_init(L, r, &rq);
            for (size_t t = 0; t < len; t++) {
                size_t c = L->off[r] + t;
                double s1 = s->sigma[c];
                if (!(s1 > 0)) continue;
                int ijk[3] = {L->a[r] + (int)t, j, k};
                int near_air = -1; /* not known yet */
                vp_sv_cache cache = {0};
                for (int d = 0; d < 3; d++) {
                    const size_t cn = row_nb_index(&rq, d, ijk[0]);
                    if (!cn) continue;
                    double s2 = s->sigma[cn];
                    float f = 0.5f, ap = 1.0f;
                    if (from_model) {
                        if (s2 > 0) L->g[d][c] = (float)sv->face_g(sv->face_ctx, lo[0] + ijk[0], lo[1] + j, lo[2] + k, d);
                        continue;
                    }
                    if (from_labels) {
                        if (!(s2 > 0)) continue;
                        if (near_air < 0) near_air = vp_sv_near_air(&x, lo[0] + ijk[0], lo[1] + j, lo[2] + k);
                        vp_sv_face(&x, lo[0] + ijk[0], lo[1] + j, lo[2] + k, d, near_air, &cache, &f, &ap);
                    } else if (sub) {
                        if (sv->frac[d]) f = sv->frac[d][f0 + t];
                        if (sv->aperture[d]) ap = sv->aperture[d][f0 + t];
                        if (!(f >= 0 && f <= 1) || !(ap >= 0 && ap <= 1)) badf = 1;
                    }
                    L->g[d][c] = (float)face_g(Aoh[d], s1, s2, f, ap);
                    if (sub && f != 0.5f && L->g[d][c] > 0) oom |= frac_push(my, (uint32_t)(3 * c + (size_t)d), f);
                }
            }
            if (sub) rowcount[r] = my->n - before;
        }
        free(want);
    }
    vp_status st = VP_OK;
    if (badf) st = vp_error_set(VP_ERR_ARG, "solver: sub-voxel fraction or aperture outside [0,1]");
    else if (oom) st = vp_error_set(VP_ERR_MEM, "solver: out of memory for sub-voxel faces");
    size_t total = 0;
    for (int t = 0; t < nt; t++) total += lists[t].n;
    if (!st && total) {
        s->frow = malloc((mrow + 1) * sizeof *s->frow);
        s->frac_key = malloc(total * sizeof *s->frac_key);
        s->frac_val = malloc(total * sizeof *s->frac_val);
        if (!s->frow || !s->frac_key || !s->frac_val) st = vp_error_set(VP_ERR_MEM, "solver: out of memory for sub-voxel faces");
    }
    if (!st && total) {
        size_t q = 0, at = 0;
        const frac_list *l = NULL;
        for (size_t r = 0; r < mrow; r++) {
            if (r % ROWS_PER_CHUNK == 0) l = &lists[chunk_t[r / ROWS_PER_CHUNK]], at = chunk_at[r / ROWS_PER_CHUNK];
            s->frow[r] = q;
            if (!rowcount[r]) continue; /* a thread's list may be empty (NULL): memcpy must not see it */
            memcpy(s->frac_key + q, l->key + at, rowcount[r] * sizeof *s->frac_key);
            memcpy(s->frac_val + q, l->val + at, rowcount[r] * sizeof *s->frac_val);
            at += rowcount[r], q += rowcount[r];
        }
        s->frow[mrow] = q, s->nfrac = q;
    }
    for (int t = 0; t < nt; t++) free(lists[t].key), free(lists[t].val);
    free(lists), free(rowcount), free(chunk_t), free(chunk_at);
    return st;
}

/* Interface fraction of the face from storage cell c (in row r) along axis: 1/2 unless listed. */
static double frac_of(const vp_fd_system *s, int axis, size_t c, size_t r)
{
    if (!s->nfrac) return 0.5;
    const uint32_t key = (uint32_t)(3 * c + (size_t)axis);
    size_t a = s->frow[r], b = s->frow[r + 1];
    while (a < b) {
        size_t m = a + (b - a) / 2;
        if (s->frac_key[m] < key) a = m + 1;
        else b = m;
    }
    return a < s->frow[r + 1] && s->frac_key[a] == key ? s->frac_val[a] : 0.5;
}

/* Conductivities of the box: an array per cell, or a table per label (then sigma is NULL). */
typedef struct {
    const float *sigma;
    const uint16_t *labels;
    const float *of_id;
} box_sigma;

static inline float sigma_at(const box_sigma *b, size_t c) { return b->sigma ? b->sigma[c] : b->of_id[b->labels[c]]; }

static vp_status system_create(vp_fd_system **out, const int n[3], const double h_m[3], const box_sigma *bs,
                               vp_face_scheme scheme, const vp_fd_subvoxel *sv);

vp_status vp_fd_system_create(vp_fd_system **out, const int n[3], const double h_m[3], const float *sigma,
                              vp_face_scheme scheme, const vp_fd_subvoxel *sv)
{
    const box_sigma bs = {sigma, NULL, NULL};
    return system_create(out, n, h_m, &bs, scheme, sv);
}

vp_status vp_fd_system_create_labels(vp_fd_system **out, const int n[3], const double h_m[3], const uint16_t *labels,
                                     const float *sigma_of_id, vp_face_scheme scheme, const vp_fd_subvoxel *sv)
{
    *out = NULL;
    if (scheme == VP_FACES_SUBVOXEL && sv && !sv->face_g)
        return vp_error_set(VP_ERR_INTERNAL, "solver: sub-voxel faces from labels need a box of conductivities");
    const box_sigma bs = {NULL, labels, sigma_of_id};
    return system_create(out, n, h_m, &bs, scheme, sv);
}

static vp_status system_create(vp_fd_system **out, const int n[3], const double h_m[3], const box_sigma *bs,
                               vp_face_scheme scheme, const vp_fd_subvoxel *sv)
{
    *out = NULL;
    for (int d = 0; d < 3; d++) {
        if (n[d] <= 0) return vp_error_set(VP_ERR_ARG, "solver: grid of %dx%dx%d cells is empty", n[0], n[1], n[2]);
        if (!(h_m[d] > 0) || !isfinite(h_m[d]))
            return vp_error_set(VP_ERR_ARG, "solver: spacing %g m along axis %d is not positive", h_m[d], d);
    }
    if (scheme != VP_FACES_HARMONIC && scheme != VP_FACES_SUBVOXEL)
        return vp_error_set(VP_ERR_ARG, "solver: unknown face scheme %d", (int)scheme);
    const size_t n0 = (size_t)n[0], n1 = (size_t)n[1], n2 = (size_t)n[2], nrow = n1 * n2;
    /* validate and find the bounding box of conducting cells, and each full row's span */
    int32_t *ra = malloc(nrow * sizeof *ra), *rb = malloc(nrow * sizeof *rb);
    if (!ra || !rb) {
        free(ra), free(rb);
        return vp_error_set(VP_ERR_MEM, "solver: out of memory for a %dx%dx%d grid", n[0], n[1], n[2]);
    }
    size_t bad = (size_t)-1;
#pragma omp parallel for schedule(dynamic, 64)
    for (size_t r = 0; r < nrow; r++) {
        int a = -1, b = -1;
        for (size_t i = 0; i < n0; i++) {
            float v = sigma_at(bs, r * n0 + i);
            if (!(v >= 0) || isinf(v)) {
#pragma omp critical
                if (r * n0 + i < bad) bad = r * n0 + i;
                break;
            }
            if (v > 0) {
                if (a < 0) a = (int)i;
                b = (int)i;
            }
        }
        ra[r] = a;
        rb[r] = b;
    }
    if (bad != (size_t)-1) {
        free(ra), free(rb);
        const float v = sigma_at(bs, bad);
        return vp_error_set(VP_ERR_ARG, "solver: conductivity %g S/m at cell (%zu,%zu,%zu) is %s", v, bad % n0,
                            (bad / n0) % n1, bad / (n0 * n1), isnan(v) ? "not a number" : "negative or infinite");
    }
    int lo[3] = {n[0], n[1], n[2]}, hi[3] = {-1, -1, -1};
    for (size_t r = 0; r < nrow; r++) {
        if (ra[r] < 0) continue;
        int j = (int)(r % n1), k = (int)(r / n1);
        if (ra[r] < lo[0]) lo[0] = ra[r];
        if (rb[r] > hi[0]) hi[0] = rb[r];
        if (j < lo[1]) lo[1] = j;
        if (j > hi[1]) hi[1] = j;
        if (k < lo[2]) lo[2] = k;
        if (k > hi[2]) hi[2] = k;
    }
    if (hi[0] < 0) {
        free(ra), free(rb);
        return vp_error_set(VP_ERR_ARG, "solver: no conducting cell (all conductivities are 0)");
    }
    vp_fd_system *s = calloc(1, sizeof *s);
    if (!s) {
        free(ra), free(rb);
        return vp_error_set(VP_ERR_MEM, "solver: out of memory");
    }
    int m[3];
    for (int d = 0; d < 3; d++) {
        s->nfull[d] = n[d];
        s->lo[d] = lo[d];
        s->h[d] = h_m[d];
        m[d] = hi[d] - lo[d] + 1;
    }
    s->scheme = scheme;
    s->face_model = scheme == VP_FACES_SUBVOXEL && sv && sv->face_g;
    const size_t mrow = (size_t)m[1] * (size_t)m[2];
    int32_t *ca = malloc(mrow * sizeof *ca), *cl = malloc(mrow * sizeof *cl);
    vp_status st = VP_OK;
    if (!ca || !cl) {
        st = vp_error_set(VP_ERR_MEM, "solver: out of memory");
        goto fail;
    }
    for (size_t r = 0; r < mrow; r++) {
        size_t fr = ((size_t)lo[1] + r % (size_t)m[1]) + n1 * ((size_t)lo[2] + r / (size_t)m[1]);
        ca[r] = ra[fr] >= 0 ? ra[fr] - lo[0] : 0;
        cl[r] = ra[fr] >= 0 ? rb[fr] - ra[fr] + 1 : 0;
    }
    /* the fine level's arrays unset: the row loop below zeroes them row by row, so that the
     * threads share the first touch of their pages (a serial calloc pass paid it alone) */
    st = vp_mg_level_alloc_unset(&s->fine, m, ca, cl);
    if (st) goto fail;
    vp_mg_level *L = &s->fine;
    s->sigma = vp_malloc_huge((L->ncell + 2) * sizeof *s->sigma);
    if (!s->sigma) {
        st = vp_error_set(VP_ERR_MEM, "solver: out of memory for %zu cells", L->ncell);
        goto fail;
    }
    float *cells[5] = {s->sigma, L->g[0], L->g[1], L->g[2], L->dg};
    for (int a = 0; a < 5; a++) cells[a][0] = cells[a][L->ncell + 1] = 0; /* the pads around the rows' cells */
    const double Aoh[3] = {h_m[1] * h_m[2] / h_m[0], h_m[0] * h_m[2] / h_m[1], h_m[0] * h_m[1] / h_m[2]};
    /* copy sigma into storage first (faces read the neighbour's stored sigma) */
#pragma omp parallel for schedule(dynamic, 16)
    for (size_t r = 0; r < mrow; r++) {
        size_t len = L->off[r + 1] - L->off[r];
        size_t j = r % (size_t)m[1], k = r / (size_t)m[1];
        size_t f0 = (size_t)lo[0] + (size_t)L->a[r] + n0 * ((size_t)lo[1] + j + n1 * ((size_t)lo[2] + k));
        for (int a = 1; a < 5 && len; a++) memset(cells[a] + L->off[r], 0, len * sizeof(float));
        for (size_t t = 0; t < len; t++) s->sigma[L->off[r] + t] = sigma_at(bs, f0 + t);
    }
    st = faces_build(s, n, bs->sigma, sv, Aoh);
    if (st) goto fail;
    size_t nact = 0;
#pragma omp parallel for schedule(dynamic, 65536) reduction(+ : nact)
    for (size_t c = 1; c <= L->ncell; c++) nact += s->sigma[c] > 0;
    L->n_active = nact;
    free(ra), free(rb), free(ca), free(cl);
    vp_log_debug("solver: %zu conducting cells, box %dx%dx%d cropped to %dx%dx%d, %zu cells stored", nact, n[0],
                 n[1], n[2], m[0], m[1], m[2], L->ncell);
    *out = s;
    return VP_OK;
fail:
    free(ra), free(rb), free(ca), free(cl);
    vp_fd_system_free(s);
    return st;
}

vp_status vp_fd_system_set_faces(vp_fd_system *s, vp_fd_face_row_fn face_row, const void *ctx)
{
    vp_mg_level *L = &s->fine;
    int oom = 0;
#pragma omp parallel reduction(| : oom)
    {
        uint8_t *want = malloc((size_t)L->max_span + 1);
        oom = !want;
#pragma omp for schedule(dynamic, 16)
        for (size_t r = 0; r < L->nrow; r++)
            if (want) row_from_model(s, L, r, face_row, ctx, want);
        free(want);
    }
    if (oom) return vp_error_set(VP_ERR_MEM, "solver: out of memory for a row of faces");
    if (s->mg_ready) vp_mg_free(&s->mg); /* the coarse operators were made from the old faces */
    s->mg_ready = 0;
    free(s->comp_root); /* and the components (a face may have become 0) */
    s->comp_root = NULL;
    s->face_model = 1;
    return VP_OK;
}

static int cmp_size(const void *a, const void *b)
{
    const size_t x = *(const size_t *)a, y = *(const size_t *)b;
    return (x > y) - (x < y);
}

/* s without links */
static void links_clear(vp_fd_system *s)
{
    vp_mg_level *L = &s->fine;
    free(L->link_a), free(L->link_c), free(L->link_g), free(s->link_base), free(s->link_src);
    free(L->link_cell), free(L->link_dg0);
    L->link_a = L->link_c = s->link_src = L->link_cell = NULL, L->link_g = s->link_base = L->link_dg0 = NULL;
    L->nlink = L->nlinkcell = 0;
}

/* L's link cells (vp_mg_level.link_cell) from its links */
static vp_status link_cells(vp_mg_level *L)
{
    if (!L->nlink) return VP_OK;
    size_t *c = malloc(8 * L->nlink * sizeof *c);
    if (!c || !(L->link_dg0 = malloc(2 * L->nlink * sizeof *L->link_dg0))) {
        free(c);
        return vp_error_set(VP_ERR_MEM, "solver: out of memory for %zu edge links", L->nlink);
    }
    size_t m = 0;
    for (size_t q = 0; q < L->nlink; q++) c[m++] = L->link_a[q], c[m++] = L->link_c[q];
    qsort(c, m, sizeof *c, cmp_size);
    size_t u = 0;
    for (size_t q = 0; q < m; q++)
        if (!u || c[q] != c[u - 1]) c[u++] = c[q];
    for (size_t q = u; q-- > 0;) { /* spread into 4 entries each, from the end */
        int p[3];
        vp_mg_level_ijk(L, c[q], p);
        const size_t x = c[q];
        c[4 * q] = x, c[4 * q + 1] = x + 1; /* (as the kernels read x + 1; its face is 0 past the span) */
        c[4 * q + 2] = vp_mg_level_index(L, p[0], p[1] + 1, p[2]), c[4 * q + 3] = vp_mg_level_index(L, p[0], p[1], p[2] + 1);
    }
    L->link_cell = c, L->nlinkcell = u;
    return VP_OK;
}

/* Link conductances are multiples of one unit, 2^-16 of the largest rounded up to a power of
 * two: a cell's at most 12 of them, and the 8 cells' of a coarse cell, then sum exactly in
 * float, so that the diagonal's link part (in dg, fd_solve.c) equals the sum of its
 * off-diagonals to the bit and the operator stays exactly singular on a pure-current part. */
vp_status vp_fd_system_set_links(vp_fd_system *s, size_t n, const size_t *a, const size_t *c, const float *g)
{
    return vp_fd_system_set_links_max(s, n, a, c, g, vp_fd_links_max(n, g));
}

float vp_fd_links_max(size_t n, const float *g)
{
    float gmax = 0;
    for (size_t q = 0; q < n; q++) gmax = g[q] > gmax ? g[q] : gmax;
    return gmax;
}

vp_status vp_fd_system_set_links_max(vp_fd_system *s, size_t n, const size_t *a, const size_t *c, const float *g,
                                     float gmax)
{
    vp_mg_level *L = &s->fine;
    links_clear(s);
    if (!(gmax > 0)) return VP_OK;
    int e;
    frexpf(gmax, &e); /* gmax < 2^e */
    const float unit = ldexpf(1.0f, e - 16);
    L->link_a = malloc(n * sizeof *L->link_a), L->link_c = malloc(n * sizeof *L->link_c);
    L->link_g = calloc(n, sizeof *L->link_g), s->link_base = malloc(n * sizeof *s->link_base);
    s->link_src = malloc(n * sizeof *s->link_src);
    if (!L->link_a || !L->link_c || !L->link_g || !s->link_base || !s->link_src) {
        links_clear(s);
        return vp_error_set(VP_ERR_MEM, "solver: out of memory for %zu edge links", n);
    }
    for (size_t q = 0; q < n; q++) {
        const size_t sa = vp_fd_system_index(s, a[q]), sc = vp_fd_system_index(s, c[q]);
        const float gq = rintf(g[q] / unit) * unit;
        if (!sa || !sc || !(gq > 0)) continue;
        L->link_a[L->nlink] = sa, L->link_c[L->nlink] = sc, s->link_base[L->nlink] = gq, s->link_src[L->nlink] = q;
        L->nlink++;
    }
    if (s->mg_ready) vp_mg_free(&s->mg); /* the first coarse level holds the links */
    s->mg_ready = 0;
    return link_cells(L);
}

size_t vp_fd_system_links(const vp_fd_system *s, const size_t **a, const size_t **c, const float **g, const size_t **src)
{
    *a = s->fine.link_a, *c = s->fine.link_c, *g = s->fine.link_g, *src = s->link_src;
    return s->fine.nlink;
}

void vp_fd_system_free(vp_fd_system *s)
{
    if (!s) return;
    links_clear(s);
    if (s->mg_ready) vp_mg_free(&s->mg);
    vp_mg_level_free(&s->fine);
    free(s->sigma), free(s->comp_root);
    free(s->frac_key), free(s->frac_val), free(s->frow);
    free(s->d_cell), free(s->d_g), free(s->d_v), free(s->c_cell), free(s->c_amps);
    free(s);
}

static vp_status bc_cell(const vp_fd_system *s, size_t cell, const char *what, size_t *st)
{
    size_t total = (size_t)s->nfull[0] * (size_t)s->nfull[1] * (size_t)s->nfull[2];
    if (cell >= total) return vp_error_set(VP_ERR_ARG, "solver: %s on cell %zu outside the grid", what, cell);
    int ijk[3];
    *st = full_to_store(s, cell, ijk);
    if (!*st || !(s->sigma[*st] > 0))
        return vp_error_set(VP_ERR_ARG, "solver: %s on the non-conducting cell (%d,%d,%d)", what, ijk[0], ijk[1], ijk[2]);
    return VP_OK;
}

vp_status vp_fd_system_add_dirichlet(vp_fd_system *s, size_t cell, double g_S, double volts)
{
    size_t c = 0;
    vp_status st = bc_cell(s, cell, "Dirichlet condition", &c);
    if (st) return st;
    if (!(g_S > 0) || !isfinite(g_S) || !isfinite(volts))
        return vp_error_set(VP_ERR_ARG, "solver: Dirichlet condition with conductance %g S, %g V", g_S, volts);
    if (s->nd == s->capd) {
        size_t cap = s->capd ? 2 * s->capd : 256;
        size_t *a = realloc(s->d_cell, cap * sizeof *a);
        if (a) s->d_cell = a;
        double *b = realloc(s->d_g, cap * sizeof *b);
        if (b) s->d_g = b;
        double *v = realloc(s->d_v, cap * sizeof *v);
        if (v) s->d_v = v;
        if (!a || !b || !v) return vp_error_set(VP_ERR_MEM, "solver: out of memory for boundary conditions");
        s->capd = cap;
    }
    s->d_cell[s->nd] = c;
    s->d_g[s->nd] = g_S;
    s->d_v[s->nd++] = volts;
    return VP_OK;
}

vp_status vp_fd_system_add_current(vp_fd_system *s, size_t cell, double amps)
{
    size_t c = 0;
    vp_status st = bc_cell(s, cell, "current injection", &c);
    if (st) return st;
    if (!isfinite(amps)) return vp_error_set(VP_ERR_ARG, "solver: injected current %g A is not finite", amps);
    if (s->nc == s->capc) {
        size_t cap = s->capc ? 2 * s->capc : 256;
        size_t *a = realloc(s->c_cell, cap * sizeof *a);
        if (a) s->c_cell = a;
        double *b = realloc(s->c_amps, cap * sizeof *b);
        if (b) s->c_amps = b;
        if (!a || !b) return vp_error_set(VP_ERR_MEM, "solver: out of memory for boundary conditions");
        s->capc = cap;
    }
    s->c_cell[s->nc] = c;
    s->c_amps[s->nc++] = amps;
    return VP_OK;
}

void vp_fd_system_clear_bc(vp_fd_system *s)
{
    s->nd = 0;
    s->nc = 0;
}

double vp_fd_system_face(const vp_fd_system *s, int axis, size_t cell)
{
    if (axis < 0 || axis > 2) return 0;
    size_t total = (size_t)s->nfull[0] * (size_t)s->nfull[1] * (size_t)s->nfull[2];
    if (cell >= total) return 0;
    size_t c = full_to_store(s, cell, NULL);
    return c ? s->fine.g[axis][c] : 0;
}

size_t vp_fd_system_size(const vp_fd_system *s) { return s->fine.ncell + 2; }

size_t vp_fd_system_index(const vp_fd_system *s, size_t cell)
{
    size_t total = (size_t)s->nfull[0] * (size_t)s->nfull[1] * (size_t)s->nfull[2];
    return cell < total ? full_to_store(s, cell, NULL) : 0;
}

int vp_fd_system_row_span(const vp_fd_system *s, int j, int k, int *i0, size_t *first)
{
    const vp_mg_level *L = &s->fine;
    j -= s->lo[1], k -= s->lo[2];
    if (j < 0 || k < 0 || j >= L->n[1] || k >= L->n[2]) return 0;
    const size_t r = (size_t)j + (size_t)L->n[1] * (size_t)k;
    *i0 = s->lo[0] + L->a[r];
    *first = L->off[r];
    return (int)(L->off[r + 1] - L->off[r]);
}

void vp_fd_system_box(const vp_fd_system *s, int lo[3], int hi[3])
{
    for (int a = 0; a < 3; a++) lo[a] = s->lo[a], hi[a] = s->lo[a] + s->fine.n[a] - 1;
}

int vp_fd_system_row(const vp_fd_system *s, int j, int k, int *i0, const float *g[3])
{
    const vp_mg_level *L = &s->fine;
    j -= s->lo[1], k -= s->lo[2];
    if (j < 0 || k < 0 || j >= L->n[1] || k >= L->n[2]) return 0;
    const size_t r = (size_t)j + (size_t)L->n[1] * (size_t)k;
    *i0 = s->lo[0] + L->a[r];
    for (int a = 0; a < 3; a++) g[a] = L->g[a] + L->off[r];
    return (int)(L->off[r + 1] - L->off[r]);
}

double vp_fd_system_face_dsigma(const vp_fd_system *s, int axis, size_t cell, int side)
{
    if (axis < 0 || axis > 2) return 0;
    size_t total = (size_t)s->nfull[0] * (size_t)s->nfull[1] * (size_t)s->nfull[2];
    if (cell >= total) return 0;
    int ijk[3];
    size_t c = full_to_store(s, cell, ijk);
    if (!c) return 0;
    double g = s->fine.g[axis][c];
    if (g == 0) return 0;
    if (s->face_model) return NAN; /* the caller's face model has the derivatives */
    const size_t r = (size_t)(ijk[1] - s->lo[1]) + (size_t)s->fine.n[1] * (size_t)(ijk[2] - s->lo[2]);
    ijk[axis]++;
    size_t cn = vp_mg_level_index(&s->fine, ijk[0] - s->lo[0], ijk[1] - s->lo[1], ijk[2] - s->lo[2]);
    double s1 = s->sigma[c], s2 = s->sigma[cn];
    double f = frac_of(s, axis, c, r);
    double R = f / s1 + (1 - f) / s2; /* g = ap A/h / R, dR/ds1 = -f/s1^2 */
    return side == 0 ? g * (f / (s1 * s1)) / R : g * ((1 - f) / (s2 * s2)) / R;
}
