/* Acceptance: synthetic cryosections of the whole head-neck-shoulders phantom at 1 mm (466
 * slices), with noise and slice jitter, segmented by the colour classifier trained on the
 * fewest annotated slices that show every tissue of at least 1 mL (5; on the head slab, built
 * with SEG_SLAB=150, the 3 of the issue): Dice >= 0.95 for skin+fat, muscle, bone and brain
 * (grey+white), >= 0.85 for every tissue of at least 1 mL; scored against what each photograph
 * shows (the jittered truth images). Built with SEG_KEYFRAMES: every 5th slice segmented, the
 * slices between filled by shape-based interpolation, with --register, keeps Dice >= 0.93 for
 * brain, skull and the whole body, scored against the anatomy (the unjittered label volume;
 * SEG_NO_REGISTER builds it without registration, for checking by hand that it then fails);
 * the registration must also recover cryosim's jitter (shifts.csv) exactly on more than half
 * of the slices and at least halve the misalignment (L1 sums). */
#include "seg_test_util.h"
#include "vp_test.h"

static void score(const char *seg, const vp_labels *truth, vp_seg_score **s, int *n)
{
    vp_labels a;
    VP_CHECK_OK(vp_labels_read(seg, NULL, &a));
    const char *groups[] = {"skin_fat=skin+fat", "bone=skull+jaw+spine+scapula+humerus", "brain=grey_matter+white_matter",
                            "body=skin+fat+muscle+skull+jaw+spine+scapula+humerus+csf+grey_matter+white_matter+"
                            "cerebellum+ventricles+eye+tongue+sinus+lung+trachea+aorta+vena_cava"};
    *n = 0;
    if (a.labels) VP_CHECK_OK(vp_seg_evaluate(&a, truth, groups, 4, s, n));
    for (int i = 0; i < *n; i++)
        fprintf(stderr, "  %-14s dice %.4f  volume %9.2f mL (truth %9.2f)\n", (*s)[i].name, (*s)[i].dice,
                (*s)[i].vol_seg_ml, (*s)[i].vol_ref_ml);
    vp_labels_free(&a);
}

/* The shifts --register applied (seg.json) undo cryosim's jitter (sim/shifts.csv): aligned(x) =
 * frame(x + d) with the frame showing the anatomy moved by d. */
static void check_shifts(int nz)
{
    int *jx = calloc((size_t)nz, sizeof *jx), *jy = calloc((size_t)nz, sizeof *jy);
    FILE *f = fopen("sim/shifts.csv", "r");
    VP_CHECK(f != NULL);
    if (!f || !jx || !jy) return;
    char line[256];
    int k, dx, dy, nread = 0;
    VP_CHECK(fgets(line, sizeof line, f) != NULL);
    while (fgets(line, sizeof line, f))
        if (sscanf(line, "%d,%d,%d", &k, &dx, &dy) == 3 && k >= 0 && k < nz) jx[k] = dx, jy[k] = dy, nread++;
    fclose(f);
    VP_CHECK(nread == nz);
    f = fopen("seg.json", "r");
    VP_CHECK(f != NULL);
    static char js[1 << 20];
    size_t len = f ? fread(js, 1, sizeof js - 1, f) : 0;
    if (f) fclose(f);
    js[len] = 0;
    int n = 0, good = 0, moved = 0;
    long before = 0, after = 0;
    for (const char *p = strstr(js, "{\"z\""); p; p = strstr(p + 1, "{\"z\"")) {
        if (sscanf(p, "{\"z\": %d, \"dx\": %d, \"dy\": %d}", &k, &dx, &dy) != 3 || k < 0 || k >= nz) continue;
        n++;
        good += dx == jx[k] && dy == jy[k];
        moved += jx[k] || jy[k];
        before += abs(jx[k]) + abs(jy[k]), after += abs(jx[k] - dx) + abs(jy[k] - dy);
    }
    fprintf(stderr, "registration: %d of %d segmented slices got the true shift (%d were jittered); misalignment "
            "%ld px before, %ld px after (L1 sums)\n", good, n, moved, before, after);
    VP_CHECK(n > 0 && moved > n / 2);
    /* better than leaving the slices alone, which gets exactly the unjittered ones right */
    VP_CHECK(good >= 2 * (n - moved) && good > n / 2);
    VP_CHECK(after * 2 <= before); /* and at least halves the misalignment */
    free(jx), free(jy);
}

