/* The outer skin of a label volume for nearest-point queries: the centre of every voxel face
 * between the body (label != 0) and the outside (label 0 or beyond the grid), bucketed on a
 * coarse grid so that a query looks at the buckets around the point only. Enclosed air (a sinus
 * labelled 0 inside the head) also has faces; they are inside the body and rarely the nearest. */
#include "vp_positions.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define CELL_MM 8.0

static int is_body(const vp_labels *v, int i, int j, int k)
{
    const vp_grid *g = &v->grid;
    if (i < 0 || j < 0 || k < 0 || i >= g->nx || j >= g->ny || k >= g->nz) return 0;
    return v->labels[vp_grid_index(g, i, j, k)] != 0;
}

void vp_skin_free(vp_skin *s)
{
    free(s->face);
    free(s->start);
    free(s->order);
    memset(s, 0, sizeof *s);
}

static vp_status add_face(vp_skin *s, size_t *cap, const double x[3])
{
    if (s->n == *cap) {
        size_t nc = *cap ? 2 * *cap : 65536;
        float(*f)[3] = realloc(s->face, nc * sizeof *f);
        if (!f) return vp_error_set(VP_ERR_MEM, "skin: out of memory");
        s->face = f, *cap = nc;
    }
    for (int a = 0; a < 3; a++) s->face[s->n][a] = (float)x[a];
    s->n++;
    return VP_OK;
}

static size_t bucket_of(const vp_skin *s, const float x[3])
{
    int b[3];
    for (int a = 0; a < 3; a++) {
        b[a] = (int)floor((x[a] - s->lo[a]) / s->cell_mm);
        b[a] = b[a] < 0 ? 0 : b[a] >= s->nb[a] ? s->nb[a] - 1 : b[a];
    }
    return (size_t)b[0] + (size_t)s->nb[0] * ((size_t)b[1] + (size_t)s->nb[1] * (size_t)b[2]);
}

vp_status vp_skin_build(const vp_labels *v, vp_skin *s)
{
    memset(s, 0, sizeof *s);
    const vp_grid *g = &v->grid;
    static const int nb6[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    size_t cap = 0;
    vp_status st = VP_OK;
    for (int k = 0; k < g->nz && !st; k++)
        for (int j = 0; j < g->ny && !st; j++)
            for (int i = 0; i < g->nx && !st; i++) {
                if (v->labels[vp_grid_index(g, i, j, k)] == 0) continue;
                for (int f = 0; f < 6 && !st; f++) {
                    if (is_body(v, i + nb6[f][0], j + nb6[f][1], k + nb6[f][2])) continue;
                    double x[3];
                    vp_grid_to_world(g, i + 0.5 * nb6[f][0], j + 0.5 * nb6[f][1], k + 0.5 * nb6[f][2], x);
                    st = add_face(s, &cap, x);
                }
            }
    if (!st && s->n == 0) st = vp_error_set(VP_ERR_ARG, "the volume has no labelled voxels (no skin)");
    if (st) {
        vp_skin_free(s);
        return st;
    }
    double hi[3];
    for (int a = 0; a < 3; a++) s->lo[a] = DBL_MAX, hi[a] = -DBL_MAX;
    for (size_t f = 0; f < s->n; f++)
        for (int a = 0; a < 3; a++) s->lo[a] = fmin(s->lo[a], s->face[f][a]), hi[a] = fmax(hi[a], s->face[f][a]);
    s->cell_mm = CELL_MM;
    size_t nbt = 1;
    for (int a = 0; a < 3; a++) {
        s->nb[a] = (int)((hi[a] - s->lo[a]) / s->cell_mm) + 1;
        nbt *= (size_t)s->nb[a];
    }
    /* counting sort of the faces by bucket */
    s->start = calloc(nbt + 1, sizeof *s->start);
    s->order = malloc(s->n * sizeof *s->order);
    if (!s->start || !s->order) {
        vp_skin_free(s);
        return vp_error_set(VP_ERR_MEM, "skin: out of memory");
    }
    for (size_t f = 0; f < s->n; f++) s->start[bucket_of(s, s->face[f]) + 1]++;
    for (size_t b = 0; b < nbt; b++) s->start[b + 1] += s->start[b];
    size_t *fill = malloc(nbt * sizeof *fill);
    if (!fill) {
        vp_skin_free(s);
        return vp_error_set(VP_ERR_MEM, "skin: out of memory");
    }
    memcpy(fill, s->start, nbt * sizeof *fill);
    for (size_t f = 0; f < s->n; f++) s->order[fill[bucket_of(s, s->face[f])]++] = f;
    free(fill);
    return VP_OK;
}

double vp_skin_nearest(const vp_skin *s, const double p[3], double out[3])
{
    /* rings of buckets around p's bucket, until the ring's inner distance exceeds the best */
    int c[3];
    double dbox2 = 0; /* squared distance from p to the bucket grid's box */
    for (int a = 0; a < 3; a++) {
        double t = floor((p[a] - s->lo[a]) / s->cell_mm);
        c[a] = t < 0 ? 0 : t >= s->nb[a] ? s->nb[a] - 1 : (int)t;
        double lo = s->lo[a], hi = s->lo[a] + s->nb[a] * s->cell_mm;
        double d = p[a] < lo ? lo - p[a] : p[a] > hi ? p[a] - hi : 0;
        dbox2 += d * d;
    }
    double best = DBL_MAX;
    size_t bf = 0;
    int rmax = s->nb[0] > s->nb[1] ? s->nb[0] : s->nb[1];
    rmax = rmax > s->nb[2] ? rmax : s->nb[2];
    for (int r = 0; r <= rmax; r++) {
        double inner = r > 0 ? (r - 1) * s->cell_mm : 0;
        if (best < DBL_MAX && inner * inner + dbox2 > best) break;
        for (int dz = -r; dz <= r; dz++)
            for (int dy = -r; dy <= r; dy++)
                for (int dx = -r; dx <= r; dx++) {
                    if (abs(dx) != r && abs(dy) != r && abs(dz) != r) continue; /* the ring only */
                    int b[3] = {c[0] + dx, c[1] + dy, c[2] + dz};
                    if (b[0] < 0 || b[1] < 0 || b[2] < 0 || b[0] >= s->nb[0] || b[1] >= s->nb[1] || b[2] >= s->nb[2])
                        continue;
                    size_t id = (size_t)b[0] + (size_t)s->nb[0] * ((size_t)b[1] + (size_t)s->nb[1] * (size_t)b[2]);
                    for (size_t q = s->start[id]; q < s->start[id + 1]; q++) {
                        const float *f = s->face[s->order[q]];
                        double d2 = (f[0] - p[0]) * (f[0] - p[0]) + (f[1] - p[1]) * (f[1] - p[1]) +
                                    (f[2] - p[2]) * (f[2] - p[2]);
                        if (d2 < best) best = d2, bf = s->order[q];
                    }
                }
    }
    if (out)
        for (int a = 0; a < 3; a++) out[a] = s->face[bf][a];
    return sqrt(best);
}
