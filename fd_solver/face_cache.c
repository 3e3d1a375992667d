/* The face compositions of a domain kept between passes (vp_face_geom.h, vp_face_cache_build):
 * composing a face (the tissue pieces along the centre-centre segment, the aperture of a cut
 * face, the moved tangential conductances of its neighbours) costs many level-set reads, and an
 * assembly, a power pass or a sensitivity re-solve asks for every face again with only the
 * conductivities changed. Most faces lie inside one tissue: they keep 2 bits; the others keep a
 * record: their pieces, and a cut face between two tissues its donor geometry (made once here,
 * however many faces ask), a face that may receive its directions and the body beside air.
 * Cells are those of each row of the box from its first to its last conducting cell; the
 * records follow the cells' order, so a cell finds its first record from the one of its group
 * of GROUP cells and the flags before it in the group (4 bytes per GROUP cells instead of 4 per
 * cell). The build reads each cell's field values once for the three faces it starts and the
 * next cell's along the row. */
#include "face_geom_internal.h"
#include "face_scan.h"

#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "vp_log.h"
#include "vp_memory.h"

/* per face: not kept, one piece of the cell's tissue, a record, one piece of the cell's tissue
 * whose record slot (held since the build could not know) receives nothing (the public kinds of
 * vp_face_row.flag, and one odd during the build only) */
enum { F_NONE = VP_FACE_KEPT_NONE, F_ONE = VP_FACE_KEPT_ONE, F_REC = VP_FACE_KEPT_REC, F_HELD = 3 };
static inline int has_slot(unsigned kind) { return kind >= F_REC; }

typedef struct {
    uint32_t p0;    /* first piece in the pool */
    uint32_t w0;    /* first entry in wpool: a donor's dual-cell fractions (n > 1), a receiver's lin (n = 1) */
    float coef;     /* a donor's vp_fg_donor.coef */
    uint8_t n;      /* pieces (at most VP_GEOM_MAX_PIECES) */
    uint8_t nw;     /* entries at w0 */
    uint8_t code;   /* n > 1: DONOR_VALID | t << 1 | (sign > 0) << 3 | linked << 4; n = 1: 2 bits per direction q, 1 + qc of
                       the donor there, 0 none (during the build: 1 for a candidate) */
    uint8_t ap;     /* aperture times AP_DEN: the aperture is a count of the face's samples over their number */
} face_rec;

#define AP_DEN (VP_FACE_SAMPLES * VP_FACE_SAMPLES)
_Static_assert(AP_DEN <= 255 && VP_GEOM_MAX_PIECES <= 255, "face_rec's aperture and piece count are bytes");
static inline float rec_aperture(const face_rec *r) { return (float)r->ap / AP_DEN; }

/* cells per entry of the group index */
#define GROUP 8

enum { DONOR_VALID = 1 };
#define DONOR_KEYS 2 /* wpool entries after a donor's fractions: its vp_face_donor beyond[] and next[] */

struct vp_face_cache {
    const vp_domain *dom;
    const vp_geometry *geo;
    int ny, nz;
    int *i0;           /* per row r = j + ny k: its first kept cell */
    size_t *off;       /* per row: index of that cell in flag; off[nrow] = all kept cells */
    uint8_t *flag;     /* per kept cell: 2 bits per axis (F_*) */
    uint32_t *gidx;    /* per GROUP kept cells: the first record of the group's cells (a cell's records
                          follow those of the cells before it, one per slot axis, in axis order) */
    face_rec *rec;
    vp_geom_piece *piece;
    vp_geom_piece *wpool;
    uint8_t conducts[65536 / 8]; /* bit t: tissue t conducted when the cache was made */
};

static inline int conducts(const float *sig, uint16_t t) { return sig[t] > 0; }

/* record slots of a cell's flag byte (an F_REC or F_HELD face holds one) */
static inline uint32_t nslot(unsigned f) { return (uint32_t)(has_slot(f & 3u) + has_slot(f >> 2 & 3u) + has_slot(f >> 4 & 3u)); }
/* (has_slot is the high bit of each 2-bit kind: nslot of flag bytes is a popcount of those bits) */
#define SLOT_BITS 0x2A2A2A2A2A2A2A2Aull

/* The slots of 8 flag bytes in w: a popcount of their SLOT_BITS by shifts and a multiply (the
 * build targets no popcnt instruction, and __builtin_popcountll is then a libgcc call) */
static inline uint32_t slots_of(uint64_t w)
{
    const uint64_t y = w >> 1, b = 0x0101010101010101ull;
    return (uint32_t)((((y & b) + (y >> 2 & b) + (y >> 4 & b)) * b) >> 56);
}

