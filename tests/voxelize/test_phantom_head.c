/* Procedural head phantom, built at 2 and 1 mm: the same anatomy at both resolutions (tissue
 * volumes within 3%), adult proportions measured on the labels (brain volume, head
 * circumference, shoulder width), a 2 mm skin shell outermost, a closed CSF shell, a ~6.5 mm
 * skull vault without muscle, landmarks on the skin, regions only and everywhere on grey matter,
 * mirror symmetry. */
#include <string.h>

#include "vp_phantom.h"
#include "vp_test.h"

static uint16_t id_of(const vp_labels *v, const char *name)
{
    const vp_tissue *t = vp_tissue_table_find_name(&v->tissues, name);
    if (!t) fprintf(stderr, "tissue %s missing from the table\n", name);
    return t ? t->id : 0xffff;
}

static uint16_t label_at(const vp_labels *v, const double xyz[3])
{
    int ijk[3];
    if (!vp_grid_nearest(&v->grid, xyz, ijk)) return 0;
    return v->labels[vp_grid_index(&v->grid, ijk[0], ijk[1], ijk[2])];
}

static double volume_ml(const vp_labels *v, uint16_t id)
{
    size_t n = vp_grid_count(&v->grid), c = 0;
    for (size_t i = 0; i < n; i++) c += v->labels[i] == id;
    return (double)c * vp_grid_voxel_mm3(&v->grid) / 1000.0;
}

/* Length (mm) of the run of `id` met just before leaving the body along a ray from c. */
static double outer_run_mm(const vp_labels *v, const double c[3], const double dir[3], uint16_t id)
{
    const double step = 0.05;
    double run = 0, p[3];
    for (double t = 0; t < 400; t += step) {
        for (int a = 0; a < 3; a++) p[a] = c[a] + t * dir[a];
        uint16_t l = label_at(v, p);
        if (l == 0) return run;
        run = l == id ? run + step : 0;
    }
    return -1;
}

/* Length of the first run of `id` along a ray from c. */
static double first_run_mm(const vp_labels *v, const double c[3], const double dir[3], uint16_t id)
{
    const double step = 0.05;
    double run = 0, p[3];
    for (double t = 0; t < 400; t += step) {
        for (int a = 0; a < 3; a++) p[a] = c[a] + t * dir[a];
        uint16_t l = label_at(v, p);
        if (l == id) run += step;
        else if (run > 0 || l == 0) return run;
    }
    return run;
}

static void check_same_anatomy(const vp_labels *v1, const vp_labels *v2)
{
    for (int i = 0; i < v1->tissues.n; i++) {
        const vp_tissue *t = &v1->tissues.rows[i];
        if (strcmp(t->name, "saline") == 0) continue; /* electrode sponges, not anatomy */
        double a = volume_ml(v1, t->id), b = volume_ml(v2, t->id);
        printf("%-14s 1 mm %9.1f mL   2 mm %9.1f mL\n", t->name, a, b);
        VP_CHECK(a > 0 && b > 0);
        if (a > 10) VP_CHECK_REL(b, a, 0.03);
    }
}

static void check_volumes(const vp_labels *v)
{
    static const struct {
        const char *name;
        double lo, hi; /* mL: adult values, lungs and vessels only down to the upper chest */
    } range[] = {{"grey_matter", 150, 800}, {"white_matter", 400, 1100}, {"cerebellum", 90, 180},
                 {"ventricles", 10, 40},     {"csf", 100, 350},          {"skull", 400, 900},
                 {"eye", 10, 20},            {"tongue", 40, 110},        {"sinus", 10, 60},
                 {"lung", 1000, 4000},       {"trachea", 10, 80},        {"aorta", 50, 200},
                 {"vena_cava", 15, 80},      {"jaw", 20, 120},           {"spine", 80, 400},
                 {"scapula", 80, 400},       {"humerus", 80, 400},       {"skin", 400, 1500},
                 {"fat", 1000, 5000}};
    /* muscle, "what is left inside", is bracketed from the phantom's definition (body field,
     * skin and fat depths) in test_phantom_muscle.py rather than by a range of adult values */
    for (size_t i = 0; i < sizeof range / sizeof range[0]; i++) {
        double ml = volume_ml(v, id_of(v, range[i].name));
        if (ml < range[i].lo || ml > range[i].hi)
            fprintf(stderr, "%s: %.1f mL outside %g..%g\n", range[i].name, ml, range[i].lo, range[i].hi);
        VP_CHECK(ml >= range[i].lo && ml <= range[i].hi);
    }
    double brain = volume_ml(v, id_of(v, "grey_matter")) + volume_ml(v, id_of(v, "white_matter")) +
                   volume_ml(v, id_of(v, "cerebellum")) + volume_ml(v, id_of(v, "ventricles"));
    printf("brain %.1f mL\n", brain);
    VP_CHECK(brain >= 1100 && brain <= 1600);
}

