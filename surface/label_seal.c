/* Label-level sealing before the multi-material extraction. Label topology (`info --topology`,
 * the shells `phantom head` closes) takes a tissue as the union of its closed voxel cubes: two of
 * its voxels that share only an edge or a corner are connected, and the other tissues and the
 * outside pass only through faces. Marching tetrahedra on the Kuhn split connects voxels across
 * three of the six face diagonals and one of the four cube diagonals: a shell joined only through
 * another diagonal is cut there in its surface, while the tissue on the shell's other side gets
 * a tunnel through it whenever it holds the two voxels of the crossing diagonal (a 2 x 2
 * checkerboard). Each tunnel is a thin handle of the surface: the 2 mm head's skin surface had
 * genus 4243 for a genus-0 voxel skin, and smoothing pressed each handle's walls together until
 * TetGen could not recover the boundary. Sealing gives every diagonal between two voxels of one
 * tissue a face-connected path inside its square or cube: the voxels in between are given to that
 * tissue, taken from the tissue with the most voxels among them (the outside first), and only from
 * tissues with more voxels than its own, so a thin shell is never opened to close a bulkier
 * neighbour; a bulkier tissue's diagonal of the split through thinner ones is broken instead, and
 * so is a split diagonal between two other tissues that meet only at the centre of a cube whose six
 * other voxels are of one thinner tissue. Once sealed, a checkerboard square holds a face path of one of its two tissues, and
 * every tetrahedron split agrees with the voxel topology. */
#include <stdint.h>
#include <stdlib.h>

#include "vp_log.h"
#include "vp_memory.h"
#include "vp_surface.h"

typedef struct {
    uint16_t *ids;
    const vp_grid *g;
    int64_t moved;
} sealer;

static size_t at(const vp_grid *g, int i, int j, int k)
{
    return (size_t)i + (size_t)g->nx * ((size_t)j + (size_t)g->ny * (size_t)k);
}

/* Gives voxel v to tissue t (the caller checked that its tissue may give it). */
static void give(sealer *s, int64_t *count, size_t v, uint16_t t)
{
    count[s->ids[v]]--, count[t]++;
    s->ids[v] = t, s->moved++;
}

/* The voxel at (i,j,k) plus the components of d selected by mask (bit 0 x, 1 y, 2 z). */
static size_t step(const vp_grid *g, int i, int j, int k, const int *d, int m)
{
    return at(g, i + (m & 1 ? d[0] : 0), j + (m & 2 ? d[1] : 0), k + (m & 4 ? d[2] : 0));
}

/* The diagonal from (i,j,k) to (i,j,k) + d (components -1, 0, 1, two or three of them non-zero). */
static void seal_one(sealer *s, int64_t *count, int i, int j, int k, const int *d)
{
    const vp_grid *g = s->g;
    int mask = (d[0] != 0) | (d[1] != 0) << 1 | (d[2] != 0) << 2;
    if (i + d[0] < 0 || j + d[1] < 0 || k + d[2] < 0 || i + d[0] >= g->nx || j + d[1] >= g->ny || k + d[2] >= g->nz) return;
    uint16_t t = s->ids[at(g, i, j, k)];
    if (s->ids[step(g, i, j, k, d, mask)] != t) return;
    /* the face-connected paths from a to b: their one or two inner voxels, each a sub-mask of mask */
    int axes[3], na = 0;
    for (int a = 0; a < 3; a++)
        if (mask >> a & 1) axes[na++] = 1 << a;
    int best_path[2] = {0, 0}, best_n = 0;
    int64_t best_score = INT64_MIN;
    int npaths = na == 2 ? 2 : 6;
    for (int p = 0; p < npaths; p++) {
        int inner[2], ni;
        if (na == 2) inner[0] = axes[p], ni = 1;
        else inner[0] = axes[p / 2], inner[1] = inner[0] | axes[(p / 2 + 1 + p % 2) % 3], ni = 2;
        int missing = 0, ok = 1;
        int64_t score = 0;
        for (int q = 0; q < ni; q++) {
            uint16_t u = s->ids[step(g, i, j, k, d, inner[q])];
            if (u == t) continue;
            missing++;
            if (count[u] <= count[t]) ok = 0; /* never from a tissue as small as this one */
            score += count[u];
        }
        if (!missing) return; /* already face-connected */
        if (!ok) continue;
        score = score / missing - (int64_t)(missing - 1) * ((int64_t)1 << 40); /* fewer voxels first, then bulkier donors */
        if (score > best_score) best_score = score, best_n = ni, best_path[0] = inner[0], best_path[1] = ni > 1 ? inner[1] : 0;
    }
    if (!best_n) {
        /* every path needs a voxel of a thinner tissue: that tissue is closed across the square or
         * cube instead, and this one must not pass; the Kuhn split lets it pass only along its own
         * diagonals (all non-zero components of d of one sign), and there the first end goes to the
         * thinnest tissue in between (the outside's cube diagonals through a one-voxel skin) */
        int kuhn = d[0] + d[1] + d[2] == (d[0] != 0) + (d[1] != 0) + (d[2] != 0) ||
                   d[0] + d[1] + d[2] == -((d[0] != 0) + (d[1] != 0) + (d[2] != 0));
        if (!kuhn) return;
        uint16_t u = t;
        for (int m = 1; m < 7; m++) {
            if ((m & mask) != m || m == mask) continue;
            uint16_t w = s->ids[step(g, i, j, k, d, m)];
            if (w != t && (u == t || count[w] < count[u])) u = w;
        }
        if (u != t && count[u] < count[t]) give(s, count, at(g, i, j, k), u);
        return;
    }
    for (int q = 0; q < best_n; q++) {
        size_t v = step(g, i, j, k, d, best_path[q]);
        if (s->ids[v] != t) give(s, count, v, t);
    }
}

