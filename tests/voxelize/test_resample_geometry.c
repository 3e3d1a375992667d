/* vp_labels_resample_onto through the sub-voxel geometry, against the head phantom made natively
 * on the same grid (its labels and level sets come from the analytic fields, not from an
 * interpolation): 1 mm resampled onto the 2 mm phantom's grid (each 2 mm centre the centre of a
 * 1 mm cell) and 2 mm onto the 1 mm grid. Label agreement over the body, the shells' topology,
 * regions on their tissue only, the level-set values near their levels; --labels-only's majority
 * vote agrees less (the figures of docs/phantoms.md, "Resampling"). argv[1], when given: a folder
 * where the 1 mm -> 2 mm volume is written (r2.vdb, on the native 2 mm grid) for a solve. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "vp_labels_io.h"
#include "vp_phantom.h"
#include "vp_resample.h"
#include "vp_test.h"
#include "vp_topology.h"

/* Fraction of the voxels labelled in either volume whose labels agree. */
static double agreement(const vp_labels *a, const vp_labels *b)
{
    size_t n = vp_grid_count(&a->grid), body = 0, same = 0;
    for (size_t i = 0; i < n; i++) {
        if (!a->labels[i] && !b->labels[i]) continue;
        body++;
        same += a->labels[i] == b->labels[i];
    }
    return body ? (double)same / (double)body : 0;
}

/* Field errors |resampled - native| over the voxels whose native value lies within the resampled
 * band of a level and is sampled (an allocated native block) and whose resampled value is held
 * (an allocated resampled block): *n of them, *over above `bound`; returns the largest. Where the
 * resampled block is a constant (its values beyond the band: the native one may lie nearer by
 * the interpolation's error) only its side is held: *cst such voxels, *flip where the native
 * value lies across a level from it. */
static double field_error(const vp_geometry *r, const vp_geometry *nat, int f, double bound, size_t *n, size_t *over,
                          size_t *cst, size_t *flip)
{
    const vp_geom_field *F = &nat->field[f];
    double worst = 0;
    *n = *over = *cst = *flip = 0;
    for (int k = 0; k < nat->n[2]; k++)
        for (int j = 0; j < nat->n[1]; j++)
            for (int i = 0; i < nat->n[0]; i++) {
                float c;
                if (!vp_levelset_block(&F->ls, i >> 3, j >> 3, k >> 3, &c)) continue;
                float v = vp_levelset_get(&F->ls, i, j, k);
                int near = 0;
                for (int l = 0; l < F->nlevel; l++) near |= fabs(v - F->level[l]) <= r->band_mm;
                if (!near) continue;
                float rc = 0.0f;
                if (!vp_levelset_block(&r->field[f].ls, i >> 3, j >> 3, k >> 3, &rc)) {
                    (*cst)++;
                    for (int l = 0; l < F->nlevel; l++) *flip += (rc > F->level[l]) != (v > F->level[l]);
                    continue;
                }
                double e = fabs(vp_levelset_get(&r->field[f].ls, i, j, k) - v);
                (*n)++;
                *over += e > bound;
                if (e > worst) worst = e;
            }
    return worst;
}

/* Whether block (bi,bj,bk) of field F could be one constant: its 512 values further than band from
 * every level, all on one side of it, and the voxels around it (one deep) on that side too (the
 * solver reads those beside a crossing: core/vp_geometry_resample.c gives such blocks back). */
static int could_be_constant(const vp_geom_field *F, int bi, int bj, int bk, double band)
{
    for (int l = 0; l < F->nlevel; l++) {
        const double L = F->level[l];
        const int up = vp_levelset_get(&F->ls, bi * 8, bj * 8, bk * 8) > L;
        for (int k = -1; k <= 8; k++)
            for (int j = -1; j <= 8; j++)
                for (int i = -1; i <= 8; i++) {
                    const double v = vp_levelset_get(&F->ls, bi * 8 + i, bj * 8 + j, bk * 8 + k);
                    const int ring = i < 0 || j < 0 || k < 0 || i > 7 || j > 7 || k > 7;
                    const double margin = ring ? 0 : band;
                    if (!(up ? v > L + margin : v < L - margin)) return 0;
                }
    }
    return 1;
}

/* The resampled fields' layout: no allocated block that could be a constant; returns the
 * allocated blocks of all fields. */
