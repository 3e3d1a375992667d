/* The concentric-spheres phantom: shell i holds the voxels whose centres lie at a distance in
 * [r_{i-1}, r_i) from the origin. The classic analytic check of head-model solvers (Rush and
 * Driscoll 1969 three-shell model; four shells with CSF). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "phantom_fields.h"
#include "phantom_grid.h"
#include "vp_phantom.h"

static const uint8_t k_palette[8][3] = {{230, 150, 150}, {120, 180, 230}, {235, 230, 210}, {238, 198, 170},
                                        {150, 200, 120}, {200, 160, 220}, {240, 200, 90},  {150, 150, 150}};

static vp_status sphere_table(const double *radii, const double *sigma, const char *const *names, int n,
                              vp_tissue_table *t)
{
    static const char *const three[3] = {"brain", "skull", "scalp"};
    static const char *const four[4] = {"brain", "csf", "skull", "scalp"};
    for (int i = 0; i < n; i++) {
        if (!(radii[i] > 0) || !isfinite(radii[i]) || (i > 0 && !(radii[i] > radii[i - 1])))
            return vp_error_set(VP_ERR_ARG, "sphere phantom: radii must be positive and increasing (innermost first), "
                                            "got %g after %g mm", radii[i], i ? radii[i - 1] : 0.0);
        if (!(sigma[i] >= 0) || !isfinite(sigma[i]))
            return vp_error_set(VP_ERR_ARG, "sphere phantom: conductivity %g S/m of shell %d is not a number >= 0",
                                sigma[i], i + 1);
        vp_tissue row;
        memset(&row, 0, sizeof row);
        row.id = (uint16_t)(i + 1);
        const char *name = names ? names[i] : n == 3 ? three[i] : n == 4 ? four[i] : NULL;
        if (name && (!name[0] || strlen(name) >= VP_NAME_MAX))
            return vp_error_set(VP_ERR_ARG, "sphere phantom: shell name '%s' is empty or too long", name);
        if (name) snprintf(row.name, sizeof row.name, "%s", name);
        else snprintf(row.name, sizeof row.name, "shell%d", i + 1);
        memcpy(row.rgb, k_palette[i % 8], 3);
        row.sigma = sigma[i];
        row.priority = n - i; /* inner shells win overlaps */
        vp_status s = vp_tissue_table_add(t, &row);
        if (s) return vp_error_set(s, "sphere phantom: %s", vp_error_message());
    }
    return VP_OK;
}

static double sphere_field(const double p[3], const void *ctx)
{
    return sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) - *(const double *)ctx;
}

/* The exact geometry: one field |p| - r_i per shell, shell i where field i < 0, innermost first. */
static vp_status sphere_geometry(const double *radii_mm, int n, vp_labels *v)
{
    const vp_grid *g = &v->grid;
    vp_geometry *geo = malloc(sizeof *geo);
    if (!geo) return vp_error_set(VP_ERR_MEM, "sphere phantom: out of memory for the geometry");
    int dims[3] = {g->nx, g->ny, g->nz};
    vp_status s = vp_geometry_init(geo, dims, 2.0 * g->spacing_mm[0]);
    const float level = 0;
    for (int i = 0; i < n && !s; i++) {
        double r = radii_mm[i] + 4 * g->spacing_mm[0], lo[3] = {-r, -r, -r}, hi[3] = {r, r, r};
        int f;
        s = ph_field_add(geo, g, v->tissues.rows[i].name, lo, hi, (float)(r - radii_mm[i]), &level, 1, 1.0, sphere_field,
                         &radii_mm[i], &f);
        vp_geom_cond c = {(uint8_t)f, 0, 0.0f};
        if (!s) s = vp_geometry_add_rule(geo, (uint16_t)(i + 1), 1, &c);
    }
    if (!s) s = vp_geometry_finish(geo, &v->tissues);
    if (s) {
        vp_geometry_free(geo);
        free(geo);
        return s;
    }
    vp_labels_set_geometry(v, geo);
    return VP_OK;
}

vp_status vp_phantom_sphere(const double *radii_mm, const double *sigma, const char *const *names, int n,
                            double res_mm, vp_labels *out)
{
    vp_labels_init(out);
    if (n < 1 || n > VP_PHANTOM_MAX_SHELLS)
        return vp_error_set(VP_ERR_ARG, "sphere phantom: %d shells, expected 1..%d", n, VP_PHANTOM_MAX_SHELLS);
    vp_tissue_table table;
    vp_tissue_table_init(&table);
    vp_status s = sphere_table(radii_mm, sigma, names, n, &table);
    if (s) {
        vp_tissue_table_free(&table);
        return s;
    }
    double R = radii_mm[n - 1], lo[3] = {-R - res_mm, -R - res_mm, -R - res_mm}, hi[3] = {R + res_mm, R + res_mm, R + res_mm};
    if ((s = ph_grid_alloc("sphere", lo, hi, res_mm, 0, out))) {
        vp_tissue_table_free(&table);
        return s;
    }
    out->tissues = table;
    const vp_grid *g = &out->grid;
    double r2[VP_PHANTOM_MAX_SHELLS];
    for (int i = 0; i < n; i++) r2[i] = radii_mm[i] * radii_mm[i];
#pragma omp parallel for schedule(static)
    for (int k = 0; k < g->nz; k++) {
        for (int j = 0; j < g->ny; j++) {
            for (int i = 0; i < g->nx; i++) {
                double p[3];
                vp_grid_to_world(g, i, j, k, p);
                double d2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
                int shell = 0;
                while (shell < n && d2 >= r2[shell]) shell++;
                out->labels[vp_grid_index(g, i, j, k)] = shell < n ? (uint16_t)(shell + 1) : 0;
            }
        }
    }
    const struct { const char *name; double xyz[3]; } marks[5] = {
        {"nasion", {0, R, 0}}, {"inion", {0, -R, 0}}, {"preauricular_left", {-R, 0, 0}},
        {"preauricular_right", {R, 0, 0}}, {"vertex", {0, 0, R}}};
    for (int m = 0; m < 5 && !s; m++) s = vp_labels_set_landmark(out, marks[m].name, marks[m].xyz);
    char prov[256];
    snprintf(prov, sizeof prov, "voxphantom phantom sphere: %d concentric shells, outer radius %g mm, %g mm voxels", n,
             R, res_mm);
    if (!s) s = vp_labels_set_provenance(out, prov);
    if (!s) s = sphere_geometry(radii_mm, n, out);
    if (s) vp_labels_free(out);
    return s;
}
