/* The procedural head-neck-shoulders phantom: the continuous anatomy (phantom_anatomy.c) is
 * sampled into its sub-voxel geometry (phantom_head_geometry.c: narrow-band fields and the
 * classification rules: skin (2 mm) and fat under the body surface, then the interior structures
 * in priority order, inner ones first, muscle last), and each voxel takes the tissue of that
 * geometry at its centre. Made slab by slab (OpenMP over a slab's z slices), so that a volume too
 * large to hold whole can be written as it is made (vp_phantom_head_stream). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "phantom_anatomy.h"
#include "phantom_grid.h"
#include "phantom_head_geometry.h"
#include "phantom_regions.h"
#include "close_shell_slab.h"
#include "vp_labels_io.h"
#include "vp_log.h"
#include "vp_phantom.h"

/* Labels of slice k into lab (the geometry's tissue at every voxel centre) and the cortex region
 * of every grey-matter voxel into reg (0 elsewhere). */
static void fill_slice(const vp_geometry *geo, const vp_grid *g, uint16_t grey, int k, uint16_t *lab, uint16_t *reg)
{
    vp_geometry_labels_slice(geo, k, lab);
    for (int j = 0; j < g->ny; j++)
        for (int i = 0; i < g->nx; i++) {
            const size_t c = (size_t)g->nx * j + i;
            reg[c] = 0;
            if (lab[c] && lab[c] == grey) {
                double p[3];
                vp_grid_to_world(g, i, j, k, p);
                reg[c] = (uint16_t)ph_cortex_region(p);
            }
        }
}

/* Where the ray o + t dir first enters the body (bisection on the body field). */
static void surface_hit(const double o[3], const double dir[3], double out[3])
{
    double t0 = 0, t1 = 0, p[3];
    for (t1 = 0; t1 < 1000; t1 += 0.25) {
        for (int a = 0; a < 3; a++) p[a] = o[a] + t1 * dir[a];
        if (ph_body(p, PH_ALL_PARTS, 1) <= 0) break;
        t0 = t1;
    }
    for (int it = 0; it < 50; it++) {
        double tm = 0.5 * (t0 + t1);
        for (int a = 0; a < 3; a++) p[a] = o[a] + tm * dir[a];
        if (ph_body(p, PH_ALL_PARTS, 1) <= 0) t1 = tm;
        else t0 = tm;
    }
    for (int a = 0; a < 3; a++) out[a] = o[a] + t1 * dir[a];
}

static vp_status set_landmarks(vp_labels *v)
{
    double acr[3];
    ph_acromion_top(acr);
    const struct {
        const char *name;
        double o[3], dir[3];
    } rays[7] = {
        {"nasion", {0, 300, 24}, {0, -1, 0}},
        {"inion", {0, -300, 8}, {0, 1, 0}},
        {"preauricular_left", {-300, 0, 0}, {1, 0, 0}},
        {"preauricular_right", {300, 0, 0}, {-1, 0, 0}},
        {"vertex", {0, 0, 300}, {0, 0, -1}},
        {"shoulder_left", {-acr[0], acr[1], acr[2] + 150}, {0, 0, -1}},
        {"shoulder_right", {acr[0], acr[1], acr[2] + 150}, {0, 0, -1}},
    };
    vp_status s = VP_OK;
    for (int r = 0; r < 7 && !s; r++) {
        double xyz[3];
        surface_hit(rays[r].o, rays[r].dir, xyz);
        s = vp_labels_set_landmark(v, rays[r].name, xyz);
    }
    return s;
}

/* The shells stay closed at every resolution: where a voxel centre misses a shell thinner than
 * a voxel (the 2 mm skin at 4 mm, the 3 mm CSF at 2 mm), the voxel under the hole that touches the
 * outside through a face joins the shell (vp_labels_close_shell). Outermost first; each shell
 * with the tissues it encloses. The solve takes its cells' tissues from the geometry, so this
 * changes the labels users see, not the physics. */
#define N_SHELLS 4
typedef struct {
    uint16_t id;
    uint8_t inside[65536];
} shell_set;

static void shell_sets(const vp_tissue_table *tt, shell_set *out)
{
    static const char *const cavity[] = {"csf", "grey_matter", "white_matter", "cerebellum", "ventricles", NULL};
    static const struct {
        const char *shell;
        int skip; /* inside: all body tissues but the shells before (and this one), or the cavity list */
    } shells[N_SHELLS] = {{"skin", 1}, {"fat", 2}, {"skull", -1}, {"csf", -2}};
    for (int q = 0; q < N_SHELLS; q++) {
        uint8_t *inside = out[q].inside;
        memset(inside, 0, 65536);
        if (shells[q].skip > 0) {
            for (int r = 0; r < tt->n; r++) inside[tt->rows[r].id] = 1;
            for (int p = 0; p < shells[q].skip; p++) inside[vp_tissue_table_find_name(tt, shells[p].shell)->id] = 0;
        } else {
            for (int c = shells[q].skip == -1 ? 0 : 1; cavity[c]; c++) inside[vp_tissue_table_find_name(tt, cavity[c])->id] = 1;
        }
        out[q].id = vp_tissue_table_find_name(tt, shells[q].shell)->id;
    }
}