/* The first record of kept cell x: its group's, then the slots of the cells before it there. */
static inline uint32_t first_rec(const vp_face_cache *c, size_t x)
{
    uint32_t q = c->gidx[x / GROUP];
#if GROUP == 8 && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    /* the group's flags as one word (flag holds whole groups), those before x counted at once */
    uint64_t w;
    memcpy(&w, c->flag + (x - x % GROUP), sizeof w);
    q += slots_of(w & ((1ull << (8 * (x % GROUP))) - 1));
#else
    for (size_t y = x - x % GROUP; y < x; y++) q += nslot(c->flag[y]);
#endif
    return q;
}

/* The record of the face along axis of kept cell x with flag f (F_REC or F_HELD there). */
static inline uint32_t rec_index(const vp_face_cache *c, size_t x, unsigned f, int axis)
{
    return first_rec(c, x) + nslot(f & ((1u << (2 * axis)) - 1));
}

/* A thread's growing list of entries in chunks of CHUNK (8 MiB of pieces: vp_malloc_huge gives
 * blocks from 4 MiB huge pages, whose first touch is a fraction of 4 KiB pages'), never moved: a doubling array copied the 1 mm head's pools at every step into fresh pages, whose
 * first touch costs more than the copy on a virtual machine (core/vp_memory.h). Entry v lies in
 * chunk v / CHUNK; a run of entries that would cross a chunk's end starts the next chunk instead,
 * so that every record's pieces lie together (the gap is never read). */
#define CHUNK_LOG2 20
#define CHUNK ((size_t)1 << CHUNK_LOG2)
typedef struct {
    void **chunk;
    size_t nchunk, cap, n; /* n: entries used, gaps included */
} chunked;

/* Room for m entries of size bytes together: their first entry's pointer (n advanced past them),
 * or NULL without memory. */
static __attribute__((noinline)) int chunked_grow(chunked *a, size_t size)
{
    if (a->nchunk == a->cap) {
        const size_t cap = a->cap ? 2 * a->cap : 16;
        void **q = realloc(a->chunk, cap * sizeof *q);
        if (!q) return -1;
        a->chunk = q, a->cap = cap;
    }
    if (!(a->chunk[a->nchunk] = vp_malloc_huge(CHUNK * size))) return -1;
    a->nchunk++;
    return 0;
}

static inline void *chunked_take(chunked *a, size_t m, size_t size)
{
    size_t at = a->n;
    if ((at & (CHUNK - 1)) + m > CHUNK) at = (at | (CHUNK - 1)) + 1; /* to the next chunk's start */
    if (at + m > a->nchunk * CHUNK && chunked_grow(a, size)) return NULL; /* (once a chunk) */
    a->n = at + m;
    return (char *)a->chunk[at >> CHUNK_LOG2] + (at & (CHUNK - 1)) * size;
}

static inline void *chunked_at(const chunked *a, size_t v, size_t size)
{
    return (char *)a->chunk[v >> CHUNK_LOG2] + (v & (CHUNK - 1)) * size;
}

static void chunked_free(chunked *a)
{
    for (size_t q = 0; q < a->nchunk; q++) free(a->chunk[q]);
    free(a->chunk);
    memset(a, 0, sizeof *a);
}

typedef struct { /* one thread's records while building */
    chunked rec, piece, w; /* face_rec, vp_geom_piece, vp_geom_piece */
    uint64_t *side[3]; /* build_row's side signatures of 3 rows (vp_fs_row_side), by column */
    size_t ahead_r;    /* the row whose own signatures side[1] holds (SIZE_MAX: none) */
    uint8_t *plain;  /* build_row's vp_fs_plain_row */
    const uint8_t *cond; /* vp_fg_conducts per tissue id */
    int fail;
} pool;