/* Perimeter of the body outline in the axial plane z, traced by rays from (cx, cy). */
static double circumference_mm(const vp_labels *v, double cx, double cy, double z)
{
    double per = 0, prev[2] = {0, 0}, first[2] = {0, 0};
    const int n = 180; /* 3 mm chords: finer rays would measure the voxel staircase */
    for (int a = 0; a <= n; a++) {
        double th = 2 * M_PI * a / n, d[3] = {cos(th), sin(th), 0}, c[3] = {cx, cy, z}, p[3];
        double r = 0;
        for (r = 0; r < 300; r += 0.05) {
            for (int k = 0; k < 3; k++) p[k] = c[k] + r * d[k];
            if (!label_at(v, p)) break;
        }
        double q[2] = {cx + r * d[0], cy + r * d[1]};
        if (a == 0) memcpy(first, q, sizeof q);
        else per += hypot(q[0] - prev[0], q[1] - prev[1]);
        memcpy(prev, q, sizeof q);
    }
    return per;
}

/* strict: also check that grey matter wraps the white matter (at 1 mm; at 2 mm a 2 mm shell can
 * fall between voxel centres). */
static void check_layers(const vp_labels *v, int strict)
{
    const vp_grid *g = &v->grid;
    uint16_t skin = id_of(v, "skin"), muscle = id_of(v, "muscle"), skull = id_of(v, "skull");
    uint16_t white = id_of(v, "white_matter"), csf = id_of(v, "csf");
    uint16_t brain[4] = {id_of(v, "grey_matter"), id_of(v, "white_matter"), id_of(v, "cerebellum"),
                         id_of(v, "ventricles")};
    size_t bad_outer = 0, brain_on_skull = 0, border = 0, vault_muscle = 0, white_on_csf = 0;
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++)
            for (int i = 0; i < g->nx; i++) {
                uint16_t l = v->labels[vp_grid_index(g, i, j, k)];
                if (!l) continue;
                if (i == 0 || j == 0 || k == 0 || i == g->nx - 1 || j == g->ny - 1 || k == g->nz - 1) {
                    border++;
                    continue;
                }
                double p[3];
                vp_grid_to_world(g, i, j, k, p);
                if (l == muscle && p[2] > 60) vault_muscle++;
                const int nb[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
                int is_brain = l == brain[0] || l == brain[1] || l == brain[2] || l == brain[3];
                for (int n = 0; n < 6; n++) {
                    uint16_t m = v->labels[vp_grid_index(g, i + nb[n][0], j + nb[n][1], k + nb[n][2])];
                    if (m == 0 && l != skin) bad_outer++;
                    if (is_brain && m == skull) brain_on_skull++;
                    if (l == white && m == csf && p[2] > 30) white_on_csf++; /* below: brainstem */
                }
            }
    printf("non-skin voxels touching air %zu, brain touching skull %zu, muscle above z=60 %zu, white matter "
           "touching CSF %zu\n",
           bad_outer, brain_on_skull, vault_muscle, white_on_csf);
    if (strict) VP_CHECK(white_on_csf == 0);
    VP_CHECK(border == 0);
    VP_CHECK(bad_outer == 0);
    VP_CHECK(brain_on_skull == 0);
    VP_CHECK(vault_muscle * vp_grid_voxel_mm3(g) < 1000);
}