/* The shells into the geometry, so that labels made from it on another grid (voxphantom resample)
 * close the same ones. */
static vp_status record_shells(vp_geometry *geo, const shell_set *sets)
{
    vp_status s = VP_OK;
    for (int q = 0; q < N_SHELLS && !s; q++) {
        uint16_t ids[VP_GEOM_MAX_INSIDE];
        int n = 0;
        for (int id = 1; id < 65536; id++) {
            if (!sets[q].inside[id]) continue;
            if (n == VP_GEOM_MAX_INSIDE)
                return vp_error_set(VP_ERR_ARG, "head phantom: shell %u encloses more than %d tissues", sets[q].id,
                                    VP_GEOM_MAX_INSIDE);
            ids[n++] = (uint16_t)id;
        }
        s = vp_geometry_add_shell(geo, sets[q].id, n, ids);
    }
    return s;
}

static vp_status head_tables(vp_labels *v)
{
    vp_status s = vp_tissue_table_read_shipped("tissues_table51.tsv", &v->tissues);
    if (s) return s;
    vp_tissue_table_free(&v->regions_table);
    return ph_region_table(&v->regions_table);
}

/* The slab loop: slices k0 .. k1 - 1 come out of a window of raw slices r0 .. r1 - 1 (N_SHELLS more
 * on each side, where the grid has them), whose shells are closed pass by pass on a copy, each pass
 * one slice narrower on each side (close_shell_slab.h); the raw slices the next slab shares are
 * moved to the front of the window instead of being made again. */
typedef struct {
    uint16_t *raw, *reg, *work;
    uint8_t *mark;
    int cap; /* slices each buffer holds */
} slab_buffers;

static vp_status make_slabs(const vp_labels *v, const shell_set *sets, slab_buffers *b, vp_slice_sink sink, void *ctx)
{
    const vp_grid *g = &v->grid;
    const vp_tissue *gt = vp_tissue_table_find_name(&v->tissues, "grey_matter");
    const uint16_t grey = gt ? gt->id : 0;
    const size_t plane = (size_t)g->nx * g->ny;
    const int S = b->cap - 2 * N_SHELLS;
    size_t changed[N_SHELLS] = {0};
    vp_progress prog = vp_progress_start("head phantom", (size_t)g->nz);
    vp_status st = VP_OK;
    int p0 = 0, p1 = 0; /* raw slices in the window */
    for (int k0 = 0; k0 < g->nz && !st; k0 += S) {
        const int k1 = k0 + S < g->nz ? k0 + S : g->nz;
        const int r0 = k0 - N_SHELLS > 0 ? k0 - N_SHELLS : 0, r1 = k1 + N_SHELLS < g->nz ? k1 + N_SHELLS : g->nz;
        if (p1 > r0) {
            memmove(b->raw, b->raw + plane * (size_t)(r0 - p0), plane * (size_t)(p1 - r0) * sizeof *b->raw);
            memmove(b->reg, b->reg + plane * (size_t)(r0 - p0), plane * (size_t)(p1 - r0) * sizeof *b->reg);
        } else {
            p1 = r0;
        }
        const int fresh0 = p1;
#pragma omp parallel for schedule(dynamic, 1)
        for (int k = fresh0; k < r1; k++)
            fill_slice(v->geometry, g, grey, k, b->raw + plane * (size_t)(k - r0), b->reg + plane * (size_t)(k - r0));
        p0 = r0, p1 = r1;
        memcpy(b->work, b->raw, plane * (size_t)(r1 - r0) * sizeof *b->work);
        for (int q = 0; q < N_SHELLS; q++) {
            int m0 = k0 - N_SHELLS + q + 1, m1 = k1 + N_SHELLS - q - 1;
            changed[q] += vp_close_shell_slab(g, b->work, r0, m0 > 0 ? m0 : 0, m1 < g->nz ? m1 : g->nz, sets[q].id,
                                              sets[q].inside, b->mark);
        }
        for (int k = k0; k < k1 && !st; k++) {
            uint16_t *lab = b->work + plane * (size_t)(k - r0), *reg = b->reg + plane * (size_t)(k - r0);
            for (size_t c = 0; c < plane; c++) /* a cortex voxel that joined the CSF shell is no longer cortex */
                if (lab[c] != grey) reg[c] = 0;
            st = sink(ctx, k, lab, reg);
        }
        vp_progress_step(&prog, (size_t)k1);
    }
    vp_progress_end(&prog);
    for (int q = 0; q < N_SHELLS && !st; q++)
        vp_log_debug("head phantom: %zu voxels close the %s shell", changed[q],
                     vp_tissue_table_find_id(&v->tissues, sets[q].id)->name);
    return st;
}

