/* The face compositions of a domain kept between passes (vp_face_geom.h, vp_face_cache_build):
 * composing a face (the tissue pieces along the centre-centre segment and the aperture of a cut
 * face) costs many level-set reads, and an assembly, a power pass or a sensitivity re-solve asks
 * for every face again with only the conductivities changed. Most faces lie inside one tissue:
 * they keep 2 bits; the others keep their pieces. Cells are those of each row of the box from its
 * first to its last conducting cell. */
#include "vp_face_geom.h"

#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "vp_log.h"

enum { F_NONE = 0, F_ONE = 1, F_REC = 2 }; /* per face: not kept, one piece of the cell's tissue, a record */

typedef struct {
    uint32_t p0; /* first piece in the pool */
    uint16_t n;
    float aperture;
} face_rec;

struct vp_face_cache {
    const vp_domain *dom;
    const vp_geometry *geo;
    int ny, nz;
    int *i0;           /* per row r = j + ny k: its first kept cell */
    size_t *off;       /* per row: index of that cell in flag and idx; off[nrow] = all kept cells */
    uint8_t *flag;     /* per kept cell: 2 bits per axis (F_*) */
    uint32_t *idx;     /* per kept cell: its first record (then one per F_REC axis, in axis order) */
    face_rec *rec;
    vp_geom_piece *piece;
    uint8_t conducts[65536 / 8]; /* bit t: tissue t conducted when the cache was made */
};

static inline int conducts(const float *sig, uint16_t t) { return sig[t] > 0; }

typedef struct { /* one thread's records while building */
    face_rec *rec;
    size_t nrec, caprec;
    vp_geom_piece *piece;
    size_t npiece, cappiece;
    int fail;
} pool;

static int pool_add(pool *p, const vp_face_comp *c)
{
    if (p->nrec == p->caprec) {
        size_t cap = p->caprec ? 2 * p->caprec : 4096;
        face_rec *r = realloc(p->rec, cap * sizeof *r);
        if (!r) return -1;
        p->rec = r, p->caprec = cap;
    }
    if (p->npiece + (size_t)c->n > p->cappiece) {
        size_t cap = p->cappiece ? 2 * p->cappiece : 16384;
        while (cap < p->npiece + (size_t)c->n) cap *= 2;
        vp_geom_piece *q = realloc(p->piece, cap * sizeof *q);
        if (!q) return -1;
        p->piece = q, p->cappiece = cap;
    }
    p->rec[p->nrec++] = (face_rec){(uint32_t)p->npiece, (uint16_t)c->n, c->aperture};
    memcpy(p->piece + p->npiece, c->p, (size_t)c->n * sizeof *c->p);
    p->npiece += (size_t)c->n;
    return 0;
}

void vp_face_cache_free(vp_face_cache *c)
{
    if (!c) return;
    free(c->i0), free(c->off), free(c->flag), free(c->idx), free(c->rec), free(c->piece);
    free(c);
}

