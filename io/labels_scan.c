/* The placement's summaries of a .vdb label volume from one streamed pass (vp_labels_scan.h): the
 * pass hands over leaves of 8^3 cells and uniform tiles, each added to the body's box, the planes'
 * counts and the coarse view. */
#include "vp_labels_scan.h"

#include <stdlib.h>
#include <string.h>

#include "vp_vdb_scan.h"

typedef struct {
    vp_labels_scan *s;
    const uint8_t *counted;
    vp_status st; /* the first failure of a leaf's visit (the visitor's leaf returns nothing) */
} scan_ctx;

static int is_counted(const scan_ctx *c, uint16_t id)
{
    return c->counted ? c->counted[id] != 0 : id != 0;
}

static vp_status begin(void *ctx, const int dims[3])
{
    vp_labels_scan *s = ((scan_ctx *)ctx)->s;
    size_t nb = 1;
    for (int a = 0; a < 3; a++) {
        if (dims[a] <= 0) return vp_error_set(VP_ERR_FORMAT, "labels scan: invalid grid dimensions");
        s->dims[a] = dims[a], s->lo[a] = dims[a], s->hi[a] = -1;
        s->cdims[a] = (dims[a] + s->coarse - 1) / s->coarse, nb *= (size_t)s->cdims[a];
        if (!(s->planes[a] = calloc((size_t)dims[a], sizeof *s->planes[a])))
            return vp_error_set(VP_ERR_MEM, "labels scan: out of memory");
    }
    if (!(s->view = calloc(nb, sizeof *s->view))) return vp_error_set(VP_ERR_MEM, "labels scan: out of memory");
    vp_body_mask *m = &s->body;
    size_t nm = 1;
    for (int a = 0; a < 3; a++) m->dims[a] = dims[a], m->bdims[a] = (dims[a] + 7) / 8, nm *= (size_t)m->bdims[a];
    if (!(m->block = calloc(nm, sizeof *m->block))) return vp_error_set(VP_ERR_MEM, "labels scan: out of memory");
    return VP_OK;
}

static size_t mask_block(const vp_body_mask *m, int bi, int bj, int bk)
{
    return (size_t)bi + (size_t)m->bdims[0] * ((size_t)bj + (size_t)m->bdims[1] * (size_t)bk);
}

/* A leaf's body cells (ids not 0, x fastest) into the mask: the block all body, all air, or its
 * bits. The pass visits each block once (a leaf or a tile), so a block is set once. */
static vp_status mask_leaf(vp_body_mask *m, const int origin[3], const uint16_t ids[512])
{
    uint64_t w[8] = {0};
    int n = 0;
    for (int x = 0; x < 512; x++)
        if (ids[x]) w[x >> 6] |= (uint64_t)1 << (x & 63), n++;
    for (int a = 0; a < 3; a++)
        if (origin[a] < 0 || origin[a] >= m->dims[a] || origin[a] % 8)
            return n ? vp_error_set(VP_ERR_FORMAT, "labels scan: a leaf of body cells at (%d, %d, %d) is not a block of the grid",
                                    origin[0], origin[1], origin[2])
                     : VP_OK;
    uint32_t *b = &m->block[mask_block(m, origin[0] / 8, origin[1] / 8, origin[2] / 8)];
    if (n == 0 || n == 512) {
        *b = n ? VP_MASK_BODY : VP_MASK_AIR;
        return VP_OK;
    }
    if (m->n_mixed == m->cap_mixed) {
        const size_t cap = m->cap_mixed ? 2 * m->cap_mixed : 1024;
        uint64_t *r = cap < UINT32_MAX - VP_MASK_MIXED ? realloc(m->bits, cap * sizeof w) : NULL;
        if (!r) return vp_error_set(VP_ERR_MEM, "labels scan: out of memory for the body mask");
        m->bits = r, m->cap_mixed = cap;
    }
    memcpy(m->bits + 8 * m->n_mixed, w, sizeof w);
    *b = VP_MASK_MIXED + (uint32_t)m->n_mixed++;
    return VP_OK;
}