/* Everything of the phantom but its labels (tables, geometry, landmarks, provenance) on v's
 * grid, then the labels slab by slab into sink. Buffers of at most about 128 MB. */
static vp_status head_make(vp_labels *v, vp_slice_sink sink, void *ctx)
{
    double t0 = vp_time_now();
    vp_status s;
    if ((s = head_tables(v)) || (s = ph_head_geometry(v))) return s;
    const vp_geometry *geo = v->geometry;
    vp_log_debug("head phantom: geometry (%d fields) in %.2f s, %.1f MB", geo->n_field, vp_time_now() - t0,
                 vp_geometry_bytes(geo) / 1e6);
    const vp_grid *g = &v->grid;
    const size_t plane = (size_t)g->nx * g->ny;
    size_t per = (size_t)128e6 / (plane * 7);
    int S = per > (size_t)g->nz ? g->nz : per < 8 ? 8 : (int)per;
    const char *env = getenv("VP_PHANTOM_SLAB"); /* a test hook: slices per slab */
    if (env && atoi(env) > 0) S = atoi(env);
    slab_buffers b = {NULL, NULL, NULL, NULL, S + 2 * N_SHELLS};
    const size_t n = plane * (size_t)b.cap;
    shell_set *sets = malloc(N_SHELLS * sizeof *sets);
    b.raw = malloc(n * sizeof *b.raw), b.reg = malloc(n * sizeof *b.reg), b.work = malloc(n * sizeof *b.work);
    b.mark = malloc(n);
    if (!sets || !b.raw || !b.reg || !b.work || !b.mark) s = vp_error_set(VP_ERR_MEM, "head phantom: out of memory for a slab");
    if (!s) shell_sets(&v->tissues, sets), s = record_shells(v->geometry, sets);
    if (!s) s = make_slabs(v, sets, &b, sink, ctx);
    free(sets), free(b.raw), free(b.reg), free(b.work), free(b.mark);
    if (s) return s;
    vp_log_debug("head phantom: %d x %d x %d voxels of %g mm in %.2f s (slabs of %d slices)", g->nx, g->ny, g->nz,
                 g->spacing_mm[0], vp_time_now() - t0, S);
    char prov[256];
    snprintf(prov, sizeof prov,
             "voxphantom procedural head-neck-shoulders phantom (docs/phantoms.md), %g mm voxels, tissues of the "
             "study's Table 5.1",
             g->spacing_mm[0]);
    if (!(s = set_landmarks(v))) s = vp_labels_set_provenance(v, prov);
    return s;
}

static vp_status dense_sink(void *ctx, int k, const uint16_t *labels, const uint16_t *regions)
{
    vp_labels *v = ctx;
    const size_t plane = (size_t)v->grid.nx * v->grid.ny;
    memcpy(v->labels + plane * (size_t)k, labels, plane * sizeof *labels);
    memcpy(v->regions + plane * (size_t)k, regions, plane * sizeof *regions);
    return VP_OK;
}

vp_status vp_phantom_head(double res_mm, vp_labels *out)
{
    double lo[3], hi[3];
    ph_body_box(lo, hi);
    vp_status s = ph_grid_alloc("head", lo, hi, res_mm, 1, out);
    if (!s) s = head_make(out, dense_sink, out);
    if (s) vp_labels_free(out);
    return s;
}

vp_status vp_phantom_head_stream(double res_mm, vp_labels *meta, vp_slice_sink sink, void *ctx)
{
    double lo[3], hi[3];
    ph_body_box(lo, hi);
    vp_labels_init(meta);
    vp_status s = ph_grid_of("head", lo, hi, res_mm, 0, &meta->grid);
    /* the level sets' narrow bands grow as 1/res^2: 2.7 GB measured at 0.25 mm (0.62 at 0.5),
     * held whole and copied once more while a .vdb is written */
    const double geo_bytes = 2.8e9 * (0.25 / res_mm) * (0.25 / res_mm), mem = ph_physical_memory_bytes();
    if (!s && mem > 0 && 2 * geo_bytes > 0.8 * mem)
        s = vp_error_set(VP_ERR_MEM,
                         "head phantom: %g mm voxels need about %.3g GB for the level sets and their copy in the file, "
                         "more than this machine's %.3g GB allow; use a coarser --res",
                         res_mm, 2 * geo_bytes / 1e9, mem / 1e9);
    if (!s) s = head_make(meta, sink, ctx);
    if (s) vp_labels_free(meta);
    return s;
}
