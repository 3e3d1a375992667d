/* Stack input and bad input through `voxphantom segment`: VHP names ordered by number then
 * letter and stored with z towards the head, the VHP-F origin, .raw frames, slice step; and
 * clean one-line failures with no output for a corrupt image, mixed sizes, a gap in the
 * numbering (or, with --fill-gaps, an interpolated slice), a grey image where colour is needed,
 * a missing file in a list, a wrong-size .raw and an unknown tissue id in a label image. */
#include <dirent.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "seg_test_util.h"
#include "vp_image_io.h"
#include "vp_labels_io.h"
#include "vp_test.h"

#define W 64
#define H 48

/* A frame: gel, a body disc of radius r (tissue 3 "muscle" colour) with a fat ring. */
static void frame(const char *path, double r, int w)
{
    uint8_t *rgb = malloc((size_t)w * H * 3);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < w; x++) {
            double d = sqrt((x - 32.0) * (x - 32.0) + (y - 24.0) * (y - 24.0));
            uint8_t *p = &rgb[3 * (y * w + x)];
            if (d < r - 3) p[0] = 150, p[1] = 45, p[2] = 40;
            else if (d < r) p[0] = 238, p[1] = 218, p[2] = 140;
            else p[0] = 40, p[1] = 130, p[2] = 192;
        }
    vp_image_write_rgb8(path, w, H, rgb);
    free(rgb);
}

static void truth(const char *path, double r)
{
    uint16_t *l = malloc((size_t)W * H * 2);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            double d = sqrt((x - 32.0) * (x - 32.0) + (y - 24.0) * (y - 24.0));
            l[y * W + x] = d < r - 3 ? 3 : d < r ? 2 : 0;
        }
    vp_image_write_grey16(path, W, H, l);
    free(l);
}

static int no_tmp_left(void)
{
    DIR *d = opendir(".");
    struct dirent *e;
    int ok = 1;
    while ((e = readdir(d)))
        if (strncmp(e->d_name, ".vp-tmp-", 8) == 0) ok = 0;
    closedir(d);
    return ok;
}

/* The command must fail with one stderr line containing `say`, leaving no out.vdb. */
static void fails(const char *args, const char *say)
{
    char cmd[8192];
    unlink("out.vdb");
    snprintf(cmd, sizeof cmd, "%s -o out.vdb 2> err.txt", args);
    int rc = seg_run(cmd);
    VP_CHECK(rc != 0);
    FILE *fp = fopen("err.txt", "r");
    char line[4096] = "", extra[4096];
    if (fp) {
        if (!fgets(line, sizeof line, fp)) line[0] = '\0';
        VP_CHECK(fgets(extra, sizeof extra, fp) == NULL); /* one line */
        fclose(fp);
    }
    fprintf(stderr, "  -> %s", line);
    VP_CHECK(strstr(line, say) != NULL);
    VP_CHECK(access("out.vdb", F_OK) != 0);
    VP_CHECK(no_tmp_left());
}

