/* The procedural head-neck-shoulders phantom: each voxel takes the tissue of the continuous
 * anatomy (phantom_anatomy.c) at its centre. Skin (2 mm) and fat are shells under the body
 * surface; beneath them the interior structures are tested in priority order, inner ones first,
 * and what is left is muscle. OpenMP over z slices; blocks far outside the body or deep under
 * the fat skip the body field, and each row tests only the structures whose bounds hold it. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "phantom_anatomy.h"
#include "phantom_grid.h"
#include "phantom_regions.h"
#include "vp_labels_io.h"
#include "vp_log.h"
#include "vp_phantom.h"

#define SKIN_MM 2.0

enum {
    T_SKIN, T_FAT, T_MUSCLE, T_SKULL, T_JAW, T_SPINE, T_SCAPULA, T_HUMERUS, T_CSF, T_GREY, T_WHITE, T_CEREBELLUM,
    T_VENTRICLES, T_EYE, T_TONGUE, T_SINUS, T_LUNG, T_TRACHEA, T_AORTA, T_CAVA, T_N
};
static const char *const k_tissue_names[T_N] = {
    "skin",  "fat",        "muscle",      "skull",     "jaw",        "spine",      "scapula",
    "humerus", "csf",      "grey_matter", "white_matter", "cerebellum", "ventricles", "eye",
    "tongue", "sinus",     "lung",        "trachea",   "aorta",      "vena_cava"};

typedef struct {
    uint16_t id[T_N];
    ph_bounds bounds[PH_N_STRUCT];
} head_ctx;

#define HAS(m, s) ((m) & (1u << (s)))

/* Tissue (T_*) at a point p under the fat; *region receives the cortex region for grey matter,
 * else 0. m: the structures whose bounds hold p. */
static int classify_interior(const double p[3], uint32_t m, uint16_t *region)
{
    *region = 0;
    if (HAS(m, PH_SINUS) && ph_sinus(p) < 0) return T_SINUS;
    if (HAS(m, PH_EYE) && ph_eye(p) < 0) return T_EYE;
    if (HAS(m, PH_CRANIUM)) {
        double c = ph_cavity(p);
        if (c < 0) {
            if (ph_ventricles(p) < 0) return T_VENTRICLES;
            if (ph_cerebellum(p) < 0) return T_CEREBELLUM;
            double h = ph_cerebrum(p);
            if (h < 0 && h > -ph_grey_mm(p)) {
                *region = ph_cortex_region(p);
                return T_GREY;
            }
            /* the brainstem ends above the foramen, inside the closed CSF shell */
            if (h < 0 || (c < -PH_CSF_MM && ph_brainstem(p) < 0)) return T_WHITE;
            return T_CSF;
        }
        if (c < PH_SKULL_MM) return T_SKULL;
    }
    if (HAS(m, PH_FACEBONE) && ph_facebone(p) < 0) return T_SKULL;
    if (HAS(m, PH_TONGUE) && ph_tongue(p) < 0) return T_TONGUE;
    if (HAS(m, PH_JAW) && ph_jaw(p) < 0) return T_JAW;
    if (HAS(m, PH_TRACHEA) && ph_trachea(p) < 0) return T_TRACHEA;
    if (HAS(m, PH_AORTA) && ph_aorta(p) < 0) return T_AORTA;
    if (HAS(m, PH_CAVA) && ph_cava(p) < 0) return T_CAVA;
    if (HAS(m, PH_LUNG) && ph_lung(p) < 0) return T_LUNG;
    if (HAS(m, PH_SPINE) && ph_spine(p) < 0) return T_SPINE;
    if (HAS(m, PH_SCAPULA) && ph_scapula(p) < 0) return T_SCAPULA;
    if (HAS(m, PH_HUMERUS) && ph_humerus(p) < 0) return T_HUMERUS;
    return T_MUSCLE;
}

/* Tissue (T_*) at p, or -1 outside the body. */
static int classify(const double p[3], uint32_t m, uint16_t *region)
{
    *region = 0;
    double under = SKIN_MM + ph_fat_mm(p[2]);
    double b = ph_body(p, m, under + 1);
    if (b > 0) return -1;
    if (b > -SKIN_MM) return T_SKIN;
    if (b > -under) return T_FAT;
    return classify_interior(p, m, region);
}

/* Blocks of BLOCK x BLOCK voxels of a slice, sorted by the body field at their centre (a
 * distance-like field, slope below 2): wholly outside, wholly under the fat, or near the skin. */
#define BLOCK 8
enum { BLOCK_OUT, BLOCK_EDGE, BLOCK_IN };

static void classify_blocks(const vp_grid *g, int k, unsigned char *state, int nbx, int nby)
{
    double res = g->spacing_mm[0], half = res * (BLOCK - 1) / 2.0 * sqrt(2.0), z = g->origin_mm[2] + k * res;
    double deep = 2 * half + SKIN_MM + ph_fat_mm(z) + 1;
    for (int by = 0; by < nby; by++)
        for (int bx = 0; bx < nbx; bx++) {
            double c[3] = {g->origin_mm[0] + (bx * BLOCK + (BLOCK - 1) / 2.0) * res,
                           g->origin_mm[1] + (by * BLOCK + (BLOCK - 1) / 2.0) * res, z};
            double b = ph_body(c, PH_ALL_PARTS, deep + 1);
            state[by * nbx + bx] = b > 2 * half + 1 ? BLOCK_OUT : b < -deep ? BLOCK_IN : BLOCK_EDGE;
        }
}