static size_t check_layout(const vp_geometry *r, const char *what)
{
    size_t alloc = 0, loose = 0;
    for (int f = 0; f < r->n_field; f++) {
        const vp_geom_field *F = &r->field[f];
        for (int bk = F->ls.blo[2]; bk < F->ls.blo[2] + F->ls.bn[2]; bk++)
            for (int bj = F->ls.blo[1]; bj < F->ls.blo[1] + F->ls.bn[1]; bj++)
                for (int bi = F->ls.blo[0]; bi < F->ls.blo[0] + F->ls.bn[0]; bi++) {
                    float c;
                    if (!vp_levelset_block(&F->ls, bi, bj, bk, &c)) continue;
                    alloc++;
                    loose += could_be_constant(F, bi, bj, bk, r->band_mm);
                }
        VP_CHECK(F->ls.n_alloc <= F->ls.cap); /* the pool holds only what the table points to */
    }
    size_t pooled = 0;
    for (int f = 0; f < r->n_field; f++) pooled += r->field[f].ls.n_alloc;
    printf("%s: %zu allocated blocks, %zu of them could be constants\n", what, alloc, loose);
    VP_CHECK(loose == 0);
    VP_CHECK(pooled == alloc);
    return alloc;
}

/* The shells' components, cavities and genus as the native volume's (the closure keeps each a
 * closed layer); returns how many tissues have all three as the native volume's. */
static int check_topology(const vp_labels *r, const vp_labels *nat, const char *what, int shells_genus)
{
    vp_tissue_topology *a = NULL, *b = NULL;
    int na = 0, nb = 0, same = 0;
    VP_CHECK_OK(vp_labels_topology(r, &a, &na));
    VP_CHECK_OK(vp_labels_topology(nat, &b, &nb));
    VP_CHECK(na == nb);
    for (int t = 0; t < na && t < nb; t++) {
        const char *name = vp_tissue_table_find_id(&nat->tissues, b[t].id)->name;
        printf("%s %-14s components %ld/%ld cavities %ld/%ld genus %ld/%ld\n", what, name, a[t].components,
               b[t].components, a[t].cavities, b[t].cavities, a[t].tunnels, b[t].tunnels);
        VP_CHECK(a[t].id == b[t].id);
        same += a[t].components == b[t].components && a[t].cavities == b[t].cavities && a[t].tunnels == b[t].tunnels;
        for (int q = 0; q < nat->geometry->n_shell; q++)
            if (nat->geometry->shell[q].tissue == b[t].id) {
                VP_CHECK(a[t].components == b[t].components && a[t].cavities == b[t].cavities);
                if (shells_genus) VP_CHECK(a[t].tunnels == b[t].tunnels);
            }
    }
    free(a), free(b);
    return same;
}

/* Regions only on voxels of the tissue that carries them in the native volume. */
static void check_regions(const vp_labels *r, const vp_labels *nat)
{
    uint16_t carrier = 0;
    size_t n = vp_grid_count(&nat->grid), wrong = 0, agree = 0, total = 0;
    for (size_t i = 0; i < n && !carrier; i++)
        if (nat->regions[i]) carrier = nat->labels[i];
    for (size_t i = 0; i < n; i++) {
        wrong += r->regions[i] && r->labels[i] != carrier;
        wrong += !r->regions[i] && r->labels[i] == carrier;
        if (r->labels[i] == carrier && nat->labels[i] == carrier) total++, agree += r->regions[i] == nat->regions[i];
    }
    printf("regions: %zu voxels off their tissue; %.4f agree with the native regions on common voxels\n", wrong,
           (double)agree / (double)total);
    VP_CHECK(wrong == 0);
    VP_CHECK(agree >= 0.98 * total);
}

/* in resampled onto nat's grid, both ways, against nat. Field errors: a field of slope at most 1
 * (a signed distance) is off by at most sum_c w_c |x_c - x| (lipschitz_mm: the weights' mean
 * distance of the old voxels read from the new centre); the phantom's fields are steeper only at
 * their creases and inside first-order ellipsoid distances (slopes up to 2.5 declared near their
 * levels, voxelize/phantom_head_geometry.c): at most 0.1% of the voxels above the bound, none
 * above 2.5 times it. */