int main(void)
{
    const char *src = getenv("VP_SRC");
    char tsv[4096], args[8192];
    snprintf(tsv, sizeof tsv, "%s/data/tissues_table51.tsv", src ? src : ".");
    VP_CHECK(system("rm -rf s1 s2 s3 s4 s5 s6 && mkdir s1 s2 s3 s4 s5 s6") == 0);
    /* s1: avf1001a, avf1001b, avf1001c, avf1002a: radii grow with the sequence. */
    const char *names[] = {"avf1001a", "avf1001b", "avf1001c", "avf1002a"};
    char p[512];
    FILE *fp;
    for (int i = 0; i < 4; i++) {
        snprintf(p, sizeof p, "s1/%s.png", names[i]);
        frame(p, 10 + 3 * i, W);
    }
    frame("train.png", 16, W);
    truth("train_labels.png", 16);
    const char *common = "--train train.png=train_labels.png --vhp-background --body-min-area 10 -q";
    snprintf(args, sizeof args, "segment --images s1 %s --tissues %s -o s1.nii.gz", common, tsv);
    VP_CHECK(seg_run(args) == 0);
    vp_labels v;
    VP_CHECK_OK(vp_labels_read("s1.nii.gz", tsv, &v));
    if (v.labels) {
        VP_CHECK(v.grid.nx == W && v.grid.ny == H && v.grid.nz == 4);
        VP_CHECK_NEAR(v.grid.spacing_mm[2], 0.33, 1e-9);
        VP_CHECK_NEAR(v.grid.origin_mm[0], -31.5 * 0.33, 1e-9);
        /* k = 0 is the most inferior slice, avf1002a (3 * 1002); z origin at avf1152a. */
        VP_CHECK_NEAR(v.grid.origin_mm[2], (3.0 * 1152 - 3.0 * 1002) * 0.33, 1e-9);
        long body[4] = {0, 0, 0, 0};
        for (int k = 0; k < 4; k++)
            for (int i = 0; i < W * H; i++) body[k] += v.labels[(size_t)k * W * H + i] != 0;
        fprintf(stderr, "body pixels by z: %ld %ld %ld %ld\n", body[0], body[1], body[2], body[3]);
        VP_CHECK(body[0] > body[1] && body[1] > body[2] && body[2] > body[3]);
        VP_CHECK_REL(body[0], M_PI * 19 * 19, 0.1);
    }
    vp_labels_free(&v);
    /* segment-eval: a volume against itself scores 1 for every tissue and the group. */
    VP_CHECK(seg_run("segment-eval s1.nii.gz s1.nii.gz --group body=fat+muscle --json > eval.json") == 0);
    fp = fopen("eval.json", "r");
    char ev[8192] = "";
    size_t nr = fp ? fread(ev, 1, sizeof ev - 1, fp) : 0;
    ev[nr] = '\0';
    if (fp) fclose(fp);
    VP_CHECK(strstr(ev, "\"body\"") && strstr(ev, "\"fat\"") && strstr(ev, "\"muscle\""));
    int ones = 0;
    for (const char *q = ev; (q = strstr(q, "\"dice\":")); q++) ones += strtod(q + 7, NULL) == 1.0;
    VP_CHECK(ones == 3);
    /* Slice step 2: avf1001a and avf1001c, spacing 0.66 mm. */
    snprintf(args, sizeof args, "segment --images s1 --step 2 %s --tissues %s -o s1step.nii.gz", common, tsv);
    VP_CHECK(seg_run(args) == 0);
    VP_CHECK_OK(vp_labels_read("s1step.nii.gz", tsv, &v));
    VP_CHECK(v.grid.nz == 2);
    VP_CHECK_NEAR(v.grid.spacing_mm[2], 0.66, 1e-9);
    vp_labels_free(&v);

    /* Corrupt image. */
    frame("s2/avf1001a.png", 10, W);
    fp = fopen("s2/avf1001b.png", "wb");
    fputs("\x89PNG not really", fp);
    fclose(fp);
    snprintf(args, sizeof args, "segment --images s2 %s --tissues %s", common, tsv);
    fails(args, "avf1001b.png");
    /* Mixed sizes. */
    frame("s3/avf1001a.png", 10, W);
    frame("s3/avf1001b.png", 10, W + 2);
    snprintf(args, sizeof args, "segment --images s3 %s --tissues %s", common, tsv);
    fails(args, "avf1001b.png: 66 x 48 pixels");
    /* A gap: avf1001a, avf1001b, (avf1001c missing), avf1002a. */
    frame("s4/avf1001a.png", 10, W);
    frame("s4/avf1001b.png", 12, W);
    frame("s4/avf1002a.png", 16, W);
    snprintf(args, sizeof args, "segment --images s4 %s --tissues %s", common, tsv);
    fails(args, "gap");
    snprintf(args, sizeof args, "segment --images s4 --fill-gaps %s --tissues %s -o s4.nii.gz", common, tsv);
    VP_CHECK(seg_run(args) == 0);
    VP_CHECK_OK(vp_labels_read("s4.nii.gz", tsv, &v));
    if (v.labels) {
        VP_CHECK(v.grid.nz == 4);
        /* k = 1 is avf1001c, filled between avf1002a (r 16) and avf1001b (r 12). */
        long b[3] = {0, 0, 0};
        for (int k = 0; k < 3; k++)
            for (int i = 0; i < W * H; i++) b[k] += v.labels[(size_t)k * W * H + i] != 0;
        fprintf(stderr, "filled gap: body pixels %ld between %ld and %ld\n", b[1], b[0], b[2]);
        VP_CHECK(b[0] > b[1] + 30 && b[1] > b[2] + 30);
    }
    vp_labels_free(&v);
    /* Grey image where colour is needed. */
    frame("s5/avf1001a.png", 10, W);
    uint8_t grey[W * H];
    memset(grey, 100, sizeof grey);
    vp_image g = {W, H, 1, 8, grey};
    vp_image_write("s5/avf1001b.png", &g);
    snprintf(args, sizeof args, "segment --images s5 %s --tissues %s", common, tsv);
    fails(args, "grey");
    /* A list file naming a missing image. */
    fp = fopen("list.txt", "w");
    fputs("s1/avf1001a.png\ns1/avf1009a.png\n", fp);
    fclose(fp);
    snprintf(args, sizeof args, "segment --images list.txt %s --tissues %s", common, tsv);
    fails(args, "avf1009a.png");
    /* A .raw frame of the wrong size. */
    fp = fopen("s6/avf1001a.raw", "wb");
    fputs("short", fp);
    fclose(fp);
    snprintf(args, sizeof args, "segment --images s6 %s --tissues %s", common, tsv);
    fails(args, "7471104");
    /* A label image with an id not in the tissue table. */
    uint16_t bad[W * H];
    for (int i = 0; i < W * H; i++) bad[i] = i < 100 ? 999 : 3;
    vp_image_write_grey16("bad_labels.png", W, H, bad);
    snprintf(args, sizeof args, "segment --images s1 --train train.png=bad_labels.png --tissues %s -q", tsv);
    fails(args, "999");
    VP_TEST_END();
}