static void fill_slice(const head_ctx *ctx, vp_labels *v, int k, uint32_t *mask, unsigned char *block)
{
    const vp_grid *g = &v->grid;
    const int nbx = (g->nx + BLOCK - 1) / BLOCK, nby = (g->ny + BLOCK - 1) / BLOCK;
    classify_blocks(g, k, block, nbx, nby);
    const double x0 = g->origin_mm[0], dx = g->spacing_mm[0];
    const uint32_t body_parts = (1u << PH_N_BODY_PARTS) - 1;
    for (int j = 0; j < g->ny; j++) {
        double p[3];
        vp_grid_to_world(g, 0, j, k, p);
        /* Row mask: each structure whose bounds hold this row marks its x range (both sides
         * for paired structures). */
        memset(mask, 0, (size_t)g->nx * sizeof *mask);
        int any = 0;
        for (int s = 0; s < PH_N_STRUCT; s++) {
            const ph_bounds *b = &ctx->bounds[s];
            if (p[1] < b->lo[1] || p[1] > b->hi[1] || p[2] < b->lo[2] || p[2] > b->hi[2]) continue;
            for (int side = 0; side < (b->paired ? 2 : 1); side++) {
                double lo = side ? -b->hi[0] : b->lo[0], hi = side ? -b->lo[0] : b->hi[0];
                int i0 = (int)ceil((lo - x0) / dx), i1 = (int)floor((hi - x0) / dx);
                if (i0 < 0) i0 = 0;
                if (i1 > g->nx - 1) i1 = g->nx - 1;
                for (int i = i0; i <= i1; i++) mask[i] |= 1u << s;
                any |= i0 <= i1;
            }
        }
        if (!any) continue; /* labels are zeroed: outside */
        size_t row = vp_grid_index(g, 0, j, k);
        const unsigned char *brow = block + (j / BLOCK) * nbx;
        for (int i = 0; i < g->nx; i++) {
            int st = brow[i / BLOCK];
            if (st == BLOCK_OUT || !(mask[i] & body_parts)) continue;
            p[0] = x0 + i * dx;
            uint16_t region;
            int t = st == BLOCK_IN ? classify_interior(p, mask[i], &region) : classify(p, mask[i], &region);
            if (t < 0) continue;
            v->labels[row + i] = ctx->id[t];
            v->regions[row + i] = region;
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

static vp_status head_tables(vp_labels *v, head_ctx *ctx)
{
    vp_status s = vp_tissue_table_read_shipped("tissues_table51.tsv", &v->tissues);
    if (s) return s;
    for (int t = 0; t < T_N; t++) {
        const vp_tissue *row = vp_tissue_table_find_name(&v->tissues, k_tissue_names[t]);
        if (!row)
            return vp_error_set(VP_ERR_FORMAT, "tissues_table51.tsv: the head phantom needs tissue '%s', not in the table",
                                k_tissue_names[t]);
        ctx->id[t] = row->id;
    }
    vp_tissue_table_free(&v->regions_table);
    return ph_region_table(&v->regions_table);
}

vp_status vp_phantom_head(double res_mm, vp_labels *out)
{
    double lo[3], hi[3];
    ph_body_box(lo, hi);
    vp_status s = ph_grid_alloc("head", lo, hi, res_mm, 1, out);
    if (s) return s;
    head_ctx ctx;
    for (int st = 0; st < PH_N_STRUCT; st++) ph_struct_bounds((ph_struct)st, &ctx.bounds[st]);
    if ((s = head_tables(out, &ctx))) {
        vp_labels_free(out);
        return s;
    }
    const vp_grid *g = &out->grid;
    double t0 = vp_time_now();
    vp_progress prog = vp_progress_start("head phantom", (size_t)g->nz);
    int done = 0;
    int failed = 0;
#pragma omp parallel
    {
        uint32_t *mask = malloc((size_t)g->nx * sizeof *mask);
        unsigned char *block = malloc((size_t)((g->nx + BLOCK - 1) / BLOCK) * (size_t)((g->ny + BLOCK - 1) / BLOCK));
        if (!mask || !block) {
#pragma omp atomic write
            failed = 1;
        }
#pragma omp for schedule(dynamic, 1)
        for (int k = 0; k < g->nz; k++) {
            if (!mask || !block) continue;
            fill_slice(&ctx, out, k, mask, block);
            int d;
#pragma omp atomic capture
            d = ++done;
#ifdef _OPENMP
            if (omp_get_thread_num() == 0)
#endif
                vp_progress_step(&prog, (size_t)d);
        }
        free(mask);
        free(block);
    }
    if (failed) {
        vp_progress_end(&prog);
        vp_labels_free(out);
        return vp_error_set(VP_ERR_MEM, "head phantom: out of memory");
    }
    vp_progress_end(&prog);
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
