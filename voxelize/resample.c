/* Label resampling by majority vote (coarsening) and nearest neighbour (refining): ids are
 * categories, so no interpolation ever produces an id that was not there. */
#include "vp_resample.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Per axis: the fine index range [lo[i], hi[i]) whose centres fall in coarse voxel i; when no
 * fine centre falls inside (refining), the one fine voxel containing the coarse centre. */
static vp_status axis_ranges(int n_in, double sp_in, double org_in, int n_out, double sp_out, double org_out,
                             int **lo, int **hi)
{
    *lo = malloc(sizeof(int) * (size_t)n_out);
    *hi = malloc(sizeof(int) * (size_t)n_out);
    if (!*lo || !*hi) return vp_error_set(VP_ERR_MEM, "resample: out of memory");
    for (int i = 0; i < n_out; i++) {
        /* coarse cell [c0, c1) in fine continuous index units (fine centres at integers) */
        double c0 = (org_out + (i - 0.5) * sp_out - org_in) / sp_in;
        double c1 = (org_out + (i + 0.5) * sp_out - org_in) / sp_in;
        int a = (int)ceil(c0 - 1e-9), b = (int)ceil(c1 - 1e-9);
        if (a < 0) a = 0;
        if (b > n_in) b = n_in;
        if (b <= a) {
            int c = (int)floor((org_out + i * sp_out - org_in) / sp_in + 0.5);
            c = c < 0 ? 0 : c >= n_in ? n_in - 1 : c;
            a = c, b = c + 1;
        }
        (*lo)[i] = a, (*hi)[i] = b;
    }
    return VP_OK;
}

typedef struct {
    uint16_t id;
    int count;
} vote;

/* Majority id over a box of the fine volume; prio[id] breaks ties (higher wins), then lower id. */
static uint16_t majority(const uint16_t *ids, const vp_grid *g, int i0, int i1, int j0, int j1, int k0, int k1,
                         const int *prio, vote *v, int cap)
{
    int nv = 0;
    for (int k = k0; k < k1; k++)
        for (int j = j0; j < j1; j++) {
            const uint16_t *row = ids + vp_grid_index(g, 0, j, k);
            for (int i = i0; i < i1; i++) {
                uint16_t id = row[i];
                int f = 0;
                while (f < nv && v[f].id != id) f++;
                if (f == nv) {
                    if (nv == cap) continue; /* cap >= box size, never reached */
                    v[nv].id = id, v[nv].count = 0, nv++;
                }
                v[f].count++;
            }
        }
    int best = 0;
    for (int f = 1; f < nv; f++) {
        if (v[f].count > v[best].count ||
            (v[f].count == v[best].count &&
             (prio[v[f].id] > prio[v[best].id] || (prio[v[f].id] == prio[v[best].id] && v[f].id < v[best].id))))
            best = f;
    }
    return v[best].id;
}

static void resample_layer(const uint16_t *in, const vp_grid *gi, uint16_t *out, const vp_grid *go, const int *prio,
                           int *const lo[3], int *const hi[3], int box)
{
#pragma omp parallel
    {
        vote *v = malloc(sizeof(vote) * (size_t)box);
#pragma omp for schedule(dynamic)
        for (int k = 0; k < go->nz; k++) {
            if (!v) continue;
            for (int j = 0; j < go->ny; j++)
                for (int i = 0; i < go->nx; i++)
                    out[vp_grid_index(go, i, j, k)] = majority(in, gi, lo[0][i], hi[0][i], lo[1][j], hi[1][j],
                                                               lo[2][k], hi[2][k], prio, v, box);
        }
        free(v);
    }
}

static int *priorities(const vp_tissue_table *t)
{
    int *p = malloc(sizeof(int) * 65536);
    if (!p) return NULL;
    for (int i = 0; i < 65536; i++) p[i] = 0;
    p[0] = INT_MIN; /* outside loses every tie against a tissue */
    for (int r = 0; r < t->n; r++) p[t->rows[r].id] = t->rows[r].priority;
    return p;
}

