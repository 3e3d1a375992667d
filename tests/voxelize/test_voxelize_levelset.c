/* `voxphantom voxelize --mesh` keeps each mesh's signed distance (issue 23), through the command
 * ($VP_BIN) and the .vdb it writes, against oracles of this test:
 * - three nested icospheres (radii 85, 90, 95 mm, level 5) written as STL, voxelized at 2 mm: at
 *   every voxel centre the geometry's tissue equals the label, and the label is the analytic
 *   shell wherever the centre is farther than the chord error h from every sphere;
 * - every field value agrees with the analytic signed distance to its sphere clamped at the band,
 *   within h (the Hausdorff distance between mesh and sphere, icosphere_chord) + |v| 2^-11 (the
 *   file's half precision) + 1e-4 mm (the float nodes of an STL, the stored minimum magnitude);
 * - --like the volume gives the same labels and values, --labels-only and a .nii no level sets;
 * - two meshes of one tissue get fields of their own, and a priority that overrides the volumes
 *   (the outer mesh first) keeps the geometry's tissue equal to the label;
 * - Colin27's four surfaces (skipped without ../shared/data): the fields' signs agree with the
 *   labels at every centre (the geometry's tissue is the label), at 2 mm and on the atlas grid
 *   (--like atlas.hdr --mesh-frame tkr), and solve runs on the 2 mm volume (C3 to Fp2 from the
 *   landmarks it finds on the skin). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_labels_io.h"
#include "vp_mesh_io.h"
#include "vp_test.h"
#include "vp_test_icosphere.h"

#define NS 3
static const double R[NS] = {85, 90, 95};
static const char *const NAMES[NS] = {"brain", "skull", "scalp"};

static int vp_run(const char *args)
{
    const char *bin = getenv("VP_BIN");
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "%s %s", bin ? bin : "voxphantom", args);
    fprintf(stderr, "$ %s\n", cmd);
    return system(cmd);
}

/* Number of centres whose geometry tissue differs from the label. */
static size_t tissue_mismatches(const vp_labels *v)
{
    const vp_geometry *geo = v->geometry;
    size_t bad = 0;
    float val[VP_GEOM_MAX_FIELDS];
    for (int k = 0; k < v->grid.nz; k++)
        for (int j = 0; j < v->grid.ny; j++)
            for (int i = 0; i < v->grid.nx; i++) {
                vp_geometry_values(geo, i, j, k, val);
                bad += vp_geometry_tissue(geo, val) != v->labels[vp_grid_index(&v->grid, i, j, k)];
            }
    return bad;
}

