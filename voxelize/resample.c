/* Label resampling by majority vote (coarsening) and nearest neighbour (refining): ids are
 * categories, so no interpolation ever produces an id that was not there. A volume with a sub-voxel
 * geometry can instead be resampled through it: the fields interpolated onto the new grid
 * (vp_geometry_resample), the labels their rules' tissues at the new centres, its shells closed. */
#include "vp_resample.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "phantom_grid.h"
#include "vp_log.h"
#include "vp_topology.h"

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

/* Majority id over a box of the fine volume; prio[id] breaks ties (higher wins), then lower id.
 * With `only`, the voxels where only[] is `want` alone vote (0 when none does). *n_votes: the
 * distinct ids that voted. */
static uint16_t majority(const uint16_t *ids, const vp_grid *g, int i0, int i1, int j0, int j1, int k0, int k1,
                         const int *prio, vote *v, int cap, const uint16_t *only, uint16_t want, int *n_votes)
{
    int nv = 0;
    for (int k = k0; k < k1; k++)
        for (int j = j0; j < j1; j++) {
            const uint16_t *row = ids + vp_grid_index(g, 0, j, k);
            for (int i = i0; i < i1; i++) {
                if (only && only[vp_grid_index(g, i, j, k)] != want) continue;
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
    *n_votes = nv;
    if (nv == 0) return 0;
    int best = 0;
    for (int f = 1; f < nv; f++) {
        if (v[f].count > v[best].count ||
            (v[f].count == v[best].count &&
             (prio[v[f].id] > prio[v[best].id] || (prio[v[f].id] == prio[v[best].id] && v[f].id < v[best].id))))
            best = f;
    }
    return v[best].id;
}

/* out = the majority of `in` over each new voxel's box. With only_in (geometry mode: the regions
 * of new labels only_out), the old voxels of the new voxel's tissue alone vote, in the box or,
 * where none is there, the box widened by one old voxel each side (the cap allows for it). */
static void resample_layer(const uint16_t *in, const vp_grid *gi, uint16_t *out, const vp_grid *go, const int *prio,
                           int *const lo[3], int *const hi[3], int cap, const uint16_t *only_in, const uint16_t *only_out)
{
    const int n_in[3] = {gi->nx, gi->ny, gi->nz};
#pragma omp parallel
    {
        vote *v = malloc(sizeof(vote) * (size_t)cap);
#pragma omp for schedule(dynamic)
        for (int k = 0; k < go->nz; k++) {
            if (!v) continue;
            for (int j = 0; j < go->ny; j++)
                for (int i = 0; i < go->nx; i++) {
                    const size_t c = vp_grid_index(go, i, j, k);
                    const uint16_t want = only_out ? only_out[c] : 0;
                    if (only_out && !want) {
                        out[c] = 0;
                        continue;
                    }
                    int b[6] = {lo[0][i], hi[0][i], lo[1][j], hi[1][j], lo[2][k], hi[2][k]}, nv = 0;
                    uint16_t r = majority(in, gi, b[0], b[1], b[2], b[3], b[4], b[5], prio, v, cap, only_in, want, &nv);
                    if (only_in && !nv) {
                        for (int a = 0; a < 3; a++) {
                            b[2 * a] = b[2 * a] > 0 ? b[2 * a] - 1 : 0;
                            b[2 * a + 1] = b[2 * a + 1] < n_in[a] ? b[2 * a + 1] + 1 : n_in[a];
                        }
                        r = majority(in, gi, b[0], b[1], b[2], b[3], b[4], b[5], prio, v, cap, only_in, want, &nv);
                    }
                    out[c] = r;
                }
        }
        free(v);
    }
}

/* The new grid: the same box as gi's voxels, centred on it, n = the rounded ratio of extent to
 * spacing (at least 1) per axis. */
static vp_status resample_grid(const vp_grid *gi, const double spacing_mm[3], vp_grid *go)
{
    int n_in[3] = {gi->nx, gi->ny, gi->nz}, n_out[3];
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
        go->spacing_mm[a] = s;
        go->origin_mm[a] = centre - 0.5 * (n_out[a] - 1) * s;
    }
    go->nx = n_out[0], go->ny = n_out[1], go->nz = n_out[2];
    return VP_OK;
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

/* The labels of out (on its grid, its geometry set) from the geometry's rules at the voxel
 * centres, with the geometry's shells closed, outermost first. */
static vp_status labels_from_geometry(vp_labels *out)
{
    const vp_geometry *geo = out->geometry;
    const size_t plane = (size_t)out->grid.nx * out->grid.ny;
#pragma omp parallel for schedule(dynamic, 1)
    for (int k = 0; k < out->grid.nz; k++) vp_geometry_labels_slice(geo, k, out->labels + plane * (size_t)k);
    uint8_t *inside = calloc(65536, 1);
    if (!inside) return vp_error_set(VP_ERR_MEM, "resample: out of memory");
    vp_status st = VP_OK;
    for (int q = 0; q < geo->n_shell && !st; q++) {
        const vp_geom_shell *sh = &geo->shell[q];
        memset(inside, 0, 65536);
        for (int t = 0; t < sh->n_inside; t++) inside[sh->inside[t]] = 1;
        size_t changed = 0;
        st = vp_labels_close_shell(out, sh->tissue, inside, &changed);
        const vp_tissue *row = vp_tissue_table_find_id(&out->tissues, sh->tissue);
        vp_log_debug("resample: %zu voxels close the %s shell", changed, row ? row->name : "?");
    }
    free(inside);
    return st;
}

/* Both modes: the tables, the labels and regions (majority vote, or the geometry's), the
 * landmarks (RAS mm, so unchanged) and the provenance with what was done. */
vp_status vp_labels_resample_onto(const vp_labels *in, const vp_grid *grid, int by_geometry, vp_labels *out)
{
    vp_labels_init(out);
    const vp_grid *gi = &in->grid;
    if (!in->labels || !vp_grid_valid(gi)) return vp_error_set(VP_ERR_ARG, "resample: empty label volume");
    if (by_geometry && !in->geometry) return vp_error_set(VP_ERR_ARG, "resample: the volume has no sub-voxel geometry");
    if (!vp_grid_valid(grid)) return vp_error_set(VP_ERR_ARG, "resample: the new grid is empty");
    const vp_grid go = *grid;
    vp_status st = VP_OK;
    int n_in[3] = {gi->nx, gi->ny, gi->nz}, n_out[3] = {go.nx, go.ny, go.nz};
    vp_geometry *geo = NULL;
    if (by_geometry) { /* first: its memory check comes before the labels are allocated */
        /* the level sets held whole and copied once more while a .vdb is written (as the phantom
         * counts them), beside the labels, regions and the shells' marks (5 bytes a voxel): all
         * within 0.8 of the memory */
        const double mem = ph_physical_memory_bytes(), rest = 0.8 * mem - 5.0 * (double)vp_grid_count(&go);
        if (mem > 0 && rest <= 0)
            return vp_error_set(VP_ERR_MEM, "resample: %d x %d x %d voxels do not fit in memory with their level "
                                "sets; use a coarser --res, or --labels-only", go.nx, go.ny, go.nz);
        if ((st = vp_geometry_resample(in->geometry, gi, &go, mem > 0 ? 0.5 * rest : 0, &geo)))
            return vp_error_set(st, "resample: %s; use a coarser --res, or --labels-only", vp_error_message());
    }
    st = vp_labels_alloc(out, &go, in->regions != NULL);
    if (st) {
        if (geo) vp_geometry_free(geo), free(geo);
        return st;
    }
    vp_labels_set_geometry(out, geo);
    int *lo[3] = {NULL, NULL, NULL}, *hi[3] = {NULL, NULL, NULL};
    int *prio = priorities(&in->tissues), *rprio = in->regions ? priorities(&in->regions_table) : NULL;
    if (!prio || (in->regions && !rprio)) st = vp_error_set(VP_ERR_MEM, "resample: out of memory");
    int box = 1, wide = 1;
    for (int a = 0; a < 3 && !st; a++) {
        st = axis_ranges(n_in[a], gi->spacing_mm[a], gi->origin_mm[a], n_out[a], go.spacing_mm[a], go.origin_mm[a],
                         &lo[a], &hi[a]);
        int w = 1;
        for (int i = 0; !st && i < n_out[a]; i++)
            if (hi[a][i] - lo[a][i] > w) w = hi[a][i] - lo[a][i];
        box *= w, wide *= w + 2;
    }
    if (!st) st = vp_tissue_table_copy(&out->tissues, &in->tissues);
    if (!st) st = vp_tissue_table_copy(&out->regions_table, &in->regions_table);
    if (!st && by_geometry) st = labels_from_geometry(out);
    else if (!st) resample_layer(in->labels, gi, out->labels, &go, prio, lo, hi, box, NULL, NULL);
    if (!st && in->regions) {
        if (rprio) rprio[0] = INT_MIN;
        /* geometry mode: a region voxel stays a voxel of its tissue (the old voxels of the new
         * voxel's tissue vote) */
        resample_layer(in->regions, gi, out->regions, &go, rprio, lo, hi, by_geometry ? wide : box,
                       by_geometry ? in->labels : NULL, by_geometry ? out->labels : NULL);
    }
    for (int l = 0; !st && l < in->n_landmarks; l++)
        st = vp_labels_set_landmark(out, in->landmarks[l].name, in->landmarks[l].xyz_mm);
    if (!st) {
        char note[256];
        snprintf(note, sizeof note, "resampled from %g x %g x %g mm to %g x %g x %g mm (%s)", gi->spacing_mm[0],
                 gi->spacing_mm[1], gi->spacing_mm[2], go.spacing_mm[0], go.spacing_mm[1], go.spacing_mm[2],
                 by_geometry ? "sub-voxel geometry interpolated, labels from its rules" : "majority vote");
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

/* the centred grid of resample_grid, either mode */
static vp_status resample(const vp_labels *in, const double spacing_mm[3], int by_geometry, vp_labels *out)
{
    vp_labels_init(out);
    if (!in->labels || !vp_grid_valid(&in->grid)) return vp_error_set(VP_ERR_ARG, "resample: empty label volume");
    vp_grid go;
    vp_status st = resample_grid(&in->grid, spacing_mm, &go);
    return st ? st : vp_labels_resample_onto(in, &go, by_geometry, out);
}

vp_status vp_labels_resample_spacing(const vp_labels *in, const double spacing_mm[3], vp_labels *out)
{
    return resample(in, spacing_mm, 0, out);
}

vp_status vp_labels_resample_geometry(const vp_labels *in, const double spacing_mm[3], vp_labels *out)
{
    return resample(in, spacing_mm, 1, out);
}

vp_status vp_labels_resample(const vp_labels *in, double res_mm, vp_labels *out)
{
    double s[3] = {res_mm, res_mm, res_mm};
    return vp_labels_resample_spacing(in, s, out);
}