/* A record of composition c (its lin, when it has one) and donor geometry dg (or NULL). */
static int pool_add(pool *p, const vp_face_comp *c, const vp_fg_donor *dg, uint8_t code)
{
    const int nw = dg ? dg->nw : c->nl, nkey = dg ? DONOR_KEYS : 0;
    const vp_geom_piece *w = dg ? dg->w : c->lin;
    const int ap = (int)(c->aperture * AP_DEN + 0.5f);
    if (rec_aperture(&(face_rec){.ap = (uint8_t)ap}) != c->aperture || ap < 1 || ap > AP_DEN) return -1; /* cannot happen */
    face_rec *r = chunked_take(&p->rec, 1, sizeof *r);
    vp_geom_piece *pp = chunked_take(&p->piece, (size_t)c->n, sizeof *pp);
    vp_geom_piece *pw = nw + nkey ? chunked_take(&p->w, (size_t)(nw + nkey), sizeof *pw) : NULL;
    if (!r || !pp || (nw + nkey && !pw)) return -1;
    const size_t p0 = p->piece.n - (size_t)c->n, w0 = nw + nkey ? p->w.n - (size_t)(nw + nkey) : p->w.n;
    *r = (face_rec){(uint32_t)p0, (uint32_t)w0, dg ? dg->coef : 0.0f, (uint8_t)c->n, (uint8_t)nw, code, (uint8_t)ap};
    memcpy(pp, c->p, (size_t)c->n * sizeof *c->p);
    if (nw) memcpy(pw, w, (size_t)nw * sizeof *w);
    if (nkey) { /* a donor's keys after its fractions: beyond[0], (beyond[1]); next[0], (next[1]) */
        pw[nw] = (vp_geom_piece){dg->beyond[0], (float)dg->beyond[1]};
        pw[nw + 1] = (vp_geom_piece){dg->next[0], (float)dg->next[1]};
    }
    return 0;
}

/* The donor entry of cut-face record dr (DONOR_VALID) of the face from cell cc along axis. */
static vp_face_donor rec_donor(const vp_face_cache *c, const face_rec *dr, const int cc[3], int axis, uint8_t qc)
{
    const vp_grid *g = &c->dom->grid;
    const size_t x = vp_grid_index(g, cc[0], cc[1], cc[2]);
    const uint16_t *lab = c->dom->labels;
    const vp_geom_piece *key = c->wpool + dr->w0 + dr->nw;
    return (vp_face_donor){c->piece + dr->p0,
                           c->wpool + dr->w0,
                           dr->coef,
                           lab[x],
                           lab[x + (axis == 0 ? 1 : axis == 1 ? (size_t)g->nx : (size_t)g->nx * g->ny)],
                           {key[0].tissue, (uint16_t)key[0].len},
                           {key[1].tissue, (uint16_t)key[1].len},
                           dr->n,
                           dr->nw,
                           qc,
                           (uint8_t)(dr->code >> 4 & 3u)};
}

/* The kept cell of cell (i,j,k) into *x (1), or 0 where c keeps none. */
static inline int kept_cell(const vp_face_cache *c, int i, int j, int k, size_t *x)
{
    if (j < 0 || k < 0 || j >= c->ny || k >= c->nz) return 0;
    const size_t r = (size_t)j + (size_t)c->ny * k;
    const long rel = (long)i - c->i0[r];
    if (rel < 0 || (size_t)rel >= c->off[r + 1] - c->off[r]) return 0;
    *x = c->off[r] + (size_t)rel;
    return 1;
}

/* The record of the face from cell (i,j,k) along axis, or NULL where c keeps none (both
 * cells conducting and in the domain: a face of one tissue, F_ONE). */
static const face_rec *rec_of(const vp_face_cache *c, int i, int j, int k, int axis)
{
    size_t x;
    if (!kept_cell(c, i, j, k, &x)) return NULL;
    const unsigned f = c->flag[x];
    if (((f >> (2 * axis)) & 3u) != F_REC) return NULL;
    return &c->rec[rec_index(c, x, f, axis)];
}

void vp_face_cache_free(vp_face_cache *c)
{
    if (!c) return;
    free(c->i0), free(c->off), free(c->flag), free(c->gidx), free(c->rec), free(c->piece), free(c->wpool);
    free(c);
}

/* Pass 1 over row r: the composition of every face between two conducting cells that starts
 * there, the donor geometry of the cut ones between two tissues, the candidate directions and
 * lin of the ones that may receive. */
