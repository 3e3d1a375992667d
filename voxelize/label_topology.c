/* Digital topology of the tissues of a label volume (Betti numbers from the Euler characteristic
 * of the cubical complex and two flood fills per tissue) and the repair of a tissue's shell. The
 * Euler characteristic is summed over the lattice vertices: a vertex's 2x2x2 voxels decide which
 * of the vertex, its three + edges, three + faces and one + cube belong to a tissue, so one pass
 * gives every tissue's chi (a 256-entry table per configuration). */
#include "vp_topology.h"
#include "close_shell_slab.h"

#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

/* Euler contribution v - e + f - c of one lattice vertex whose 8 surrounding voxels are bits of
 * cfg: bit (dx + 2 dy + 4 dz) for the voxel at offset (dx - 1, dy - 1, dz - 1) from the vertex;
 * its + edge along x is shared by the 4 voxels with dx = 1, its + xy face by the 2 with dx = dy = 1,
 * its + cube is the voxel with dx = dy = dz = 1. */
static int euler_of(unsigned cfg)
{
    int v = cfg != 0, e = 0, f = 0, c = (cfg >> 7) & 1;
    for (int a = 0; a < 3; a++) {
        int any_e = 0, any_f = 0;
        for (unsigned q = 0; q < 8; q++) {
            if (!(cfg >> q & 1)) continue;
            int d[3] = {(int)(q & 1), (int)(q >> 1 & 1), (int)(q >> 2 & 1)};
            any_e |= d[a] == 1;                                    /* the + edge along a */
            any_f |= d[(a + 1) % 3] == 1 && d[(a + 2) % 3] == 1; /* the + face normal to a */
        }
        e += any_e, f += any_f;
    }
    return v - e + f - c;
}

static int g_lut[256];
static int g_lut_ready;

static void lut_init(void)
{
    if (g_lut_ready) return;
    for (unsigned c = 0; c < 256; c++) g_lut[c] = euler_of(c);
    g_lut_ready = 1;
}

/* chi of every id (65536 entries, summed by threads over z) */
static vp_status euler_all(const vp_labels *v, long *chi)
{
    const vp_grid *g = &v->grid;
    int nt = 1;
#ifdef _OPENMP
    nt = omp_get_max_threads();
#endif
    long *acc = calloc((size_t)nt * 65536, sizeof *acc);
    if (!acc) return vp_error_set(VP_ERR_MEM, "topology: out of memory");
    lut_init();
#pragma omp parallel
    {
        int me = 0;
#ifdef _OPENMP
        me = omp_get_thread_num();
#endif
        long *my = acc + (size_t)me * 65536;
#pragma omp for schedule(dynamic, 1)
        for (int k = 0; k <= g->nz; k++)
            for (int j = 0; j <= g->ny; j++)
                for (int i = 0; i <= g->nx; i++) {
                    uint16_t id[8];
                    for (unsigned q = 0; q < 8; q++) {
                        int x = i - 1 + (int)(q & 1), y = j - 1 + (int)(q >> 1 & 1), z = k - 1 + (int)(q >> 2 & 1);
                        id[q] = x < 0 || y < 0 || z < 0 || x >= g->nx || y >= g->ny || z >= g->nz
                                    ? 0
                                    : v->labels[vp_grid_index(g, x, y, z)];
                    }
                    for (unsigned q = 0; q < 8; q++) {
                        if (!id[q]) continue;
                        unsigned seen = 0;
                        for (unsigned p = 0; p < q; p++) seen |= id[p] == id[q];
                        if (seen) continue; /* each id once per vertex */
                        unsigned cfg = 0;
                        for (unsigned p = q; p < 8; p++) cfg |= (unsigned)(id[p] == id[q]) << p;
                        my[id[q]] += g_lut[cfg];
                    }
                }
    }
    memset(chi, 0, 65536 * sizeof *chi);
    for (int t = 0; t < nt; t++)
        for (int i = 0; i < 65536; i++) chi[i] += acc[(size_t)t * 65536 + i];
    free(acc);
    return VP_OK;
}

