/* Acceptance: synthetic cryosections of the head phantom at 1 mm (a slab of the head: skull base
 * to vertex), with noise and slice jitter, segmented by the colour classifier trained on 3
 * annotated slices: Dice >= 0.95 for skin+fat, muscle, bone and brain (grey+white), >= 0.85 for
 * every tissue of at least 1 mL. Built with SEG_KEYFRAMES: every 5th slice segmented and the rest
 * filled by shape-based interpolation keeps Dice >= 0.93 for brain, skull and the whole body
 * (on a stack without jitter: the pipeline does not register slices, and random shifts of the
 * slices between keyframes cannot be interpolated). */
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

int main(void)
{
    const double res = 1.0;
    vp_labels head;
    VP_CHECK_OK(vp_phantom_head(res, &head));
    VP_CHECK_OK(vp_labels_write("head.vdb", &head));
    /* The top 151 slices (z from -38.5 mm to the vertex): every tissue of at least 1 mL in it shows
     * in some triple of slices with at least 100 pixels, so 3 annotated slices can teach them all. */
#ifdef SEG_KEYFRAMES
    const int keyframes = 5, nslab = 150;
    const double jitter = 0;
#else
    const int keyframes = 1, nslab = 150;
    const double jitter = 1;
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
    int pick[3];
    seg_pick_slices(&truth, pick);
    fprintf(stderr, "training slices: %d %d %d\n", pick[0], pick[1], pick[2]);
    char train[2048] = "";
    for (int i = 0; i < 3; i++) {
        char t[256];
        snprintf(t, sizeof t, " --train sim/slice_%04d.png=sim/truth_%04d.png", pick[i], pick[i]);
        strcat(train, t);
    }
    snprintf(args, sizeof args,
             "segment --images 'sim/slice_*.png' %s --tissues sim/tissues.tsv --like sim/truth.vdb --vhp-background "
             "--min-area 3 --keyframes %d -o seg.vdb -q",
             train, keyframes);
    VP_CHECK(seg_run(args) == 0);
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
