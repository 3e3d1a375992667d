/* The head phantom's exact geometry (core/vp_geometry.h): its continuous fields sampled in narrow
 * bands and the rules that reproduce phantom_head.c's classification of a point, in the same
 * order (skin and fat under the body surface first, then the interior structures, inner ones
 * first, muscle last), with the same bounds (a structure whose bounds do not hold a point counts
 * as far away). The labels are that classification at the voxel centres; the geometry adds where
 * each interface lies between the centres, for the solver's faces. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "phantom_anatomy.h"
#include "phantom_fields.h"
#include "phantom_head_geometry.h"
#include "phantom_sdf.h"

#define SKIN_MM 2.0
#define FAR_MM 1e4f

typedef struct {
    ph_bounds bounds[PH_N_STRUCT];
    double depth; /* how deep ph_body must be exact: every level of the body fields plus the band */
} head_fields;

typedef struct {
    const head_fields *h;
    int which;
    double top; /* the field's largest level */
} field_ctx;

/* Signed distance-like value of p to a structure's bounds box (negative inside; x folded for
 * paired structures): the largest of the six face distances. */
static double box_distance(const ph_bounds *b, const double p[3])
{
    double x = b->paired ? fabs(p[0]) : p[0];
    /* a paired box folded onto x >= 0 that reaches the midline has no face there */
    double d = b->paired && b->lo[0] <= 0 ? x - b->hi[0] : ph_max(b->lo[0] - x, x - b->hi[0]);
    d = ph_max(d, ph_max(b->lo[1] - p[1], p[1] - b->hi[1]));
    return ph_max(d, ph_max(b->lo[2] - p[2], p[2] - b->hi[2]));
}

/* Structures whose bounds hold p (bit PH_x), as phantom_head.c's row masks. */
static uint32_t mask_at(const head_fields *h, const double p[3])
{
    uint32_t m = 0;
    for (int s = 0; s < PH_N_STRUCT; s++) {
        const ph_bounds *b = &h->bounds[s];
        if (p[1] < b->lo[1] || p[1] > b->hi[1] || p[2] < b->lo[2] || p[2] > b->hi[2]) continue;
        int in = p[0] >= b->lo[0] && p[0] <= b->hi[0];
        if (b->paired) in |= -p[0] >= b->lo[0] && -p[0] <= b->hi[0];
        if (in) m |= 1u << s;
    }
    return m;
}

enum {
    F_BODY, F_FAT, F_SINUS, F_EYE, F_CAVITY, F_VENTRICLES, F_CEREBELLUM, F_CEREBRUM, F_GREY, F_BRAINSTEM, F_FACEBONE,
    F_TONGUE, F_JAW, F_TRACHEA, F_AORTA, F_CAVA, F_LUNG, F_SPINE, F_SCAPULA, F_HUMERUS, F_N
};

static const struct {
    const char *name;
    int structure;     /* whose bounds hold the field's non-constant part */
    double (*fn)(const double p[3]);
    double lipschitz;  /* bound on the field's slope: first-order ellipsoid distances are steeper
                          than 1 inside, by up to the ratio of their semi-axes */
} k_fields[F_N] = {
    {"body", -1, NULL, 2.5},
    {"fat_inner", -1, NULL, 2.5},
    {"sinus", PH_SINUS, ph_sinus, 3.5},
    {"eye", PH_EYE, ph_eye, 1.5},
    {"cavity", PH_CRANIUM, ph_cavity, 2.5},
    {"ventricles", PH_CRANIUM, ph_ventricles, 4.5},
    {"cerebellum", PH_CRANIUM, ph_cerebellum, 2.5},
    {"cerebrum", PH_CRANIUM, ph_cerebrum, 2.5},
    {"grey_inner", PH_CRANIUM, NULL, 3.0},
    {"brainstem", PH_CRANIUM, ph_brainstem, 1.5},
    {"facebone", PH_FACEBONE, ph_facebone, 1.5},
    {"tongue", PH_TONGUE, ph_tongue, 2.5},
    {"jaw", PH_JAW, ph_jaw, 1.5},
    {"trachea", PH_TRACHEA, ph_trachea, 1.5},
    {"aorta", PH_AORTA, ph_aorta, 1.5},
    {"vena_cava", PH_CAVA, ph_cava, 1.5},
    {"lung", PH_LUNG, ph_lung, 3.0},
    {"spine", PH_SPINE, ph_spine, 1.5},
    {"scapula", PH_SCAPULA, ph_scapula, 9.5},
    {"humerus", PH_HUMERUS, ph_humerus, 1.5},
};