static void build_row(const vp_face_geom *m, const vp_fs_side_bits *sb, vp_face_cache *c, size_t r, pool *p, uint32_t *rloc,
                      uint32_t *rcnt)
{
    const vp_domain *d = m->dom;
    const vp_grid *g = &d->grid;
    const float *sig = m->sigma_of_id;
    const int j = (int)(r % (size_t)g->ny), k = (int)(r / (size_t)g->ny);
    const size_t len = c->off[r + 1] - c->off[r];
    vp_fg_vals buf[2], vq;
    vp_fg_vals *cur = &buf[0], *nxt = &buf[1];
    cur->have = 0;
    const size_t first = p->rec.n;
    /* the row's cells and their + neighbours along each axis: row 0 (x + 1 for axis 0), 1 (j + 1),
     * 2 (k + 1). Row (j + 1, k) is the next row r + 1: made over both rows' columns (a voxel's
     * signature is its own, whatever the run), it is that row's own where this thread builds it
     * next (the schedule hands out runs of rows), and a third of the scan is saved. */
    const int a = c->i0[r], n = (int)len + 1, scan = sb->bit[0] >= 0 && len > 0;
    uint8_t *plain = p->plain;
    if (scan) {
        vp_fs_plain_row(d, p->cond, a, (int)len, j, k, plain);
        uint64_t *sw = p->side[0];
        p->side[0] = p->side[1], p->side[1] = sw; /* the old row 1 as row 0 (used where r is ahead_r) */
        if (p->ahead_r != r) vp_fs_row_side(m, sb, a, n, j, k, p->side[0] + a);
        int lo = a, hi = a + n;
        const size_t nlen = j + 1 < g->ny ? c->off[r + 2] - c->off[r + 1] : 0;
        if (nlen) {
            const int a1 = c->i0[r + 1], h1 = a1 + (int)nlen + 1;
            lo = a1 < lo ? a1 : lo, hi = h1 > hi ? h1 : hi;
        }
        vp_fs_row_side(m, sb, lo, hi - lo, j + 1, k, p->side[1] + lo);
        p->ahead_r = nlen ? r + 1 : SIZE_MAX;
        vp_fs_row_side(m, sb, a, n, j, k + 1, p->side[2] + a);
    }
    const uint64_t *side[3] = {p->side[0] + a, p->side[1] + a, p->side[2] + a};
    for (size_t t = 0; t < len && !p->fail; t++) {
        const int i = c->i0[r] + (int)t;
        const size_t x = c->off[r] + t, cell = vp_grid_index(g, i, j, k);
        const uint16_t lc = d->labels[cell];
        nxt->have = 0;
        uint8_t f = 0;
        /* three plain faces (most cells): as the loop below finds them */
        const uint64_t s0 = scan ? side[0][t] : 0;
        if (scan && plain[t] == 7 && side[0][t + 1] == s0 && side[1][t] == s0 && side[2][t] == s0 && conducts(sig, lc)) {
            c->flag[x] = F_ONE | F_ONE << 2 | F_ONE << 4;
            vp_fg_vals *sw = cur;
            cur = nxt, nxt = sw;
            continue;
        }
        for (int axis = 0; axis < 3 && conducts(sig, lc); axis++) {
            const int same = scan && side[axis][axis == 0 ? t + 1 : t] == side[0][t]; /* no level crossed */
            if (same && (plain[t] >> axis & 1)) {
                f |= (uint8_t)(F_ONE << (2 * axis));
                continue;
            }
            int n[3] = {i, j, k};
            n[axis]++;
            if (n[0] >= g->nx || n[1] >= g->ny || n[2] >= g->nz) continue;
            const uint16_t ln = d->labels[vp_grid_index(g, n[0], n[1], n[2])];
            if (!conducts(sig, ln)) continue;
            vp_fg_vals *q = axis == 0 ? nxt : &vq; /* the next cell's values serve it in turn */
            if (axis) vq.have = 0;
            vp_face_comp cp;
            vp_fg_ring ring;
            vp_fg_own(m, i, j, k, axis, same, &cp, cur, q, &ring);
            const unsigned cand = vp_fg_receive(m, i, j, k, axis, &cp, &ring);
            vp_fg_donor dg;
            int donor = cp.n > 1 && lc != ln;
            if (donor) vp_fg_donor_make(m, i, j, k, axis, &cp, cur, q, &dg);
            uint8_t code = 0;
            for (int e = 0; e < 4; e++) code |= (uint8_t)((cand >> e & 1u) << (2 * e));
            if (donor && dg.valid)
                code = (uint8_t)(DONOR_VALID | dg.t << 1 | (dg.sign > 0) << 3 | vp_fg_linked(m, i, j, k, axis) << 4);
            if (cp.n == 1 && cp.p[0].tissue == lc && cp.p[0].len == 1.0f && cp.aperture == 1.0f && !cp.nl && !cand) {
                f |= (uint8_t)(F_ONE << (2 * axis));
            } else if (pool_add(p, &cp, donor && dg.valid ? &dg : NULL, code) == 0) {
                f |= (uint8_t)(F_REC << (2 * axis));
            } else {
                p->fail = 1;
                break;
            }
        }
        c->flag[x] = f;
        vp_fg_vals *sw = cur;
        cur = nxt, nxt = sw;
    }
    rloc[r] = (uint32_t)first, rcnt[r] = (uint32_t)(p->rec.n - first); /* the pool's records of the row */
}