/* A growable FIFO of box indices for the flood fills. */
typedef struct {
    size_t *q;
    size_t head, tail, cap;
} fifo;

static int fifo_push(fifo *f, size_t x)
{
    if (f->tail == f->cap) {
        if (f->head > f->cap / 2) { /* reuse the consumed front */
            memmove(f->q, f->q + f->head, (f->tail - f->head) * sizeof *f->q);
            f->tail -= f->head, f->head = 0;
        } else {
            size_t cap = f->cap ? 2 * f->cap : 4096;
            size_t *q = realloc(f->q, cap * sizeof *q);
            if (!q) return 1;
            f->q = q, f->cap = cap;
        }
    }
    f->q[f->tail++] = x;
    return 0;
}

/* The box of a tissue grown by one voxel (its border lies outside the tissue), as a byte mask:
 * 1 = the tissue, 0 = not (yet) reached, 2 = reached */
typedef struct {
    int lo[3], n[3];
    uint8_t *m;
} boxmask;

static size_t bidx(const boxmask *b, int i, int j, int k)
{
    return (size_t)i + (size_t)b->n[0] * ((size_t)j + (size_t)b->n[1] * (size_t)k);
}

/* Components of the voxels whose mask is `want` (26- or 6-connected), each marked 2 as it is
 * reached; with seed_border, one flood from every box-border voxel first (not counted). */
static long flood_count(boxmask *b, uint8_t want, int conn26, int seed_border, fifo *f)
{
    long count = 0;
    const size_t total = (size_t)b->n[0] * b->n[1] * b->n[2];
    for (size_t s = 0; s < total; s++) {
        if (b->m[s] != want) continue;
        int i = (int)(s % (size_t)b->n[0]), j = (int)(s / (size_t)b->n[0] % (size_t)b->n[1]),
            k = (int)(s / ((size_t)b->n[0] * b->n[1]));
        int border = i == 0 || j == 0 || k == 0 || i == b->n[0] - 1 || j == b->n[1] - 1 || k == b->n[2] - 1;
        if (seed_border && !border) continue;
        b->m[s] = 2;
        f->head = f->tail = 0;
        if (fifo_push(f, s)) return -1;
        if (!seed_border) count++;
        while (f->head < f->tail) {
            size_t x = f->q[f->head++];
            int xi = (int)(x % (size_t)b->n[0]), xj = (int)(x / (size_t)b->n[0] % (size_t)b->n[1]),
                xk = (int)(x / ((size_t)b->n[0] * b->n[1]));
            for (int dk = -1; dk <= 1; dk++)
                for (int dj = -1; dj <= 1; dj++)
                    for (int di = -1; di <= 1; di++) {
                        int nd = (di != 0) + (dj != 0) + (dk != 0);
                        if (!nd || (!conn26 && nd > 1)) continue;
                        int a = xi + di, bb = xj + dj, c = xk + dk;
                        if (a < 0 || bb < 0 || c < 0 || a >= b->n[0] || bb >= b->n[1] || c >= b->n[2]) continue;
                        size_t y = bidx(b, a, bb, c);
                        if (b->m[y] != want) continue;
                        b->m[y] = 2;
                        if (fifo_push(f, y)) return -1;
                    }
        }
    }
    return count;
}