/* The cube from (i,j,k) to (i,j,k) + (1,1,1): when its six other voxels are all of one tissue t, its
 * main diagonal (an edge of the split) between two other ids pierces t (a fat voxel and an outside
 * voxel at opposite corners of a cube of one-voxel skin), though they meet only at a point: the end
 * of the bulkier of the two is given to t, when that one is bulkier than t. */
static void seal_ring(sealer *s, int64_t *count, int i, int j, int k)
{
    const vp_grid *g = s->g;
    if (i + 1 >= g->nx || j + 1 >= g->ny || k + 1 >= g->nz) return;
    static const int one[3] = {1, 1, 1};
    uint16_t a = s->ids[at(g, i, j, k)], b = s->ids[step(g, i, j, k, one, 7)];
    uint16_t t = s->ids[step(g, i, j, k, one, 1)];
    if (a == b || t == a || t == b) return;
    for (int m = 2; m < 7; m++)
        if (s->ids[step(g, i, j, k, one, m)] != t) return;
    size_t v = count[a] >= count[b] ? at(g, i, j, k) : step(g, i, j, k, one, 7);
    if (count[s->ids[v]] > count[t]) give(s, count, v, t);
}

vp_status vp_surface_seal_labels(uint16_t *ids, const vp_grid *g, int64_t *moved_voxels)
{
    if (moved_voxels) *moved_voxels = 0;
    int64_t *count = calloc(65536, sizeof(int64_t));
    if (!count) return vp_error_set(VP_ERR_MEM, "surface: out of memory");
    size_t nv = vp_grid_count(g);
    for (size_t v = 0; v < nv; v++) count[ids[v]]++;
    sealer s = {ids, g, 0};
    int passes = 1;
    /* one of each pair of opposite diagonals: 6 face diagonals, 4 cube diagonals */
    static const int dirs[10][3] = {{1, 1, 0}, {1, -1, 0}, {1, 0, 1}, {1, 0, -1}, {0, 1, 1},
                                    {0, 1, -1}, {1, 1, 1}, {1, 1, -1}, {1, -1, 1}, {1, -1, -1}};
    /* a voxel given to a tissue can leave a new unsealed diagonal next to it: repeat until a pass
     * moves nothing (voxels go from bulkier to thinner tissues; the cap only guards against a cycle) */
    for (int pass = 0; pass < 64; pass++) {
        int64_t before = s.moved;
        for (int k = 0; k < g->nz; k++)
            for (int j = 0; j < g->ny; j++)
                for (int i = 0; i < g->nx; i++) {
                    for (int m = 0; m < 10; m++) seal_one(&s, count, i, j, k, dirs[m]);
                    seal_ring(&s, count, i, j, k);
                }
        if (s.moved == before) break;
        passes++;
    }
    vp_log_debug("surface: sealing: %lld voxels in %d passes", (long long)s.moved, passes);
    free(count);
    if (moved_voxels) *moved_voxels = s.moved;
    return VP_OK;
}