/* Pass 2 over row r: each candidate direction of a receiving face becomes 1 + the qc under
 * which the cut face there gives to it, or 0 where it never does. */
static void resolve_row(vp_face_cache *c, size_t r, uint32_t q)
{
    const vp_grid *g = &c->dom->grid;
    const int j = (int)(r % (size_t)g->ny), k = (int)(r / (size_t)g->ny);
    for (size_t x = c->off[r]; x < c->off[r + 1]; x++) {
        const unsigned f = c->flag[x];
        if (!(f & SLOT_BITS & 0xFFu)) continue; /* no records (most cells) */
        const uint32_t next = q + nslot(f);
        const int i = c->i0[r] + (int)(x - c->off[r]);
        for (int axis = 0; axis < 3; axis++) {
            if (((f >> (2 * axis)) & 3u) != F_REC) continue;
            face_rec *fr = &c->rec[q++];
            if (fr->n != 1 || !fr->code) continue;
            uint8_t code = 0;
            for (int e = 0; e < 4; e++) {
                if (!(fr->code >> (2 * e) & 3u)) continue;
                int cc[3] = {i, j, k};
                cc[vp_fg_dir_axis(axis, e)] += vp_fg_dir_step(e);
                const face_rec *dr = rec_of(c, cc[0], cc[1], cc[2], axis);
                if (!dr || dr->n < 2 || !(dr->code & DONOR_VALID)) continue;
                const vp_fg_donor dg = {1, (dr->code >> 1) & 3, dr->code & 8 ? 1 : -1, 0, 0, {{0, 0}}, {0, 0}, {0, 0}};
                const int qc = vp_fg_donor_qc(&dg, axis, e);
                if (qc >= 0) code |= (uint8_t)((1 + qc) << (2 * e));
            }
            fr->code = code;
        }
        q = next;
    }
}

/* Pass 3 over row r (after pass 2 everywhere: it reads other rows' flags): a receiving face
 * left with nothing is a plain face of its cell's tissue (F_HELD keeps its record slot until pass 4). */
static void demote_row(vp_face_cache *c, size_t r, uint32_t q)
{
    const vp_grid *g = &c->dom->grid;
    const uint16_t *lab = c->dom->labels;
    const int j = (int)(r % (size_t)g->ny), k = (int)(r / (size_t)g->ny);
    for (size_t x = c->off[r]; x < c->off[r + 1]; x++) {
        const unsigned f = c->flag[x];
        if (!(f & SLOT_BITS & 0xFFu)) continue; /* no records (most cells) */
        const uint32_t next = q + nslot(f);
        const int i = c->i0[r] + (int)(x - c->off[r]);
        for (int axis = 0; axis < 3; axis++) {
            if (((f >> (2 * axis)) & 3u) != F_REC) continue;
            const face_rec *fr = &c->rec[q++];
            const vp_geom_piece *p0 = c->piece + fr->p0;
            if (fr->n == 1 && !fr->code && !fr->nw && fr->ap == AP_DEN && p0->len == 1.0f &&
                p0->tissue == lab[vp_grid_index(g, i, j, k)])
                c->flag[x] = (uint8_t)(c->flag[x] | F_HELD << (2 * axis));
        }
        q = next;
    }
}

/* Pass 4 (one thread: the records move down in place): the demoted faces' records dropped and
 * their faces made F_ONE, the group index anew. Returns the records left. */
static size_t drop_held(vp_face_cache *c, size_t ncell)
{
    size_t q = 0, w = 0; /* read, write */
    for (size_t x = 0; x < ncell; x++) {
        if (x % GROUP == 0) c->gidx[x / GROUP] = (uint32_t)w;
        unsigned f = c->flag[x];
        for (int axis = 0; axis < 3; axis++) {
            const unsigned kind = (f >> (2 * axis)) & 3u;
            if (!has_slot(kind)) continue;
            if (kind == F_REC) c->rec[w++] = c->rec[q];
            else f = (f & ~(3u << (2 * axis))) | (unsigned)F_ONE << (2 * axis);
            q++;
        }
        c->flag[x] = (uint8_t)f;
    }
    if (ncell % GROUP == 0) c->gidx[ncell / GROUP] = (uint32_t)w;
    return w;
}