vp_status vp_labels_topology(const vp_labels *v, vp_tissue_topology **out, int *n)
{
    *out = NULL, *n = 0;
    const vp_grid *g = &v->grid;
    long *chi = malloc(65536 * sizeof *chi);
    uint64_t *count = malloc(65536 * sizeof *count);
    int *lo = malloc(65536 * 3 * sizeof *lo), *hi = malloc(65536 * 3 * sizeof *hi);
    vp_tissue_topology *rows = calloc((size_t)v->tissues.n + 1, sizeof *rows);
    fifo f = {0};
    vp_status st = VP_OK;
    if (!chi || !count || !lo || !hi || !rows) {
        st = vp_error_set(VP_ERR_MEM, "topology: out of memory");
        goto done;
    }
    if ((st = euler_all(v, chi))) goto done;
    memset(count, 0, 65536 * sizeof *count);
    for (int i = 0; i < 65536; i++) lo[3 * i] = lo[3 * i + 1] = lo[3 * i + 2] = 1 << 30, hi[3 * i] = hi[3 * i + 1] = hi[3 * i + 2] = -1;
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++)
            for (int i = 0; i < g->nx; i++) {
                uint16_t id = v->labels[vp_grid_index(g, i, j, k)];
                if (!id) continue;
                count[id]++;
                int p[3] = {i, j, k};
                for (int a = 0; a < 3; a++) {
                    if (p[a] < lo[3 * id + a]) lo[3 * id + a] = p[a];
                    if (p[a] > hi[3 * id + a]) hi[3 * id + a] = p[a];
                }
            }
    for (int r = 0; r < v->tissues.n; r++) {
        uint16_t id = v->tissues.rows[r].id;
        if (!count[id]) continue;
        boxmask b;
        size_t total = 1;
        for (int a = 0; a < 3; a++) b.lo[a] = lo[3 * id + a] - 1, b.n[a] = hi[3 * id + a] - lo[3 * id + a] + 3, total *= (size_t)b.n[a];
        b.m = calloc(total, 1);
        if (!b.m) {
            st = vp_error_set(VP_ERR_MEM, "topology: out of memory for tissue %u", id);
            goto done;
        }
        for (int k = 1; k < b.n[2] - 1; k++)
            for (int j = 1; j < b.n[1] - 1; j++)
                for (int i = 1; i < b.n[0] - 1; i++)
                    b.m[bidx(&b, i, j, k)] = v->labels[vp_grid_index(g, b.lo[0] + i, b.lo[1] + j, b.lo[2] + k)] == id;
        long comp = flood_count(&b, 1, 1, 0, &f);                        /* 26-connected pieces */
        long outside = comp < 0 ? -1 : flood_count(&b, 0, 0, 1, &f);     /* the open complement */
        long cav = outside < 0 ? -1 : flood_count(&b, 0, 0, 0, &f);      /* what is left: pockets */
        free(b.m);
        if (comp < 0 || cav < 0) {
            st = vp_error_set(VP_ERR_MEM, "topology: out of memory for tissue %u", id);
            goto done;
        }
        vp_tissue_topology *t = &rows[(*n)++];
        t->id = id, t->voxels = count[id], t->components = comp, t->cavities = cav, t->euler = chi[id];
        t->tunnels = comp + cav - chi[id];
    }
    *out = rows;
    rows = NULL;
done:
    free(chi), free(count), free(lo), free(hi), free(rows), free(f.q);
    return st;
}

size_t vp_close_shell_slab(const vp_grid *g, uint16_t *lab, int b0, int m0, int m1, uint16_t shell, const uint8_t *inside,
                           uint8_t *mark)
{
    const size_t plane = (size_t)g->nx * g->ny, st[3] = {1, (size_t)g->nx, plane};
    size_t cnt = 0;
    /* a slice of the grid outside the buffer is never read: m0 > b0 or m0 = 0, and the buffer
     * holds slice m1 unless m1 = nz (close_shell_slab.h) */
#pragma omp parallel for schedule(dynamic, 1) reduction(+ : cnt)
    for (int k = m0; k < m1; k++)
        for (int j = 0; j < g->ny; j++)
            for (int i = 0; i < g->nx; i++) {
                size_t c = (size_t)i + (size_t)g->nx * j + plane * (size_t)(k - b0);
                mark[c - plane * (size_t)(m0 - b0)] = 0;
                if (!inside[lab[c]]) continue;
                const int p[3] = {i, j, k}, dims[3] = {g->nx, g->ny, g->nz};
                int out = 0;
                for (int a = 0; a < 3 && !out; a++)
                    for (int s = -1; s <= 1 && !out; s += 2) {
                        int q = p[a] + s;
                        uint16_t u = q < 0 || q >= dims[a] ? 0 : lab[s > 0 ? c + st[a] : c - st[a]];
                        out = u != shell && !inside[u];
                    }
                if (out) mark[c - plane * (size_t)(m0 - b0)] = 1, cnt++;
            }
    uint16_t *first = lab + plane * (size_t)(m0 - b0);
    const size_t n = plane * (size_t)(m1 - m0);
#pragma omp parallel for schedule(static)
    for (size_t c = 0; c < n; c++)
        if (mark[c]) first[c] = shell;
    return cnt;
}