/* The cells lo .. hi (inclusive, inside the grid), all of label id, added to the summaries. */
static void add_box(const scan_ctx *c, const int lo[3], const int hi[3], uint16_t id)
{
    vp_labels_scan *s = c->s;
    if (!id) return;
    for (int a = 0; a < 3; a++) {
        if (lo[a] < s->lo[a]) s->lo[a] = lo[a];
        if (hi[a] > s->hi[a]) s->hi[a] = hi[a];
    }
    const size_t n[3] = {(size_t)(hi[0] - lo[0] + 1), (size_t)(hi[1] - lo[1] + 1), (size_t)(hi[2] - lo[2] + 1)};
    if (is_counted(c, id))
        for (int a = 0; a < 3; a++)
            for (int p = lo[a]; p <= hi[a]; p++) s->planes[a][p] += n[0] * n[1] * n[2] / n[a];
    /* the coarse view: the box's cells in each block it meets */
    const int F = s->coarse;
    for (int bk = lo[2] / F; bk <= hi[2] / F; bk++)
        for (int bj = lo[1] / F; bj <= hi[1] / F; bj++)
            for (int bi = lo[0] / F; bi <= hi[0] / F; bi++) {
                const int b[3] = {bi, bj, bk};
                size_t cells = 1;
                for (int a = 0; a < 3; a++) {
                    const int l = lo[a] > b[a] * F ? lo[a] : b[a] * F, h = hi[a] < b[a] * F + F - 1 ? hi[a] : b[a] * F + F - 1;
                    cells *= (size_t)(h - l + 1);
                }
                s->view[(size_t)bi + (size_t)s->cdims[0] * ((size_t)bj + (size_t)s->cdims[1] * (size_t)bk)] += (uint32_t)cells;
            }
}

static void tile(void *ctx, const int lo[3], const int hi[3], uint16_t id)
{
    add_box(ctx, lo, hi, id);
    /* a tile is whole blocks of 8^3 (clipped to the grid at its far side only): all body */
    vp_body_mask *m = &((scan_ctx *)ctx)->s->body;
    for (int bk = lo[2] / 8; bk <= hi[2] / 8; bk++)
        for (int bj = lo[1] / 8; bj <= hi[1] / 8; bj++)
            for (int bi = lo[0] / 8; bi <= hi[0] / 8; bi++) m->block[mask_block(m, bi, bj, bk)] = VP_MASK_BODY;
}

/* a leaf's cells one by one (as one-cell boxes), clipped to the grid */
static void leaf(void *ctx, const int origin[3], const uint16_t ids[512])
{
    scan_ctx *c = ctx;
    const vp_labels_scan *s = c->s;
    if (!c->st) c->st = mask_leaf(&c->s->body, origin, ids);
    for (int z = 0; z < 8; z++)
        for (int y = 0; y < 8; y++)
            for (int x = 0; x < 8; x++) {
                const int q[3] = {origin[0] + x, origin[1] + y, origin[2] + z};
                const uint16_t id = ids[x + 8 * (y + 8 * z)];
                if (!id || q[0] < 0 || q[1] < 0 || q[2] < 0 || q[0] >= s->dims[0] || q[1] >= s->dims[1] || q[2] >= s->dims[2])
                    continue;
                add_box(ctx, q, q, id);
            }
}

vp_status vp_labels_scan_vdb(const char *path, const uint8_t *counted, int coarse, vp_labels_scan *out)
{
    memset(out, 0, sizeof *out);
    if (coarse < 1) return vp_error_set(VP_ERR_ARG, "labels scan: the coarse view's block must be >= 1 cell (got %d)", coarse);
    out->coarse = coarse;
    scan_ctx c = {out, counted, VP_OK};
    const vp_vdb_label_visitor v = {begin, leaf, tile, &c};
    vp_status st = vp_vdb_scan_labels(path, &v, &out->n_leaves);
    if (!st && c.st) st = c.st;
    if (st) vp_labels_scan_free(out);
    return st;
}

void vp_labels_scan_free(vp_labels_scan *s)
{
    for (int a = 0; a < 3; a++) free(s->planes[a]);
    free(s->view);
    free(s->body.block), free(s->body.bits);
    memset(s, 0, sizeof *s);
}