static void spheres(void)
{
    double h = 0;
    const double o[3] = {0, 0, 0};
    char args[2048] = "voxelize";
    for (int s = 0; s < NS; s++) {
        vp_mesh m;
        icosphere(&m, R[s], o, 5);
        char f[64];
        snprintf(f, sizeof f, "shell%d.stl", s);
        VP_CHECK_OK(vp_mesh_write(f, &m, NULL));
        vp_mesh_free(&m);
        VP_CHECK_OK(vp_mesh_read(f, &m)); /* the float nodes the command reads */
        double hs = icosphere_chord(&m, R[s]);
        vp_mesh_free(&m);
        h = fmax(h, hs);
        size_t n = strlen(args);
        snprintf(args + n, sizeof args - n, " --mesh %s:%s", f, NAMES[s]);
    }
    printf("icospheres: chord error h = %.4f mm\n", h);
    VP_CHECK(h < 0.05);
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "%s --res 2 -o ls.vdb", args);
    VP_CHECK(vp_run(cmd) == 0);
    snprintf(cmd, sizeof cmd, "%s --like ls.vdb -o like.vdb", args);
    VP_CHECK(vp_run(cmd) == 0);
    snprintf(cmd, sizeof cmd, "%s --res 2 --labels-only -o lab.vdb", args);
    VP_CHECK(vp_run(cmd) == 0);
    snprintf(cmd, sizeof cmd, "%s --res 2 -o lab.nii.gz", args);
    VP_CHECK(vp_run(cmd) == 0);
    vp_labels v, w, l, x;
    VP_CHECK_OK(vp_labels_read("ls.vdb", NULL, &v));
    VP_CHECK_OK(vp_labels_read("like.vdb", NULL, &w));
    VP_CHECK_OK(vp_labels_read("lab.vdb", NULL, &l));
    VP_CHECK_OK(vp_labels_read("lab.nii.gz", NULL, &x));
    VP_CHECK(l.geometry == NULL && x.geometry == NULL);
    VP_CHECK(v.geometry && w.geometry);
    if (!v.geometry || !w.geometry) return;
    const vp_geometry *geo = v.geometry;
    VP_CHECK(geo->n_field == NS && geo->n_rule == NS);
    VP_CHECK_NEAR(geo->band_mm, 4.0, 0);
    int fi[NS];
    for (int s = 0; s < NS; s++) {
        fi[s] = vp_geometry_find_field(geo, NAMES[s]);
        VP_CHECK(fi[s] >= 0);
        if (fi[s] < 0) return;
        /* innermost first: the rule order voxelize paints in reverse */
        VP_CHECK(geo->rule[s].tissue == s + 1 && geo->rule[s].cond[0].field == fi[s]);
    }
    const size_t bad = tissue_mismatches(&v);
    printf("geometry tissue != label at %zu of %zu centres\n", bad, vp_grid_count(&v.grid));
    VP_CHECK(bad == 0);
    VP_CHECK(vp_grid_count(&w.grid) == vp_grid_count(&v.grid));
    size_t shell_bad = 0, val_bad = 0, like_bad = 0, band_n = 0;
    double worst = 0, worst_slack = INFINITY;
    const double band = geo->band_mm;
    float val[VP_GEOM_MAX_FIELDS], wal[VP_GEOM_MAX_FIELDS];
    for (int k = 0; k < v.grid.nz; k++)
        for (int j = 0; j < v.grid.ny; j++)
            for (int i = 0; i < v.grid.nx; i++) {
                double p[3];
                vp_grid_to_world(&v.grid, i, j, k, p);
                const double r = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
                const size_t c = vp_grid_index(&v.grid, i, j, k);
                int shell = 0, clear = 1;
                while (shell < NS && r >= R[shell]) shell++;
                for (int s = 0; s < NS; s++) clear &= fabs(r - R[s]) > h;
                shell_bad += clear && v.labels[c] != (shell < NS ? shell + 1 : 0);
                like_bad += v.labels[c] != w.labels[c];
                vp_geometry_values(geo, i, j, k, val);
                vp_geometry_values(w.geometry, i, j, k, wal);
                for (int s = 0; s < NS; s++) {
                    const double d = fmin(band, fmax(-band, r - R[s])), e = fabs(val[fi[s]] - d);
                    const double tol = h + fabs(val[fi[s]]) / 2048 + 1e-4;
                    val_bad += !(e <= tol);
                    band_n += fabs(r - R[s]) < band;
                    worst = fmax(worst, e), worst_slack = fmin(worst_slack, tol - e);
                    like_bad += val[fi[s]] != wal[vp_geometry_find_field(w.geometry, NAMES[s])];
                }
            }
    printf("labels vs analytic shells (centres > h from a sphere): %zu wrong; field values vs analytic clamped "
           "distance: %zu beyond the bound (%zu centres within the band, largest error %.4f mm, h %.4f mm); "
           "--like: %zu differences\n",
           shell_bad, val_bad, band_n, worst, h, like_bad);
    VP_CHECK(shell_bad == 0);
    VP_CHECK(val_bad == 0);
    VP_CHECK(band_n > 10000);
    VP_CHECK(like_bad == 0);
    vp_labels_free(&v), vp_labels_free(&w), vp_labels_free(&l), vp_labels_free(&x);
}

/* Colin27's surfaces with conductivities (Datta et al. 2009, as data/tissues_colin27.tsv). */
static const char *const COLIN_TSV = "id\tname\tr\tg\tb\tconductivity\tgabriel\tpriority\n"
                                     "1\tskin\t255\t200\t170\t0.465\tSkinDry\t1\n"
                                     "2\tskull\t230\t220\t190\t0.01\tBoneCortical\t2\n"
                                     "3\tcsf\t85\t170\t255\t1.65\tCerebroSpinalFluid\t3\n"
                                     "4\tbrain\t160\t160\t160\t0.276\tBrainGreyMatter\t4\n";

/* Two disjoint meshes of one tissue in a third: fields "eye" and "eye_2"; with the outer mesh of
 * the highest priority (-T) it takes everything, and the rules must follow the priority rather
 * than the volume. */