vp_status vp_labels_close_shell(vp_labels *v, uint16_t shell, const uint8_t *inside, size_t *changed)
{
    const vp_grid *g = &v->grid;
    uint8_t *mark = malloc(vp_grid_count(g) ? vp_grid_count(g) : 1);
    if (!mark) return vp_error_set(VP_ERR_MEM, "close shells: out of memory");
    *changed = vp_close_shell_slab(g, v->labels, 0, 0, g->nz, shell, inside, mark);
    free(mark);
    return VP_OK;
}

/* The tissues enclosed by shell s: flood the box from its border through every voxel that is
 * neither s nor next to s (26-neighbourhood), then a tissue whose voxels were mostly not reached
 * is inside. */
static vp_status inside_of(const vp_labels *v, uint16_t s, uint8_t *inside)
{
    const vp_grid *g = &v->grid;
    boxmask b = {{-1, -1, -1}, {g->nx + 2, g->ny + 2, g->nz + 2}, NULL};
    size_t total = (size_t)b.n[0] * b.n[1] * b.n[2];
    b.m = calloc(total, 1);
    uint64_t *all = calloc(65536, sizeof *all), *reached = calloc(65536, sizeof *reached);
    fifo f = {0};
    vp_status st = VP_OK;
    if (!b.m || !all || !reached) {
        st = vp_error_set(VP_ERR_MEM, "close shells: out of memory");
        goto done;
    }
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++)
            for (int i = 0; i < g->nx; i++)
                if (v->labels[vp_grid_index(g, i, j, k)] == s)
                    for (int dk = 0; dk <= 2; dk++)
                        for (int dj = 0; dj <= 2; dj++)
                            for (int di = 0; di <= 2; di++) b.m[bidx(&b, i + di, j + dj, k + dk)] = 1;
    if (flood_count(&b, 0, 0, 1, &f) < 0) {
        st = vp_error_set(VP_ERR_MEM, "close shells: out of memory");
        goto done;
    }
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++)
            for (int i = 0; i < g->nx; i++) {
                uint16_t id = v->labels[vp_grid_index(g, i, j, k)];
                all[id]++;
                reached[id] += b.m[bidx(&b, i + 1, j + 1, k + 1)] == 2;
            }
    for (int id = 0; id < 65536; id++) inside[id] = id != s && all[id] && 2 * reached[id] < all[id];
done:
    free(b.m), free(all), free(reached), free(f.q);
    return st;
}

vp_status vp_labels_close_shells(vp_labels *v, const char *const *names, int n, size_t *changed)
{
    *changed = 0;
    uint8_t *inside = malloc(65536);
    if (!inside) return vp_error_set(VP_ERR_MEM, "close shells: out of memory");
    vp_status st = VP_OK;
    for (int i = 0; i < n && !st; i++) {
        const vp_tissue *t = vp_tissue_table_find_name(&v->tissues, names[i]);
        if (!t) {
            st = vp_error_set(VP_ERR_ARG, "--close-shells: no tissue '%s' in the volume's table", names[i]);
            break;
        }
        size_t c = 0;
        if (!(st = inside_of(v, t->id, inside)) && !(st = vp_labels_close_shell(v, t->id, inside, &c))) *changed += c;
    }
    free(inside);
    return st;
}