int main(void)
{
    const double res = 1.0;
    vp_labels head;
    VP_CHECK_OK(vp_phantom_head(res, &head));
    VP_CHECK_OK(vp_labels_write("head.vdb", &head));
    /* SEG_SLAB: the top 151 slices (z from -38.5 mm to the vertex), where every tissue of at least
     * 1 mL shows in some triple of slices with at least 100 pixels. */
#ifdef SEG_KEYFRAMES
    const int keyframes = 5;
#else
    const int keyframes = 1;
#endif
#ifdef SEG_SLAB
    const int nslab = SEG_SLAB;
#else
    const int nslab = 1 << 20; /* the whole phantom */
#endif
    const double jitter = 1;
#if defined(SEG_KEYFRAMES) && !defined(SEG_NO_REGISTER)
    const char *reg = "--register";
#else
    const char *reg = "";
#endif
    int k1 = head.grid.nz - 1, k0 = k1 - nslab;
    if (k0 < 0) k0 = 0;
    vp_labels_free(&head);
    char args[8192];
    snprintf(args, sizeof args, "cryosim head.vdb -o sim --noise 6 --jitter %g --seed 7 --slices %d:%d -q", jitter, k0,
             k1);
    VP_CHECK(system("rm -rf sim") == 0);
    VP_CHECK(seg_run(args) == 0);
    vp_labels truth;
    VP_CHECK_OK(vp_labels_read("sim/truth.vdb", NULL, &truth));
    if (!truth.labels) VP_TEST_END();
    if (!*reg) {
        /* unregistered: scored against what each photograph shows (the jittered truth images) */
        size_t ns = (size_t)truth.grid.nx * truth.grid.ny;
        for (int k = 0; k < truth.grid.nz; k++) {
            char p[256];
            vp_image im;
            snprintf(p, sizeof p, "sim/truth_%04d.png", k);
            VP_CHECK_OK(vp_image_read(p, &im));
            VP_CHECK(im.w == truth.grid.nx && im.h == truth.grid.ny && im.channels == 1 && im.bits == 16);
            if (im.data && im.bits == 16 && (size_t)im.w * im.h == ns) memcpy(truth.labels + ns * k, im.data, ns * 2);
            vp_image_free(&im);
        }
    }
    /* 3 slices show every tissue of at least 1 mL on the head slab; on the whole phantom (head,
     * neck and shoulders) no 3 axial slices do (the best 3 miss the eye and the ventricles), so
     * the annotator adds the fewest slices that do (seg_pick_slices_cover: 5). */
    int pick[16];
    int npick = seg_pick_slices_cover(&truth, pick, 16);
    fprintf(stderr, "training slices (%d):", npick);
    for (int i = 0; i < npick; i++) fprintf(stderr, " %d", pick[i]);
    fprintf(stderr, "\n");
#ifdef SEG_SLAB
    VP_CHECK(npick == 3); /* the 3 annotated slices suffice on the head */
#endif
    char train[2048] = "";
    for (int i = 0; i < npick; i++) {
        char t[256];
        snprintf(t, sizeof t, " --train sim/slice_%04d.png=sim/truth_%04d.png", pick[i], pick[i]);
        strcat(train, t);
    }
    snprintf(args, sizeof args,
             "segment --images 'sim/slice_*.png' %s --tissues sim/tissues.tsv --like sim/truth.vdb --vhp-background "
             "--min-area 3 --keyframes %d %s --json -o seg.vdb -q > seg.json",
             train, keyframes, reg);
    VP_CHECK(seg_run(args) == 0);
    if (*reg) check_shifts(truth.grid.nz);
    vp_seg_score *s = NULL;
    int n = 0;
    score("seg.vdb", &truth, &s, &n);
#ifndef SEG_KEYFRAMES
    const char *big4[] = {"skin_fat", "muscle", "bone", "brain"};
    for (int i = 0; i < 4; i++) {
        const vp_seg_score *x = seg_find(s, n, big4[i]);
        VP_CHECK(x != NULL);
        if (x && x->dice < 0.95) fprintf(stderr, "FAIL %s dice %.4f < 0.95\n", x->name, x->dice);
        VP_CHECK(x && x->dice >= 0.95);
    }
    for (int i = 0; i < n; i++)
        if (s[i].id && s[i].vol_ref_ml >= 1.0) {
            if (s[i].dice < 0.85) fprintf(stderr, "FAIL %s dice %.4f < 0.85\n", s[i].name, s[i].dice);
            VP_CHECK(s[i].dice >= 0.85);
        }
#else
    const char *key3[] = {"brain", "skull", "body"};
    for (int i = 0; i < 3; i++) {
        const vp_seg_score *x = seg_find(s, n, key3[i]);
        VP_CHECK(x != NULL);
        if (x && x->dice < 0.93) fprintf(stderr, "FAIL keyframes %s dice %.4f < 0.93\n", x->name, x->dice);
        VP_CHECK(x && x->dice >= 0.93);
    }
#endif
    free(s);
    vp_labels_free(&truth);
    VP_TEST_END();
}