static void check_thickness(const vp_labels *v)
{
    const double c[3] = {0, -5, 28};
    double skin_sum = 0, skull_sum = 0;
    int n_skin = 0, n_skull = 0, bad = 0;
    for (int el = 10; el <= 80; el += 10)
        for (int az = 0; az < 360; az += 15) {
            double e = el * M_PI / 180, a = az * M_PI / 180;
            double d[3] = {cos(e) * cos(a), cos(e) * sin(a), sin(e)};
            double s = outer_run_mm(v, c, d, id_of(v, "skin"));
            bad += s < 1.0 || s > 4.0;
            skin_sum += s, n_skin++;
            if (el >= 50) {
                skull_sum += first_run_mm(v, c, d, id_of(v, "skull"));
                n_skull++;
            }
        }
    printf("skin %.2f mm over %d rays (%d outside 1-4 mm), vault skull %.2f mm\n", skin_sum / n_skin, n_skin, bad,
           skull_sum / n_skull);
    VP_CHECK(skin_sum / n_skin >= 1.7 && skin_sum / n_skin <= 2.5);
    VP_CHECK(bad <= n_skin / 20);
    VP_CHECK(skull_sum / n_skull >= 5.5 && skull_sum / n_skull <= 8.0);
}

static void check_landmarks(const vp_labels *v)
{
    static const struct {
        const char *name;
        double out[3];
    } lm[7] = {{"nasion", {0, 1, 0}},   {"inion", {0, -1, 0}},          {"preauricular_left", {-1, 0, 0}},
               {"preauricular_right", {1, 0, 0}}, {"vertex", {0, 0, 1}}, {"shoulder_left", {0, 0, 1}},
               {"shoulder_right", {0, 0, 1}}};
    uint16_t skin = id_of(v, "skin");
    for (int i = 0; i < 7; i++) {
        const vp_landmark *l = vp_labels_find_landmark(v, lm[i].name);
        VP_CHECK(l != NULL);
        if (!l) continue;
        double in[3], outp[3];
        for (int a = 0; a < 3; a++) in[a] = l->xyz_mm[a] - lm[i].out[a], outp[a] = l->xyz_mm[a] + lm[i].out[a];
        if (label_at(v, in) != skin || label_at(v, outp) != 0) fprintf(stderr, "landmark %s not on the skin\n", lm[i].name);
        VP_CHECK(label_at(v, in) == skin);
        VP_CHECK(label_at(v, outp) == 0);
    }
    const vp_landmark *na = vp_labels_find_landmark(v, "nasion"), *in = vp_labels_find_landmark(v, "inion");
    const vp_landmark *pl = vp_labels_find_landmark(v, "preauricular_left");
    const vp_landmark *pr = vp_labels_find_landmark(v, "preauricular_right");
    const vp_landmark *vx = vp_labels_find_landmark(v, "vertex");
    const vp_landmark *sl = vp_labels_find_landmark(v, "shoulder_left");
    const vp_landmark *sr = vp_labels_find_landmark(v, "shoulder_right");
    if (!(na && in && pl && pr && vx && sl && sr)) return;
    /* The origin is midway between the preauricular points; the nasion-inion arc is 30-40 cm. */
    VP_CHECK_NEAR(pl->xyz_mm[0] + pr->xyz_mm[0], 0, 1e-6);
    VP_CHECK_NEAR(pl->xyz_mm[1], 0, 1e-6);
    VP_CHECK_NEAR(pl->xyz_mm[2], 0, 1e-6);
    VP_CHECK(na->xyz_mm[1] > 80 && in->xyz_mm[1] < -90);
    VP_CHECK(vx->xyz_mm[2] > 90 && vx->xyz_mm[2] < 115);
    double width = hypot(sr->xyz_mm[0] - sl->xyz_mm[0], sr->xyz_mm[1] - sl->xyz_mm[1]);
    printf("shoulder width %.1f mm, vertex z %.1f mm\n", width, vx->xyz_mm[2]);
    VP_CHECK(width >= 340 && width <= 420);
}

