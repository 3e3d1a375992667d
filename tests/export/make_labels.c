/* Test input for the export tests: a small anisotropic label volume (ellipsoidal skin, fat and
 * muscle shells, a blood box and a grey-matter ball, off-centre origin) written with
 * vp_labels_write, plus the ground truth the Python tests compare against, independent of any
 * writer: PATH.truth.u16 (uint16 ids, x fastest) and PATH.truth.tsv (geometry and tissues).
 * usage: export_make_labels OUT.vdb [normal|unmapped|many] */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "vp_labels.h"
#include "vp_labels_io.h"

static const struct {
    const char *name, *gabriel;
    uint8_t rgb[3];
} k_tissues[] = {
    {"skin", "SkinDry", {238, 198, 170}}, {"fat", "Fat", {250, 225, 120}},
    {"muscle", "Muscle", {190, 60, 60}},  {"blood", "Blood", {200, 0, 0}},
    {"grey matter", "BrainGreyMatter", {128, 128, 128}},
};
#define N_TISSUES 5

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s OUT.vdb [normal|unmapped|many]\n", argv[0]);
        return 2;
    }
    const char *mode = argc > 2 ? argv[2] : "normal";
    vp_grid g = {.nx = 22, .ny = 18, .nz = 13, .spacing_mm = {2.0, 2.5, 3.0}, .origin_mm = {-21.0, -20.0, 7.5}};
    vp_labels v;
    vp_labels_init(&v);
    if (vp_labels_alloc(&v, &g, 0)) goto fail;
    for (int t = 0; t < N_TISSUES; t++) {
        vp_tissue row = {.id = (uint16_t)(t + 1), .sigma = 0.1, .priority = t};
        snprintf(row.name, sizeof row.name, "%s", k_tissues[t].name);
        int drop = strcmp(mode, "unmapped") == 0 && t == 3; /* blood loses its mapping */
        snprintf(row.gabriel, sizeof row.gabriel, "%s", drop ? "" : k_tissues[t].gabriel);
        memcpy(row.rgb, k_tissues[t].rgb, 3);
        if (vp_tissue_table_add(&v.tissues, &row)) goto fail;
    }
    /* 300 rows for a uint8 format to refuse; one of the extra ids is used in the volume. */
    for (int t = N_TISSUES; strcmp(mode, "many") == 0 && t < 300; t++) {
        vp_tissue row = {.id = (uint16_t)(t + 1), .sigma = 0.1, .rgb = {1, 2, 3}};
        snprintf(row.name, sizeof row.name, "extra%d", t + 1);
        snprintf(row.gabriel, sizeof row.gabriel, "Muscle");
        if (vp_tissue_table_add(&v.tissues, &row)) goto fail;
    }
    double c[3] = {0.0, 0.0, 25.0};
    for (int k = 0; k < g.nz; k++)
        for (int j = 0; j < g.ny; j++)
            for (int i = 0; i < g.nx; i++) {
                double p[3];
                vp_grid_to_world(&g, i, j, k, p);
                double r = sqrt(pow((p[0] - c[0]) / 19.0, 2) + pow((p[1] - c[1]) / 19.0, 2) +
                                pow((p[2] - c[2]) / 16.0, 2));
                uint16_t id = r < 0.45 ? 3 : r < 0.7 ? 2 : r < 0.9 ? 1 : 0;
                if (r < 0.7 && p[0] > 4 && p[0] < 12 && p[1] > -6 && p[1] < 6) id = 4;
                if (sqrt(pow(p[0] + 6, 2) + pow(p[1] - 2, 2) + pow(p[2] - 25, 2)) < 5.0) id = 5;
                if (strcmp(mode, "many") == 0 && i == g.nx / 2 && j == g.ny / 2 && k == g.nz / 2) id = 300;
                v.labels[vp_grid_index(&g, i, j, k)] = id;
            }
    if (vp_labels_write(argv[1], &v)) goto fail;
    char path[4096];
    snprintf(path, sizeof path, "%s.truth.u16", argv[1]);
    FILE *fp = fopen(path, "wb");
    if (!fp || fwrite(v.labels, 2, vp_grid_count(&g), fp) != vp_grid_count(&g) || fclose(fp)) goto fail;
    snprintf(path, sizeof path, "%s.truth.tsv", argv[1]);
    fp = fopen(path, "w");
    if (!fp) goto fail;
    fprintf(fp, "dims\t%d\t%d\t%d\nspacing_mm\t%g\t%g\t%g\norigin_mm\t%g\t%g\t%g\n", g.nx, g.ny, g.nz, g.spacing_mm[0],
            g.spacing_mm[1], g.spacing_mm[2], g.origin_mm[0], g.origin_mm[1], g.origin_mm[2]);
    for (int t = 0; t < v.tissues.n; t++)
        fprintf(fp, "tissue\t%d\t%s\t%s\t%d\t%d\t%d\n", v.tissues.rows[t].id, v.tissues.rows[t].name,
                v.tissues.rows[t].gabriel[0] ? v.tissues.rows[t].gabriel : "-", v.tissues.rows[t].rgb[0],
                v.tissues.rows[t].rgb[1], v.tissues.rows[t].rgb[2]);
    fclose(fp);
    vp_labels_free(&v);
    return 0;
fail:
    fprintf(stderr, "export_make_labels: %s\n", vp_error_message());
    return 1;
}