/* The threads' pieces and donor lists into the cache's arrays (thread t's from rbase[2t] and
 * rbase[2t + 1]), chunk by chunk on the threads: the arrays are fresh (the 1 mm head's pieces
 * are over 100 MB), and their pages' first touch, most of a copy's cost, is then shared. Each
 * chunk freed once copied. */
static void copy_chunks(pool *pl, int nth, const size_t *rbase, vp_geom_piece *piece, vp_geom_piece *wpool)
{
    size_t njob = 0;
    for (int t = 0; t < nth; t++) njob += pl[t].piece.nchunk + pl[t].w.nchunk;
#pragma omp parallel for schedule(dynamic, 1)
    for (size_t q = 0; q < njob; q++) {
        size_t x = q;
        int t = 0, wl = 0;
        while (x >= pl[t].piece.nchunk + pl[t].w.nchunk) x -= pl[t].piece.nchunk + pl[t].w.nchunk, t++;
        if (x >= pl[t].piece.nchunk) x -= pl[t].piece.nchunk, wl = 1;
        chunked *a = wl ? &pl[t].w : &pl[t].piece;
        vp_geom_piece *dst = (wl ? wpool + rbase[2 * t + 1] : piece + rbase[2 * t]) + x * CHUNK;
        const size_t m = x + 1 < a->nchunk ? CHUNK : a->n - x * CHUNK;
        memcpy(dst, a->chunk[x], m * sizeof *dst);
        free(a->chunk[x]);
        a->chunk[x] = NULL;
    }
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
    uint8_t *cond = malloc(65536); /* vp_fg_conducts per tissue id */
    if (c) c->i0 = malloc((nrow + 1) * sizeof *c->i0), c->off = calloc(nrow + 1, sizeof *c->off);
    vp_status st = c && pl && row_t && cond && c->i0 && c->off ? VP_OK
                                                               : vp_error_set(VP_ERR_MEM, "faces: out of memory for the cache");
    if (st) goto fail;
    c->dom = d, c->geo = m.geo, c->ny = g->ny, c->nz = g->nz;
    for (int t = 0; t < 65536; t++) {
        if (conducts(sig, (uint16_t)t)) c->conducts[t >> 3] |= (uint8_t)(1u << (t & 7));
        cond[t] = (uint8_t)vp_fg_conducts(&m, (uint16_t)t);
    }
#pragma omp parallel for schedule(dynamic, 256)
    for (size_t r = 0; r < nrow; r++) {
        const uint16_t *lab = d->labels + r * (size_t)g->nx;
        int a = 0, b = g->nx - 1;
        while (a < g->nx && !conducts(sig, lab[a])) a++;
        while (b >= a && !conducts(sig, lab[b])) b--;
        c->i0[r] = a;
        c->off[r + 1] = b >= a ? (size_t)(b - a + 1) : 0;
    }
    for (size_t r = 0; r < nrow; r++) c->off[r + 1] += c->off[r];
    const size_t ncell = c->off[nrow], ngroup = ncell / GROUP + 1;
    c->flag = vp_calloc_huge(ngroup * GROUP, 1); /* whole groups: first_rec reads a group's flags as one word */
    c->gidx = vp_malloc_huge(ngroup * sizeof *c->gidx);
    uint32_t *rloc = malloc((nrow ? nrow : 1) * sizeof *rloc), *rcnt = calloc(nrow ? nrow : 1, sizeof *rcnt);
    size_t *rglob = malloc((nrow + 1) * sizeof *rglob);
    if (!c->flag || !c->gidx || !rloc || !rcnt || !rglob) {
        free(rloc), free(rcnt), free(rglob);
        st = vp_error_set(VP_ERR_MEM, "faces: out of memory for the cache (%zu cells)", ncell);
        goto fail;
    }
    vp_fs_side_bits sb;
    vp_fs_side_bits_make(m.geo, &sb);
    if (sb.blk) { /* vp_fg_get's look-ups and vp_fg_still's sides from the tables */
        m.blk_alloc = sb.alloc, m.blk = sb.blk, m.blk_still = sb.still, m.blk_side = sb.sside;
        for (int f = 0; f < m.geo->n_field; f++)
            for (int l = 0; l < m.geo->field[f].nlevel; l++) m.blk_bit_field[sb.bit[f] + l] = (uint8_t)f;
    }
#pragma omp parallel
    {
        pool *p = &pl[omp_get_thread_num()];
        for (int q = 0; q < 3; q++) p->side[q] = malloc(((size_t)g->nx + 1) * sizeof *p->side[q]);
        p->ahead_r = SIZE_MAX;
        p->plain = malloc((size_t)g->nx + 1);
        p->cond = cond;
        p->fail = !p->side[0] || !p->side[1] || !p->side[2] || !p->plain;
#pragma omp for schedule(dynamic, 16)
        for (size_t r = 0; r < nrow; r++) {
            row_t[r] = (uint16_t)omp_get_thread_num();
            if (!p->fail) build_row(&m, &sb, c, r, p, rloc, rcnt);
        }
    }
    size_t npiece = 0, nw = 0;
    size_t *rbase = calloc((size_t)nth * 2, sizeof *rbase);
    for (int t = 0; t < nth; t++) st = st ? st : pl[t].fail ? vp_error_set(VP_ERR_MEM, "faces: out of memory for the cache") : VP_OK;
    if (!st && !rbase) st = vp_error_set(VP_ERR_MEM, "faces: out of memory for the cache");
    for (int t = 0; !st && t < nth; t++) {
        rbase[2 * t] = npiece, rbase[2 * t + 1] = nw;
        npiece += pl[t].piece.n, nw += pl[t].w.n;
    }
    /* the records in the cells' order: row after row, each row's from its thread's pool */
    rglob[0] = 0;
    for (size_t r = 0; r < nrow; r++) rglob[r + 1] = rglob[r] + rcnt[r];
    const size_t nrec = rglob[nrow];
    size_t nkept = nrec;
    if (!st && (nrec >= UINT32_MAX || npiece >= UINT32_MAX || nw >= UINT32_MAX)) st = vp_error_set(VP_ERR_MEM, "faces: too many faces for the cache");
    if (!st) {
        c->rec = vp_malloc_huge((nrec ? nrec : 1) * sizeof *c->rec);
        c->piece = vp_malloc_huge((npiece ? npiece : 1) * sizeof *c->piece);
        c->wpool = vp_malloc_huge((nw ? nw : 1) * sizeof *c->wpool);
        if (!c->rec || !c->piece || !c->wpool) st = vp_error_set(VP_ERR_MEM, "faces: out of memory for the cache");
    }
    if (!st) {
#pragma omp parallel for schedule(dynamic, 64)
        for (size_t r = 0; r < nrow; r++) {
            const int t = row_t[r];
            face_rec *dst = c->rec + rglob[r];
            for (uint32_t q = 0; q < rcnt[r]; q++) {
                face_rec x = *(const face_rec *)chunked_at(&pl[t].rec, rloc[r] + (size_t)q, sizeof x);
                x.p0 += (uint32_t)rbase[2 * t], x.w0 += (uint32_t)rbase[2 * t + 1];
                dst[q] = x;
            }
            /* the group index: each group's first cell lies in one row */
            uint32_t q = (uint32_t)rglob[r];
            for (size_t x = c->off[r]; x < c->off[r + 1]; x++) {
                if (x % GROUP == 0) c->gidx[x / GROUP] = q;
                q += nslot(c->flag[x]);
            }
        }
        if (ncell % GROUP == 0) c->gidx[ncell / GROUP] = (uint32_t)nrec;
        for (int t = 0; t < nth; t++) chunked_free(&pl[t].rec); /* before the pieces' copies: less memory at once */
        copy_chunks(pl, nth, rbase, c->piece, c->wpool);
#pragma omp parallel for schedule(dynamic, 16)
        for (size_t r = 0; r < nrow; r++) resolve_row(c, r, (uint32_t)rglob[r]);
#pragma omp parallel for schedule(dynamic, 16)
        for (size_t r = 0; r < nrow; r++) demote_row(c, r, (uint32_t)rglob[r]);
        nkept = drop_held(c, ncell);
        face_rec *shrunk = realloc(c->rec, (nkept ? nkept : 1) * sizeof *c->rec);
        if (shrunk) c->rec = shrunk;
    }
    free(rbase), free(rloc), free(rcnt), free(rglob);
    for (int t = 0; t < nth; t++)
        chunked_free(&pl[t].rec), chunked_free(&pl[t].piece), chunked_free(&pl[t].w), free(pl[t].side[0]), free(pl[t].side[1]),
            free(pl[t].side[2]), free(pl[t].plain);
    free(pl), free(row_t), free(cond), free(sb.alloc), free(sb.cside), free(sb.blk), free(sb.still), free(sb.sside);
    if (st) {
        vp_face_cache_free(c);
        return st;
    }
    vp_log_debug("faces: %zu cells, %zu composed faces kept of %zu made (%.1f MB)", ncell, nkept, nrec,
                 (ncell + ngroup * 4.0 + nkept * sizeof(face_rec) + (npiece + nw) * sizeof(vp_geom_piece)) / 1048576.0);
    *out = c;
    return VP_OK;
fail:
    free(pl), free(row_t), free(cond);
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
    vp_face_geom_one_table(m);
}