vp_status vp_labels_resample_spacing(const vp_labels *in, const double spacing_mm[3], vp_labels *out)
{
    vp_labels_init(out);
    const vp_grid *gi = &in->grid;
    if (!in->labels || !vp_grid_valid(gi)) return vp_error_set(VP_ERR_ARG, "resample: empty label volume");
    vp_grid go;
    int n_in[3] = {gi->nx, gi->ny, gi->nz};
    int n_out[3];
    for (int a = 0; a < 3; a++) {
        double s = spacing_mm[a];
        if (!(s > 0) || !isfinite(s))
            return vp_error_set(VP_ERR_ARG, "resample: voxel size %g mm must be a positive number", s);
        double extent = n_in[a] * gi->spacing_mm[a];
        double nf = floor(extent / s + 0.5);
        if (nf < 1) nf = 1;
        if (nf > INT_MAX / 2) return vp_error_set(VP_ERR_MEM, "resample: %g mm voxels give too large a grid", s);
        n_out[a] = (int)nf;
        double centre = gi->origin_mm[a] + 0.5 * (n_in[a] - 1) * gi->spacing_mm[a];
        go.spacing_mm[a] = s;
        go.origin_mm[a] = centre - 0.5 * (n_out[a] - 1) * s;
    }
    go.nx = n_out[0], go.ny = n_out[1], go.nz = n_out[2];

    vp_status st = vp_labels_alloc(out, &go, in->regions != NULL);
    if (st) return st;
    int *lo[3] = {NULL, NULL, NULL}, *hi[3] = {NULL, NULL, NULL};
    int *prio = priorities(&in->tissues), *rprio = in->regions ? priorities(&in->regions_table) : NULL;
    if (!prio || (in->regions && !rprio)) st = vp_error_set(VP_ERR_MEM, "resample: out of memory");
    int box = 1;
    for (int a = 0; a < 3 && !st; a++) {
        st = axis_ranges(n_in[a], gi->spacing_mm[a], gi->origin_mm[a], n_out[a], go.spacing_mm[a], go.origin_mm[a],
                         &lo[a], &hi[a]);
        int w = 1;
        for (int i = 0; !st && i < n_out[a]; i++)
            if (hi[a][i] - lo[a][i] > w) w = hi[a][i] - lo[a][i];
        box *= w;
    }
    if (!st) {
        resample_layer(in->labels, gi, out->labels, &go, prio, lo, hi, box);
        if (in->regions) {
            if (rprio) rprio[0] = INT_MIN;
            resample_layer(in->regions, gi, out->regions, &go, rprio, lo, hi, box);
        }
    }
    if (!st) st = vp_tissue_table_copy(&out->tissues, &in->tissues);
    if (!st) st = vp_tissue_table_copy(&out->regions_table, &in->regions_table);
    for (int l = 0; !st && l < in->n_landmarks; l++)
        st = vp_labels_set_landmark(out, in->landmarks[l].name, in->landmarks[l].xyz_mm);
    if (!st) {
        char note[256];
        snprintf(note, sizeof note, "resampled from %g x %g x %g mm to %g x %g x %g mm (majority vote)",
                 gi->spacing_mm[0], gi->spacing_mm[1], gi->spacing_mm[2], go.spacing_mm[0], go.spacing_mm[1],
                 go.spacing_mm[2]);
        size_t n = (in->provenance ? strlen(in->provenance) : 0) + strlen(note) + 3;
        char *p = malloc(n);
        if (!p) st = vp_error_set(VP_ERR_MEM, "resample: out of memory");
        else {
            snprintf(p, n, "%s%s%s", in->provenance ? in->provenance : "", in->provenance ? "; " : "", note);
            st = vp_labels_set_provenance(out, p);
            free(p);
        }
    }
    for (int a = 0; a < 3; a++) free(lo[a]), free(hi[a]);
    free(prio);
    free(rprio);
    if (st) vp_labels_free(out);
    return st;
}

vp_status vp_labels_resample(const vp_labels *in, double res_mm, vp_labels *out)
{
    double s[3] = {res_mm, res_mm, res_mm};
    return vp_labels_resample_spacing(in, s, out);
}