static double field_value(const double p[3], const void *vctx)
{
    const field_ctx *c = vctx;
    const head_fields *h = c->h;
    uint32_t m = mask_at(h, p);
    const uint32_t body_parts = (1u << PH_N_BODY_PARTS) - 1;
    switch (c->which) {
    case F_BODY:
        return m & body_parts ? ph_body(p, m, h->depth) : FAR_MM;
    case F_FAT:
        return m & body_parts ? ph_body(p, m, h->depth) + SKIN_MM + ph_fat_mm(p[2]) : FAR_MM;
    case F_GREY:
        return ph_max(ph_cerebrum(p) + ph_grey_mm(p), box_distance(&h->bounds[PH_CRANIUM], p) + c->top);
    default:
        /* phantom_head.c ignores a structure outside its bounds; the field is cut by the bounds
         * box the same way (max with the box's distance, offset by the largest level, so the
         * field stays continuous and every level keeps its meaning inside the box) */
        return ph_max(k_fields[c->which].fn(p), box_distance(&h->bounds[k_fields[c->which].structure], p) + c->top);
    }
}

/* A rule: tissue name, then up to 3 conditions (field, '<' or '>', level mm). */
typedef struct {
    const char *tissue;
    int n;
    struct {
        int field;
        char op;
        float level;
    } c[3];
} rule_def;

/* phantom_head.c's classify() and classify_interior(), condition for condition */
static const rule_def k_rules[] = {
    {NULL, 1, {{F_BODY, '>', 0}}},
    {"skin", 1, {{F_BODY, '>', -SKIN_MM}}},
    {"fat", 1, {{F_FAT, '>', 0}}},
    {"sinus", 1, {{F_SINUS, '<', 0}}},
    {"eye", 1, {{F_EYE, '<', 0}}},
    {"ventricles", 2, {{F_CAVITY, '<', 0}, {F_VENTRICLES, '<', 0}}},
    {"cerebellum", 2, {{F_CAVITY, '<', 0}, {F_CEREBELLUM, '<', 0}}},
    {"grey_matter", 3, {{F_CAVITY, '<', 0}, {F_CEREBRUM, '<', 0}, {F_GREY, '>', 0}}},
    {"white_matter", 2, {{F_CAVITY, '<', 0}, {F_CEREBRUM, '<', 0}}},
    {"white_matter", 2, {{F_CAVITY, '<', -PH_CSF_MM}, {F_BRAINSTEM, '<', 0}}},
    {"csf", 1, {{F_CAVITY, '<', 0}}},
    {"skull", 1, {{F_CAVITY, '<', PH_SKULL_MM}}},
    {"skull", 1, {{F_FACEBONE, '<', 0}}},
    {"tongue", 1, {{F_TONGUE, '<', 0}}},
    {"jaw", 1, {{F_JAW, '<', 0}}},
    {"trachea", 1, {{F_TRACHEA, '<', 0}}},
    {"aorta", 1, {{F_AORTA, '<', 0}}},
    {"vena_cava", 1, {{F_CAVA, '<', 0}}},
    {"lung", 1, {{F_LUNG, '<', 0}}},
    {"spine", 1, {{F_SPINE, '<', 0}}},
    {"scapula", 1, {{F_SCAPULA, '<', 0}}},
    {"humerus", 1, {{F_HUMERUS, '<', 0}}},
    {"muscle", 0, {{0, 0, 0}}},
};
#define N_RULES ((int)(sizeof k_rules / sizeof k_rules[0]))