int vp_face_cache_one(const vp_face_cache *c, int i, int j, int k, int axis, uint16_t *tissue)
{
    size_t x;
    if (!kept_cell(c, i, j, k, &x)) return 0;
    const unsigned kind = (c->flag[x] >> (2 * axis)) & 3u;
    if (kind != F_ONE && kind != F_HELD) return 0;
    *tissue = c->dom->labels[vp_grid_index(&c->dom->grid, i, j, k)];
    return 1;
}

/* Record rc of the face from cell (i,j,k) along axis into out, as vp_face_cache_get gives it. */
static void rec_comp(const vp_face_cache *c, const face_rec *rc, int i, int j, int k, int axis, vp_face_comp *out)
{
    out->aperture = rec_aperture(rc);
    out->nd = out->nl = out->ns = 0;
    out->n = rc->n;
    /* a few pieces: a loop, not a call */
    for (int q = 0; q < rc->n; q++) out->p[q] = c->piece[rc->p0 + q];
    if (rc->n != 1) {
        if (rc->code & DONOR_VALID) {
            const int cc[3] = {i, j, k};
            out->self = rec_donor(c, rc, cc, axis, VP_DONOR_SELF);
            out->self.p = out->p; /* as a fresh composition has it */
            out->ns = 1;
        }
        return;
    }
    out->nl = rc->nw;
    for (int q = 0; q < rc->nw; q++) out->lin[q] = c->wpool[rc->w0 + q];
    for (int e = 0; e < 4 && rc->code; e++) {
        const unsigned qc1 = rc->code >> (2 * e) & 3u;
        if (!qc1) continue;
        int cc[3] = {i, j, k};
        cc[vp_fg_dir_axis(axis, e)] += vp_fg_dir_step(e);
        out->d[out->nd++] = rec_donor(c, rec_of(c, cc[0], cc[1], cc[2], axis), cc, axis, (uint8_t)(qc1 - 1));
    }
}