static void same_tissue_and_priority(void)
{
    const double c[3][3] = {{-30, 0, 0}, {30, 0, 0}, {0, 0, 0}};
    const double r[3] = {10, 10, 60};
    char f[3][32];
    for (int s = 0; s < 3; s++) {
        vp_mesh m;
        icosphere(&m, r[s], c[s], 3);
        snprintf(f[s], sizeof f[s], "ball%d.stl", s);
        VP_CHECK_OK(vp_mesh_write(f[s], &m, NULL));
        vp_mesh_free(&m);
    }
    FILE *t = fopen("prio.tsv", "w");
    VP_CHECK(t && fputs("id\tname\tr\tg\tb\tconductivity\tgabriel\tpriority\n1\teye\t9\t9\t9\t1.5\t-\t1\n"
                        "2\tskin\t9\t9\t9\t0.4\t-\t5\n", t) >= 0 && fclose(t) == 0);
    for (int prio = 0; prio < 2; prio++) {
        char cmd[1024];
        snprintf(cmd, sizeof cmd, "voxelize %s --mesh %s:eye --mesh %s:eye --mesh %s:skin --res 2 -o balls%d.vdb",
                 prio ? "-T prio.tsv" : "", f[0], f[1], f[2], prio);
        VP_CHECK(vp_run(cmd) == 0);
        snprintf(cmd, sizeof cmd, "balls%d.vdb", prio);
        vp_labels v;
        VP_CHECK_OK(vp_labels_read(cmd, NULL, &v));
        VP_CHECK(v.geometry && v.geometry->n_field == 3);
        if (!v.geometry) return;
        VP_CHECK(vp_geometry_find_field(v.geometry, "eye") >= 0 && vp_geometry_find_field(v.geometry, "eye_2") >= 0);
        size_t eye = 0;
        const vp_tissue *e = vp_tissue_table_find_name(&v.tissues, "eye");
        for (size_t q = 0; e && q < vp_grid_count(&v.grid); q++) eye += v.labels[q] == e->id;
        const size_t bad = tissue_mismatches(&v);
        printf("two eyes in a skin%s: %zu eye voxels, geometry tissue != label at %zu centres\n",
               prio ? " of higher priority" : "", eye, bad);
        VP_CHECK(bad == 0);
        VP_CHECK(prio ? eye == 0 : eye > 2 * 400); /* two balls of 4.2 mL: about 520 voxels of 8 mm^3 each */
        vp_labels_free(&v);
    }
}

static void colin27(void)
{
    static const char *const surf[4][2] = {{"outer_skin", "skin"}, {"outer_skull", "skull"}, {"inner_skull", "csf"},
                                           {"brain", "brain"}};
    const char *data = getenv("VP_DATA");
    char args[4096] = "voxelize -T colin.tsv", f[1024];
    for (int s = 0; s < 4; s++) {
        snprintf(f, sizeof f, "%s/colin27/%s.asc", data ? data : "../shared/data", surf[s][0]);
        FILE *t = fopen(f, "r");
        if (!t) {
            printf("SKIP Colin27: %s is absent (../shared/data)\n", f);
            return;
        }
        fclose(t);
        size_t n = strlen(args);
        snprintf(args + n, sizeof args - n, " --mesh %s:%s", f, surf[s][1]);
    }
    FILE *t = fopen("colin.tsv", "w");
    VP_CHECK(t && fputs(COLIN_TSV, t) >= 0 && fclose(t) == 0);
    size_t n = strlen(args);
    snprintf(args + n, sizeof args - n, " --res 2 -o colin.vdb");
    VP_CHECK(vp_run(args) == 0);
    vp_labels v;
    VP_CHECK_OK(vp_labels_read("colin.vdb", NULL, &v));
    VP_CHECK(v.geometry && v.geometry->n_field == 4);
    if (!v.geometry) return;
    size_t in = 0;
    for (size_t c = 0; c < vp_grid_count(&v.grid); c++) in += v.labels[c] != 0;
    const size_t bad = tissue_mismatches(&v);
    printf("Colin27 at 2 mm: geometry tissue != label at %zu of %zu centres (%zu inside the skin)\n", bad,
           vp_grid_count(&v.grid), in);
    VP_CHECK(bad == 0 && in > 400000);
    vp_labels_free(&v);
    /* on the atlas grid (1 mm, a grid of its own, not fitted to the meshes) in FreeSurfer's frame */
    args[strlen(args) - strlen(" --res 2 -o colin.vdb")] = '\0';
    n = strlen(args);
    snprintf(args + n, sizeof args - n, " --like %s/colin27/atlas.hdr --mesh-frame tkr -o colin_tkr.vdb",
             data ? data : "../shared/data");
    VP_CHECK(vp_run(args) == 0);
    VP_CHECK_OK(vp_labels_read("colin_tkr.vdb", NULL, &v));
    VP_CHECK(v.geometry && v.geometry->n_field == 4);
    if (!v.geometry) return;
    const size_t bad_tkr = tissue_mismatches(&v);
    printf("Colin27 --like atlas.hdr --mesh-frame tkr: geometry tissue != label at %zu of %zu centres\n", bad_tkr,
           vp_grid_count(&v.grid));
    VP_CHECK(bad_tkr == 0);
    vp_labels_free(&v);
    /* the surfaces have no landmarks: solve finds them on the skin, then places C3 and Fp2 */
    VP_CHECK(vp_run("solve colin.vdb --landmarks auto --anode C3 --cathode Fp2 --no-png --fields none -o colin_solve") == 0);
    FILE *r = fopen("colin_solve/results.json", "r");
    VP_CHECK(r != NULL);
    if (r) fclose(r);
}

int main(void)
{
    spheres();
    same_tissue_and_priority();
    colin27();
    VP_TEST_END();
}