static vp_status add_rules(vp_geometry *g, const vp_tissue_table *t)
{
    for (int r = 0; r < N_RULES; r++) {
        uint16_t id = 0;
        if (k_rules[r].tissue) {
            const vp_tissue *row = vp_tissue_table_find_name(t, k_rules[r].tissue);
            if (!row) return vp_error_set(VP_ERR_FORMAT, "head phantom geometry: no tissue '%s'", k_rules[r].tissue);
            id = row->id;
        }
        vp_geom_cond c[VP_GEOM_MAX_COND];
        for (int q = 0; q < k_rules[r].n; q++)
            c[q] = (vp_geom_cond){(uint8_t)k_rules[r].c[q].field, k_rules[r].c[q].op == '>', k_rules[r].c[q].level};
        vp_status st = vp_geometry_add_rule(g, id, k_rules[r].n, c);
        if (st) return st;
    }
    return VP_OK;
}

vp_status ph_head_geometry(vp_labels *v)
{
    const vp_grid *grid = &v->grid;
    head_fields h;
    for (int s = 0; s < PH_N_STRUCT; s++) ph_struct_bounds((ph_struct)s, &h.bounds[s]);
    const double res = grid->spacing_mm[0], band = 2.0 * res;
    /* exact to below the deepest body level (skin + the thickest fat) by more than a block's reach */
    h.depth = SKIN_MM + 6.0 + 1.5 * 0.5 * (VP_LS_DIM - 1) * sqrt(3.0) * res + band + 1;
    vp_geometry *g = malloc(sizeof *g);
    if (!g) return vp_error_set(VP_ERR_MEM, "head phantom: out of memory for the geometry");
    int dims[3] = {grid->nx, grid->ny, grid->nz};
    vp_status st = vp_geometry_init(g, dims, band);
    double blo[3], bhi[3];
    ph_body_box(blo, bhi);
    for (int f = 0; f < F_N && !st; f++) {
        float levels[VP_GEOM_MAX_LEVELS];
        int nl = 0;
        for (int r = 0; r < N_RULES; r++)
            for (int q = 0; q < k_rules[r].n; q++) {
                if (k_rules[r].c[q].field != f) continue;
                int known = 0;
                for (int l = 0; l < nl; l++) known |= levels[l] == k_rules[r].c[q].level;
                if (!known && nl < VP_GEOM_MAX_LEVELS) levels[nl++] = k_rules[r].c[q].level;
            }
        double lo[3], hi[3];
        if (k_fields[f].structure < 0) {
            memcpy(lo, blo, sizeof lo), memcpy(hi, bhi, sizeof hi);
        } else {
            /* the structure's bounds grown by its largest level and the sampling reach, so that
             * beyond them the field is above every level */
            const ph_bounds *b = &h.bounds[k_fields[f].structure];
            double grow = band + k_fields[f].lipschitz * 0.5 * (VP_LS_DIM - 1) * sqrt(3.0) * res + 1;
            for (int l = 0; l < nl; l++) grow = ph_max(grow, grow + levels[l]);
            for (int a = 0; a < 3; a++) lo[a] = b->lo[a] - grow, hi[a] = b->hi[a] + grow;
            if (b->paired) lo[0] = -hi[0];
        }
        double top = levels[0];
        for (int l = 1; l < nl; l++) top = ph_max(top, levels[l]);
        field_ctx ctx = {&h, f, top};
        int idx;
        /* the body fields follow phantom_head.c's part masks, which move the smooth unions by up
         * to a few tenths of a mm at a part's bounds: their Lipschitz bound covers the jump */
        st = ph_field_add(g, grid, k_fields[f].name, lo, hi, FAR_MM, levels, nl, k_fields[f].lipschitz, field_value, &ctx,
                          &idx);
    }
    if (!st) st = add_rules(g, &v->tissues);
    if (!st) st = vp_geometry_finish(g, &v->tissues);
    if (st) {
        vp_geometry_free(g);
        free(g);
        return st;
    }
    vp_labels_set_geometry(v, g);
    return VP_OK;
}
