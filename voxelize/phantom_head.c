/* The procedural head-neck-shoulders phantom: the continuous anatomy (phantom_anatomy.c) is
 * sampled into its sub-voxel geometry (phantom_head_geometry.c: narrow-band fields and the
 * classification rules: skin (2 mm) and fat under the body surface, then the interior structures
 * in priority order, inner ones first, muscle last), and each voxel takes the tissue of that
 * geometry at its centre. OpenMP over z slices. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "phantom_anatomy.h"
#include "phantom_grid.h"
#include "phantom_head_geometry.h"
#include "phantom_regions.h"
#include "vp_topology.h"
#include "vp_labels_io.h"
#include "vp_log.h"
#include "vp_phantom.h"

/* Labels of slice k: the geometry's tissue at every voxel centre (a block where no field varies
 * has one tissue, computed once), and the cortex region of every grey-matter voxel. */
static void fill_slice(const vp_geometry *geo, uint16_t grey, vp_labels *v, int k)
{
    const vp_grid *g = &v->grid;
    float vals[VP_GEOM_MAX_FIELDS];
    for (int j = 0; j < g->ny; j++) {
        size_t row = vp_grid_index(g, 0, j, k);
        int cached_block = -1;
        uint16_t cached = 0;
        for (int i = 0; i < g->nx; i++) {
            uint16_t t;
            if (vp_geometry_mask(geo, i, j, k) == 0) {
                if (i >> VP_LS_LOG2 != cached_block) {
                    vp_geometry_values(geo, i, j, k, vals);
                    cached = vp_geometry_tissue(geo, vals);
                    cached_block = i >> VP_LS_LOG2;
                }
                t = cached;
            } else {
                vp_geometry_values(geo, i, j, k, vals);
                t = vp_geometry_tissue(geo, vals);
            }
            v->labels[row + i] = t;
            if (t && t == grey) {
                double p[3];
                vp_grid_to_world(g, i, j, k, p);
                v->regions[row + i] = ph_cortex_region(p);
            }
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
static vp_status close_shells(vp_labels *v)
{
    static const char *const cavity[] = {"csf", "grey_matter", "white_matter", "cerebellum", "ventricles", NULL};
    static const struct {
        const char *shell;
        int skip; /* inside: all body tissues but the shells before (and this one), or the cavity list */
    } shells[] = {{"skin", 1}, {"fat", 2}, {"skull", -1}, {"csf", -2}};
    uint8_t *inside = malloc(65536);
    if (!inside) return vp_error_set(VP_ERR_MEM, "head phantom: out of memory");
    vp_status st = VP_OK;
    for (size_t q = 0; q < sizeof shells / sizeof shells[0] && !st; q++) {
        memset(inside, 0, 65536);
        if (shells[q].skip > 0) {
            for (int r = 0; r < v->tissues.n; r++) inside[v->tissues.rows[r].id] = 1;
            for (int p = 0; p < shells[q].skip; p++) inside[vp_tissue_table_find_name(&v->tissues, shells[p].shell)->id] = 0;
        } else {
            for (int c = shells[q].skip == -1 ? 0 : 1; cavity[c]; c++) inside[vp_tissue_table_find_name(&v->tissues, cavity[c])->id] = 1;
        }
        const vp_tissue *t = vp_tissue_table_find_name(&v->tissues, shells[q].shell);
        size_t changed = 0;
        st = vp_labels_close_shell(v, t->id, inside, &changed);
        if (!st) vp_log_debug("head phantom: %zu voxels close the %s shell", changed, t->name);
    }
    free(inside);
    /* a cortex voxel that joined the CSF shell is no longer cortex */
    const vp_tissue *grey = vp_tissue_table_find_name(&v->tissues, "grey_matter");
    const size_t n = vp_grid_count(&v->grid);
    for (size_t c = 0; c < n && !st && grey; c++)
        if (v->regions[c] && v->labels[c] != grey->id) v->regions[c] = 0;
    return st;
}

static vp_status head_tables(vp_labels *v)
{
    vp_status s = vp_tissue_table_read_shipped("tissues_table51.tsv", &v->tissues);
    if (s) return s;
    vp_tissue_table_free(&v->regions_table);
    return ph_region_table(&v->regions_table);
}

vp_status vp_phantom_head(double res_mm, vp_labels *out)
{
    double lo[3], hi[3];
    ph_body_box(lo, hi);
    vp_status s = ph_grid_alloc("head", lo, hi, res_mm, 1, out);
    if (s) return s;
    double t0 = vp_time_now();
    if ((s = head_tables(out)) || (s = ph_head_geometry(out))) {
        vp_labels_free(out);
        return s;
    }
    const vp_geometry *geo = out->geometry;
    vp_log_debug("head phantom: geometry (%d fields) in %.2f s, %.1f MB", geo->n_field, vp_time_now() - t0,
                 vp_geometry_bytes(geo) / 1e6);
    const vp_tissue *grey = vp_tissue_table_find_name(&out->tissues, "grey_matter");
    const vp_grid *g = &out->grid;
    vp_progress prog = vp_progress_start("head phantom", (size_t)g->nz);
    int done = 0;
#pragma omp parallel for schedule(dynamic, 1)
    for (int k = 0; k < g->nz; k++) {
        fill_slice(geo, grey ? grey->id : 0, out, k);
        int d;
#pragma omp atomic capture
        d = ++done;
#ifdef _OPENMP
        if (omp_get_thread_num() == 0)
#endif
            vp_progress_step(&prog, (size_t)d);
    }
    vp_progress_end(&prog);
    if ((s = close_shells(out))) {
        vp_labels_free(out);
        return s;
    }
    vp_log_debug("head phantom: %d x %d x %d voxels of %g mm in %.2f s", g->nx, g->ny, g->nz, res_mm,
                 vp_time_now() - t0);
    char prov[256];
    snprintf(prov, sizeof prov,
             "voxphantom procedural head-neck-shoulders phantom (docs/phantoms.md), %g mm voxels, tissues of the "
             "study's Table 5.1",
             res_mm);
    if (!(s = set_landmarks(out))) s = vp_labels_set_provenance(out, prov);
    if (s) vp_labels_free(out);
    return s;
}