static void check_regions(const vp_labels *v)
{
    const vp_grid *g = &v->grid;
    uint16_t grey = id_of(v, "grey_matter");
    static const char *const names[6] = {"frontal", "parietal", "occipital", "temporal", "motor", "somatosensory"};
    VP_CHECK(v->regions != NULL && v->regions_table.n == 6);
    if (!v->regions) return;
    for (int r = 0; r < 6 && r < v->regions_table.n; r++) VP_CHECK(strcmp(v->regions_table.rows[r].name, names[r]) == 0);
    double count[7] = {0}, ysum[7] = {0}, zsum[7] = {0};
    size_t off_grey = 0, grey_unassigned = 0;
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++)
            for (int i = 0; i < g->nx; i++) {
                size_t at = vp_grid_index(g, i, j, k);
                uint16_t r = v->regions[at];
                if (r && v->labels[at] != grey) off_grey++;
                if (!r && v->labels[at] == grey) grey_unassigned++;
                if (r >= 1 && r <= 6) {
                    double p[3];
                    vp_grid_to_world(g, i, j, k, p);
                    count[r]++, ysum[r] += p[1], zsum[r] += p[2];
                }
            }
    VP_CHECK(off_grey == 0);
    VP_CHECK(grey_unassigned == 0);
    double ml = vp_grid_voxel_mm3(g) / 1000;
    for (int r = 1; r <= 6; r++) {
        printf("region %-14s %7.1f mL, mean y %6.1f z %6.1f\n", names[r - 1], count[r] * ml, ysum[r] / count[r],
               zsum[r] / count[r]);
        VP_CHECK(count[r] * ml > 5);
    }
    double y[7], z[7];
    for (int r = 1; r <= 6; r++) y[r] = ysum[r] / count[r], z[r] = zsum[r] / count[r];
    /* Front to back: frontal, motor, somatosensory, parietal, occipital; temporal lowest. */
    VP_CHECK(y[VP_REGION_FRONTAL] > y[VP_REGION_MOTOR] && y[VP_REGION_MOTOR] > y[VP_REGION_SOMATOSENSORY] &&
             y[VP_REGION_SOMATOSENSORY] > y[VP_REGION_PARIETAL] && y[VP_REGION_PARIETAL] > y[VP_REGION_OCCIPITAL]);
    for (int r = 1; r <= 6; r++)
        if (r != VP_REGION_TEMPORAL) VP_CHECK(z[VP_REGION_TEMPORAL] < z[r]);
}

/* Left and right are mirror images above the great vessels (which are asymmetric). */
static void check_symmetry(const vp_labels *v)
{
    const vp_grid *g = &v->grid;
    VP_CHECK_NEAR(g->origin_mm[0], -(g->nx - 1) * g->spacing_mm[0] / 2, 1e-9);
    size_t diff = 0;
    for (int k = 0; k < g->nz; k++) {
        double p[3];
        vp_grid_to_world(g, 0, 0, k, p);
        if (p[2] < -195) continue;
        for (int j = 0; j < g->ny; j++)
            for (int i = 0; i < g->nx / 2; i++) {
                size_t a = vp_grid_index(g, i, j, k), b = vp_grid_index(g, g->nx - 1 - i, j, k);
                diff += v->labels[a] != v->labels[b] || v->regions[a] != v->regions[b];
            }
    }
    VP_CHECK(diff == 0);
}

int main(void)
{
    vp_labels v1, v2;
    VP_CHECK_OK(vp_phantom_head(2.0, &v2));
    VP_CHECK_OK(vp_phantom_head(1.0, &v1));
    if (!v1.labels || !v2.labels) VP_TEST_END();
    check_same_anatomy(&v1, &v2);
    check_volumes(&v1);
    double circ = circumference_mm(&v1, 0, -5, 30);
    printf("head circumference at z = 30 mm: %.1f mm\n", circ);
    VP_CHECK(circ >= 520 && circ <= 580);
    check_layers(&v1, 1);
    check_layers(&v2, 0);
    check_thickness(&v1);
    check_landmarks(&v1);
    check_regions(&v1);
    check_regions(&v2);
    check_symmetry(&v1);
    check_symmetry(&v2);
    vp_labels_free(&v1);
    vp_labels_free(&v2);

    vp_labels bad;
    VP_CHECK(vp_phantom_head(0, &bad) == VP_ERR_ARG && bad.labels == NULL);
    VP_CHECK(vp_phantom_head(-2, &bad) == VP_ERR_ARG && bad.labels == NULL);
    VP_CHECK(vp_phantom_head(0.01, &bad) == VP_ERR_MEM && bad.labels == NULL);
    VP_TEST_END();
}