int vp_face_cache_get(const vp_face_cache *c, int i, int j, int k, int axis, vp_face_comp *out)
{
    size_t x;
    if (!kept_cell(c, i, j, k, &x)) return 0;
    const unsigned f = c->flag[x], kind = (f >> (2 * axis)) & 3u;
    if (kind == F_NONE) return 0;
    if (kind == F_ONE || kind == F_HELD) {
        vp_face_comp_one(out, c->dom->labels[vp_grid_index(&c->dom->grid, i, j, k)]);
        return 1;
    }
    rec_comp(c, &c->rec[rec_index(c, x, f, axis)], i, j, k, axis, out);
    return 1;
}

void vp_face_cache_row(const vp_face_cache *c, int j, int k, vp_face_row *r)
{
    memset(r, 0, sizeof *r);
    r->c = c, r->j = j, r->k = k;
    if (!c || j < 0 || k < 0 || j >= c->ny || k >= c->nz) return;
    const size_t row = (size_t)j + (size_t)c->ny * k;
    r->i0 = c->i0[row], r->len = (int)(c->off[row + 1] - c->off[row]);
    if (!r->len) return;
    r->x0 = c->off[row];
    r->flag = c->flag + r->x0;
    r->lab = c->dom->labels + vp_grid_index(&c->dom->grid, r->i0, j, k);
    r->q = first_rec(c, r->x0);
}

int vp_face_row_get(vp_face_row *r, int i, int axis, uint16_t *tissue, vp_face_comp *out)
{
    const int t = i - r->i0;
    if (t < 0 || t >= r->len) return 0;
    const vp_face_cache *c = r->c;
    const uint8_t *flag = r->flag;
    const unsigned f = flag[t], kind = (f >> (2 * axis)) & 3u;
    if (kind == F_NONE) return 0;
    if (kind != F_REC) { /* (vp_face_row_one's test) */
        *tissue = r->lab[t];
        return 1;
    }
    if (t < r->at) r->at = 0, r->q = first_rec(c, r->x0); /* a step back: from the row's start again */
    for (; r->at < t; r->at++) r->q += nslot(flag[r->at]);
    /* the slots of the axes before this one (nslot of the flag's lower bits: no popcount call) */
    rec_comp(c, &c->rec[r->q + nslot(f & ((1u << (2 * axis)) - 1))], i, r->j, r->k, axis, out);
    return 2;
}