static size_t compare(const vp_labels *in, const vp_labels *nat, const char *what, double min_agree,
                    double min_agree_vote, int min_same_topology, int shells_genus, double lipschitz_mm, const char *dir)
{
    vp_labels r, vote;
    VP_CHECK_OK(vp_labels_resample_onto(in, &nat->grid, 1, &r));
    VP_CHECK_OK(vp_labels_resample_onto(in, &nat->grid, 0, &vote));
    if (!r.labels || !vote.labels || !r.geometry) return 0;
    VP_CHECK(vote.geometry == NULL);
    double ag = agreement(&r, nat), av = agreement(&vote, nat);
    printf("%s: labels agree on %.5f of the body voxels (majority vote / nearest: %.5f), band %.3f mm (input %.3f)\n",
           what, ag, av, r.geometry->band_mm, in->geometry->band_mm);
    VP_CHECK(ag >= min_agree);
    VP_CHECK(av < ag && av >= min_agree_vote);
    VP_CHECK(r.geometry->band_mm > 0 && r.geometry->band_mm <= in->geometry->band_mm);
    int same = check_topology(&r, nat, what, shells_genus);
    printf("%s: %d tissues of %d with the native components, cavities and genus\n", what, same, nat->tissues.n);
    VP_CHECK(same >= min_same_topology);
    check_regions(&r, nat);
    VP_CHECK(r.n_landmarks == nat->n_landmarks);
    VP_CHECK(r.geometry->n_shell == nat->geometry->n_shell && r.geometry->n_field == nat->geometry->n_field);
    const size_t alloc = check_layout(r.geometry, what);
    double worst = 0;
    size_t all = 0, all_over = 0;
    for (int f = 0; f < nat->geometry->n_field; f++) {
        size_t n = 0, over = 0, cst = 0, flip = 0;
        double e = field_error(r.geometry, nat->geometry, f, lipschitz_mm, &n, &over, &cst, &flip);
        printf("%s: field %-12s %8zu voxels near a level, %6zu above %.3f mm, largest error %.4f mm; %zu in constant "
               "blocks, %zu across a level\n",
               what, nat->geometry->field[f].name, n, over, lipschitz_mm, e, cst, flip);
        VP_CHECK(flip == 0);
        if (e > worst) worst = e;
        all += n, all_over += over;
    }
    VP_CHECK(worst <= 2.5 * lipschitz_mm);
    VP_CHECK(all_over <= all / 1000);
    if (dir) {
        char p[1024];
        snprintf(p, sizeof p, "%s/r2.vdb", dir);
        VP_CHECK_OK(vp_labels_write(p, &r));
    }
    vp_labels_free(&r);
    vp_labels_free(&vote);
    return alloc;
}

/* Allocated blocks of all fields of g. */
static size_t allocated(const vp_geometry *g)
{
    size_t n = 0;
    for (int f = 0; f < g->n_field; f++) n += g->field[f].ls.n_alloc;
    return n;
}

int main(int argc, char **argv)
{
    vp_labels h1, h2;
    VP_CHECK_OK(vp_phantom_head(1.0, &h1));
    VP_CHECK_OK(vp_phantom_head(2.0, &h2));
    if (!h1.labels || !h2.labels) VP_TEST_END();
    /* 1 mm -> 2 mm: each 2 mm centre is the centre of a 1 mm cell, its 8 voxels sqrt(3)/2 mm away;
     * 2 mm -> 1 mm: the 1 mm centres lie a quarter of a 2 mm cell from its corners, the old voxels
     * 0.5 mm (weight 3/4) and 1.5 mm (1/4) away per axis: a mean distance of 1.412 mm */
    compare(&h1, &h2, "1 mm -> 2 mm", 0.999, 0.97, 16, 1, 0.5 * sqrt(3.0), argc > 1 ? argv[1] : NULL);
    const size_t refined = compare(&h2, &h1, "2 mm -> 1 mm", 0.997, 0.95, 12, 0, 1.412, NULL);
    /* every allocated 2 mm block is read by the 2^3 new blocks inside its 16 mm cube, which the
     * interpolation alone allocates (8 per old block at least, no two old blocks sharing them);
     * the band keeps about the surfaces', 4 times the 2 mm count, and no more than the native
     * 1 mm band */
    printf("2 mm -> 1 mm: %zu allocated blocks; the 2 mm phantom %zu (times 8: %zu), the 1 mm %zu\n", refined,
           allocated(h2.geometry), 8 * allocated(h2.geometry), allocated(h1.geometry));
    VP_CHECK(refined < 8 * allocated(h2.geometry));
    VP_CHECK(refined <= allocated(h1.geometry));

    vp_labels bare = h2, bad;
    bare.geometry = NULL;
    VP_CHECK(vp_labels_resample_geometry(&bare, (double[3]){4, 4, 4}, &bad) == VP_ERR_ARG && !bad.labels);
    VP_CHECK(vp_labels_resample_geometry(&h2, (double[3]){4, 4, 0}, &bad) == VP_ERR_ARG && !bad.labels);
    vp_labels_free(&h1);
    vp_labels_free(&h2);
    VP_TEST_END();
}