vp_status vp_face_cache_build(const vp_face_geom *m0, vp_face_cache **out)
{
    *out = NULL;
    vp_face_geom m = *m0;
    m.cache = NULL; /* compose afresh */
    const vp_domain *d = m.dom;
    const vp_grid *g = &d->grid;
    const float *sig = m.sigma_of_id;
    const size_t nrow = (size_t)g->ny * g->nz;
    vp_face_cache *c = calloc(1, sizeof *c);
    const int nth = omp_get_max_threads();
    pool *pl = calloc((size_t)nth, sizeof *pl);
    uint16_t *row_t = malloc((nrow ? nrow : 1) * sizeof *row_t);
    if (c) c->i0 = malloc((nrow + 1) * sizeof *c->i0), c->off = calloc(nrow + 1, sizeof *c->off);
    vp_status st = c && pl && row_t && c->i0 && c->off ? VP_OK : vp_error_set(VP_ERR_MEM, "faces: out of memory for the cache");
    if (st) goto fail;
    c->dom = d, c->geo = m.geo, c->ny = g->ny, c->nz = g->nz;
    for (int t = 0; t < 65536; t++)
        if (conducts(sig, (uint16_t)t)) c->conducts[t >> 3] |= (uint8_t)(1u << (t & 7));
#pragma omp parallel for schedule(static)
    for (size_t r = 0; r < nrow; r++) {
        const uint16_t *lab = d->labels + r * (size_t)g->nx;
        int a = 0, b = g->nx - 1;
        while (a < g->nx && !conducts(sig, lab[a])) a++;
        while (b >= a && !conducts(sig, lab[b])) b--;
        c->i0[r] = a;
        c->off[r + 1] = b >= a ? (size_t)(b - a + 1) : 0;
    }
    for (size_t r = 0; r < nrow; r++) c->off[r + 1] += c->off[r];
    const size_t ncell = c->off[nrow];
    c->flag = calloc(ncell ? ncell : 1, 1);
    c->idx = calloc(ncell ? ncell : 1, sizeof *c->idx);
    if (!c->flag || !c->idx) {
        st = vp_error_set(VP_ERR_MEM, "faces: out of memory for the cache (%zu cells)", ncell);
        goto fail;
    }
#pragma omp parallel
    {
        pool *p = &pl[omp_get_thread_num()];
#pragma omp for schedule(dynamic, 16)
        for (size_t r = 0; r < nrow; r++) {
            row_t[r] = (uint16_t)omp_get_thread_num();
            if (p->fail) continue;
            const int j = (int)(r % (size_t)g->ny), k = (int)(r / (size_t)g->ny);
            const size_t len = c->off[r + 1] - c->off[r];
            for (size_t t = 0; t < len && !p->fail; t++) {
                const int i = c->i0[r] + (int)t;
                const size_t x = c->off[r] + t, cell = vp_grid_index(g, i, j, k);
                const uint16_t lc = d->labels[cell];
                if (!conducts(sig, lc)) continue;
                uint8_t f = 0;
                c->idx[x] = (uint32_t)p->nrec; /* made global after the pass */
                for (int axis = 0; axis < 3; axis++) {
                    int n[3] = {i, j, k};
                    n[axis]++;
                    if (n[0] >= g->nx || n[1] >= g->ny || n[2] >= g->nz ||
                        !conducts(sig, d->labels[vp_grid_index(g, n[0], n[1], n[2])]))
                        continue;
                    vp_face_comp cp;
                    vp_face_geom_compose(&m, i, j, k, axis, &cp);
                    if (cp.n == 1 && cp.p[0].tissue == lc && cp.p[0].len == 1.0f && cp.aperture == 1.0f) {
                        f |= (uint8_t)(F_ONE << (2 * axis));
                    } else if (pool_add(p, &cp) == 0) {
                        f |= (uint8_t)(F_REC << (2 * axis));
                    } else {
                        p->fail = 1;
                        break;
                    }
                }
                c->flag[x] = f;
            }
        }
    }
    size_t nrec = 0, npiece = 0;
    size_t *rbase = calloc((size_t)nth * 2, sizeof *rbase);
    for (int t = 0; t < nth; t++) st = st ? st : pl[t].fail ? vp_error_set(VP_ERR_MEM, "faces: out of memory for the cache") : VP_OK;
    if (!st && !rbase) st = vp_error_set(VP_ERR_MEM, "faces: out of memory for the cache");
    for (int t = 0; !st && t < nth; t++) rbase[2 * t] = nrec, rbase[2 * t + 1] = npiece, nrec += pl[t].nrec, npiece += pl[t].npiece;
    if (!st && (nrec >= UINT32_MAX || npiece >= UINT32_MAX)) st = vp_error_set(VP_ERR_MEM, "faces: too many faces for the cache");
    if (!st) {
        c->rec = malloc((nrec ? nrec : 1) * sizeof *c->rec);
        c->piece = malloc((npiece ? npiece : 1) * sizeof *c->piece);
        if (!c->rec || !c->piece) st = vp_error_set(VP_ERR_MEM, "faces: out of memory for the cache");
    }
    for (int t = 0; !st && t < nth; t++) {
        for (size_t q = 0; q < pl[t].nrec; q++) {
            face_rec r = pl[t].rec[q];
            r.p0 += (uint32_t)rbase[2 * t + 1];
            c->rec[rbase[2 * t] + q] = r;
        }
        if (pl[t].npiece) memcpy(c->piece + rbase[2 * t + 1], pl[t].piece, pl[t].npiece * sizeof *c->piece);
    }
    if (!st) {
#pragma omp parallel for schedule(static)
        for (size_t r = 0; r < nrow; r++)
            for (size_t x = c->off[r]; x < c->off[r + 1]; x++) c->idx[x] += (uint32_t)rbase[2 * row_t[r]];
    }
    free(rbase);
    for (int t = 0; t < nth; t++) free(pl[t].rec), free(pl[t].piece);
    free(pl), free(row_t);
    if (st) {
        vp_face_cache_free(c);
        return st;
    }
    vp_log_debug("faces: %zu cells, %zu composed faces kept (%.1f MB)", ncell, nrec,
                 (ncell * 5.0 + nrec * sizeof(face_rec) + npiece * sizeof(vp_geom_piece)) / 1048576.0);
    *out = c;
    return VP_OK;
fail:
    free(pl), free(row_t);
    vp_face_cache_free(c);
    return st;
}

void vp_face_geom_use_cache(vp_face_geom *m, const vp_face_cache *c)
{
    m->cache = NULL;
    if (!c || c->dom != m->dom || c->geo != m->geo) return;
    for (int t = 0; t < 65536; t++)
        if (conducts(m->sigma_of_id, (uint16_t)t) != ((c->conducts[t >> 3] >> (t & 7)) & 1)) return;
    m->cache = c;
}

int vp_face_cache_get(const vp_face_cache *c, int i, int j, int k, int axis, vp_face_comp *out)
{
    if (j < 0 || k < 0 || j >= c->ny || k >= c->nz) return 0;
    const size_t r = (size_t)j + (size_t)c->ny * k;
    const long rel = (long)i - c->i0[r];
    if (rel < 0 || (size_t)rel >= c->off[r + 1] - c->off[r]) return 0;
    const size_t x = c->off[r] + (size_t)rel;
    const unsigned f = c->flag[x], kind = (f >> (2 * axis)) & 3u;
    if (kind == F_NONE) return 0;
    out->aperture = 1.0f;
    if (kind == F_ONE) {
        out->n = 1;
        out->p[0] = (vp_geom_piece){c->dom->labels[vp_grid_index(&c->dom->grid, i, j, k)], 1.0f};
        return 1;
    }
    uint32_t q = c->idx[x];
    for (int a = 0; a < axis; a++) q += ((f >> (2 * a)) & 3u) == F_REC;
    const face_rec *rc = &c->rec[q];
    out->n = rc->n;
    out->aperture = rc->aperture;
    memcpy(out->p, c->piece + rc->p0, (size_t)rc->n * sizeof *out->p);
    return 1;
}
