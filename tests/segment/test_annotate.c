/* `voxphantom annotate` driven headless by --script on cryosim-rendered frames: a square, a
 * polygon with a hole, an undone node, clicks after zoom and pan (stored image coordinates
 * exact), the next image, saving; the written file is read back by the polygon reader and
 * painted by `voxphantom segment --polygons`, and the painted pixel areas must equal the
 * analytic polygon areas (bounds derived below); snapshots of what the window shows must match
 * the click transform pixel for pixel. Then a second session resumes from the file (undo across
 * rings, Backspace, short rings dropped), a rerun resumes instead of overwriting; the view
 * transform, key codes and the polygon writer on their own; and bad input: unknown tissue, empty
 * images folder, unwritable output, bad script, bad input polygons, no display. */
#include <dirent.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "seg_test_util.h"
#include "vp_annotate.h"
#include "vp_image_io.h"
#include "vp_labels_io.h"
#include "vp_polygons.h"
#include "vp_polygons_write.h"
#include "vp_test.h"

static char g_tsv[1024];

static void write_text(const char *path, const char *text)
{
    FILE *fp = fopen(path, "w");
    if (fp) fputs(text, fp), fclose(fp);
}

static int no_tmp_left(void)
{
    DIR *d = opendir(".");
    struct dirent *e;
    int ok = 1;
    while (d && (e = readdir(d)))
        if (strncmp(e->d_name, ".vp-tmp-", 8) == 0) ok = 0;
    if (d) closedir(d);
    return ok;
}

/* The command must exit 1 with one stderr line containing `say`, leaving no `out`. */
static void fails(const char *args, const char *out, const char *say)
{
    char cmd[8192];
    unlink(out);
    snprintf(cmd, sizeof cmd, "%s 2> err.txt", args);
    VP_CHECK(seg_run(cmd) == 1);
    FILE *fp = fopen("err.txt", "r");
    char line[4096] = "", extra[4096];
    if (fp) {
        if (!fgets(line, sizeof line, fp)) line[0] = '\0';
        VP_CHECK(fgets(extra, sizeof extra, fp) == NULL); /* one line */
        fclose(fp);
    }
    fprintf(stderr, "  -> %s", line);
    VP_CHECK(strstr(line, say) != NULL);
    VP_CHECK(access(out, F_OK) != 0);
    VP_CHECK(no_tmp_left());
}

/* Pixels of each tissue id (< 16) over the whole label volume. */
static void count_labels(const char *path, long *n)
{
    memset(n, 0, 16 * sizeof *n);
    vp_labels v;
    VP_CHECK_OK(vp_labels_read(path, g_tsv, &v));
    if (!v.labels) return;
    for (size_t i = 0; i < vp_grid_count(&v.grid); i++)
        if (v.labels[i] < 16) n[v.labels[i]]++;
    vp_labels_free(&v);
}

static const vp_polygon *find_poly(const vp_polyset *ps, const char *slice, int id)
{
    for (int k = 0; k < ps->n; k++)
        if (strcmp(ps->items[k].slice, slice) == 0 && ps->items[k].id == id) return &ps->items[k];
    return NULL;
}

/* Ring r of p equals the n points xy exactly. */
static int ring_is(const vp_polygon *p, int r, const double *xy, int n)
{
    if (!p || r >= p->n_rings || p->counts[r] != n) return 0;
    int off = 0;
    for (int i = 0; i < r; i++) off += p->counts[i];
    for (int i = 0; i < 2 * n; i++)
        if (p->xy[2 * off + i] != xy[i]) return 0;
    return 1;
}

/* Session 1. Image 0 at zoom 1 (screen = image pixels): a fat square, a stray node undone,
 * a muscle diamond with a square hole. Image 1: zoom 2 about screen (19, 9), pan right one step,
 * a skull rectangle, pan back, a skin triangle left open (Enter closes it and, on the last
 * image, saves and quits). Zoom about (19, 9): pan = 0 + 19.5/1 - 19.5/2 = 9.75 (x),
 * 9.5 - 4.75 = 4.75 (y); Right adds 64/2 = 32: pan x 41.75. A click at screen s lands on image
 * pixel floor(pan + (s + 0.5)/2): (21, 41) -> (52, 25), (61, 81) -> (72, 45); after Left (pan x
 * 9.75): (1, 91) -> (10, 50), (71, 111) -> (45, 60), (21, 171) -> (20, 90). */
static const char k_script1[] =
    "# image 0\n"
    "key 2\nclick 10 10\nclick 50 10 left\nclick 50 40\nclick 10 40\nkey c\nsnapshot shot0.png\n"
    "click 70 70\nclick 0 0 right   # the stray node is undone\n"
    "key 3\nclick 70 10\nclick 90 30\nclick 70 50\nclick 50 30\nkey c\n"
    "key h\nclick 65 25\nclick 75 25\nclick 75 35\nclick 65 35\nkey c\n"
    "key Enter\n"
    "# image 1\n"
    "resize 200 200\nmove 19 9\nkey Plus\nkey Right\nkey t\nsnapshot shot1.png\n"
    "click 21 41\nclick 61 41\nclick 61 81\nclick 21 81\nkey c\n"
    "key Left\nkey 1\nclick 1 91\nclick 71 111\nclick 21 171\n"
    "key Enter\n";

/* Session 2, resuming from session 1's file: Backspace on the first image stays there; five
 * right clicks remove the hole's 4 nodes and then the diamond's last node (50, 30), leaving the
 * open ring (70,10) (90,30) (70,50); c closes it; a 2-node ring is left open and q drops it. */
static const char k_script2[] =
    "key Backspace\nclick 1 1 right\nclick 1 1 right\nclick 1 1 right\nclick 1 1 right\nclick 1 1 right\n"
    "key c\nclick 5 60\nclick 5 70\nkey q\n";

static void check_session1(void)
{
    vp_polyset ps;
    vp_tissue_table t;
    vp_tissue_table_init(&t);
    VP_CHECK_OK(vp_tissue_table_read_tsv(g_tsv, &t));
    VP_CHECK_OK(vp_polyset_read("out.json", &t, &ps));
    VP_CHECK(ps.n == 4);
    const double sq[] = {10, 10, 50, 10, 50, 40, 10, 40}, dia[] = {70, 10, 90, 30, 70, 50, 50, 30},
                 hole[] = {65, 25, 75, 25, 75, 35, 65, 35}, rect[] = {52, 25, 72, 25, 72, 45, 52, 45},
                 tri[] = {10, 50, 45, 60, 20, 90};
    VP_CHECK(ring_is(find_poly(&ps, "slice_0000", 2), 0, sq, 4));
    const vp_polygon *m = find_poly(&ps, "slice_0000", 3);
    VP_CHECK(m && m->n_rings == 2 && ring_is(m, 0, dia, 4) && ring_is(m, 1, hole, 4));
    VP_CHECK(ring_is(find_poly(&ps, "slice_0001", 4), 0, rect, 4)); /* clicked at zoom 2 */
    VP_CHECK(ring_is(find_poly(&ps, "slice_0001", 1), 0, tri, 3));  /* closed by Enter */
    vp_polyset_free(&ps);
    vp_tissue_table_free(&t);
    FILE *fp = fopen("out.json", "r");
    char text[8192] = "";
    size_t nr = fp ? fread(text, 1, sizeof text - 1, fp) : 0;
    text[nr] = '\0';
    if (fp) fclose(fp);
    VP_CHECK(strstr(text, "\"units\":\t\"px\"") && strstr(text, "[98, 98]"));
}

/* What the window shows (snapshots, rendered by the bridge): shot0 at zoom 1 after the fat square
 * was closed: pixels away from it are the frame's, inside it the frame blended 1:3 with the fat
 * colour, on its edge the fat colour. shot1 at zoom 2, pan (41.75, 4.75), nothing traced yet:
 * every view pixel is the frame pixel floor(pan + (s + 0.5) / 2), the same rule as the clicks,
 * or the grey surround outside the image; below the view, the status line. */
static void check_snapshots(void)
{
    static const uint8_t fat[3] = {250, 225, 120};
    vp_image f0, f1, s0, s1;
    VP_CHECK_OK(vp_image_read("frames/slice_0000.png", &f0));
    VP_CHECK_OK(vp_image_read("frames/slice_0001.png", &f1));
    VP_CHECK_OK(vp_image_read("shot0.png", &s0));
    VP_CHECK_OK(vp_image_read("shot1.png", &s1));
    if (!f0.data || !f1.data || !s0.data || !s1.data) return;
    const int W = VP_ANNOT_MIN_W; /* the window's least width; the views are narrower */
    VP_CHECK(s0.w == W && s0.h == 98 + VP_ANNOT_STATUS_H && s0.channels == 3 && s0.bits == 8);
    VP_CHECK(s1.w == W && s1.h == 200 + VP_ANNOT_STATUS_H);
    if (s0.w != W || s1.w != W) return;
    const uint8_t *a = f0.data, *b = s0.data;
    int bad_out = 0, bad_in = 0, bad_edge = 0;
    for (int c = 0; c < 3; c++) {
        bad_out += b[3 * (5 * W + 5) + c] != a[3 * (5 * 98 + 5) + c];
        bad_out += b[3 * (60 * W + 30) + c] != a[3 * (60 * 98 + 30) + c];
        bad_in += abs(b[3 * (25 * W + 30) + c] - (int)lround(0.25 * fat[c] + 0.75 * a[3 * (25 * 98 + 30) + c])) > 1;
        bad_edge += abs(b[3 * (10 * W + 30) + c] - fat[c]) > 2;
        bad_out += b[3 * (50 * W + 300) + c] != 40; /* right of the view */
    }
    VP_CHECK(bad_out == 0 && bad_in == 0 && bad_edge == 0);
    const uint8_t *f = f1.data, *v = s1.data;
    long mismatch = 0, text = 0;
    for (int sy = 0; sy < 200; sy++)
        for (int sx = 0; sx < W; sx++) { /* the view is 200 wide; grey beyond it */
            int ux = (int)floor(41.75 + (sx + 0.5) / 2), uy = (int)floor(4.75 + (sy + 0.5) / 2);
            for (int c = 0; c < 3; c++) {
                int in = sx < 200 && ux >= 0 && ux < 98 && uy >= 0 && uy < 98;
                mismatch += v[3 * (sy * W + sx) + c] != (in ? f[3 * (uy * 98 + ux) + c] : 40);
            }
        }
    for (int i = 200 * W; i < W * (200 + VP_ANNOT_STATUS_H); i++) text += v[3 * i] > 150;
    fprintf(stderr, "snapshot at zoom 2: %ld mismatching samples; %ld status text pixels\n", mismatch, text);
    VP_CHECK(mismatch == 0);
    VP_CHECK(text > 100);
    vp_image_free(&f0), vp_image_free(&f1), vp_image_free(&s0), vp_image_free(&s1);
}

/* The view transform: screen <-> image are inverse, and a zoom keeps the image point under the
 * cursor in place. Key codes of both HighGUI backends. */
static void check_view_and_keys(void)
{
    vp_annot_view v = {2.0, {41.75, 4.75}, 200, 200};
    double ux, uy, sx, sy;
    vp_annot_screen_to_image(&v, 21, 41, &ux, &uy);
    VP_CHECK(ux == 52.0 && uy == 25.0); /* screen pixel 21 shows image edges 52.25..52.75 -> 52 */
    vp_annot_image_to_screen(&v, ux, uy, &sx, &sy);
    VP_CHECK(sx == 21 && sy == 41);
    vp_tissue_table t;
    vp_tissue_table_init(&t);
    VP_CHECK_OK(vp_tissue_table_read_tsv(g_tsv, &t));
    char names[2][128] = {"a", "b"};
    vp_annot_state s;
    VP_CHECK_OK(vp_annot_init(&s, names, 2, 98, 98, &t, "fat", NULL, 1.0, 1600, 1000, NULL));
    VP_CHECK(s.view.w == 98 && s.view.h == 98 && vp_annot_current_id(&s) == 2);
    vp_annot_event ev = {VP_ANNOT_MOVE, 33, 70, 0, 0};
    VP_CHECK_OK(vp_annot_handle(&s, &ev));
    double before[2], after[2];
    vp_annot_screen_to_image(&s.view, 33, 70, &before[0], &before[1]);
    for (int i = 0; i < 3; i++) {
        ev = (vp_annot_event){VP_ANNOT_KEY, 0, 0, 0, i == 2 ? '-' : '+'};
        VP_CHECK_OK(vp_annot_handle(&s, &ev));
        vp_annot_screen_to_image(&s.view, 33, 70, &after[0], &after[1]);
        VP_CHECK_NEAR(after[0], before[0], 1e-12);
        VP_CHECK_NEAR(after[1], before[1], 1e-12);
    }
    VP_CHECK(s.view.zoom == 2.0);
    ev = (vp_annot_event){VP_ANNOT_KEY, 0, 0, 0, 'c'}; /* nothing open: a message, no change */
    VP_CHECK_OK(vp_annot_handle(&s, &ev));
    VP_CHECK(s.polys.n == 0 && strstr(s.message, "no open ring"));
    int clicks[2][2] = {{10, 10}, {20, 10}};
    for (int i = 0; i < 2; i++) {
        ev = (vp_annot_event){VP_ANNOT_CLICK, clicks[i][0], clicks[i][1], VP_ANNOT_LEFT, 0};
        VP_CHECK_OK(vp_annot_handle(&s, &ev));
    }
    ev = (vp_annot_event){VP_ANNOT_KEY, 0, 0, 0, 'c'}; /* 2 nodes: refused */
    VP_CHECK_OK(vp_annot_handle(&s, &ev));
    VP_CHECK(s.ring_open && strstr(s.message, "at least 3"));
    ev = (vp_annot_event){VP_ANNOT_KEY, 0, 0, 0, 't'};
    for (int k = 0; k < t.n + 1; k++) { /* t cycles through every row and "outside" back to fat */
        VP_CHECK_OK(vp_annot_handle(&s, &ev));
    }
    VP_CHECK(vp_annot_current_id(&s) == 2 && s.polys.items[0].id == 2);
    /* zoom 4, pan (10, 20): screen pixel (5, 6) shows image edges x 11.25..11.5, y 21.5..21.75,
     * all inside image pixel (11, 21), whose centre becomes the node */
    s.view.zoom = 4, s.view.pan[0] = 10, s.view.pan[1] = 20;
    ev = (vp_annot_event){VP_ANNOT_CLICK, 5, 6, VP_ANNOT_LEFT, 0};
    VP_CHECK_OK(vp_annot_handle(&s, &ev));
    VP_CHECK(s.polys.items[0].counts[0] == 3 && s.polys.items[0].xy[4] == 11 && s.polys.items[0].xy[5] == 21);
    vp_annot_free(&s);
    vp_tissue_table_free(&t);
    VP_CHECK(vp_annot_key_from_highgui(13) == VP_KEY_ENTER);
    VP_CHECK(vp_annot_key_from_highgui(0xFF0D) == VP_KEY_ENTER);     /* X11 Return */
    VP_CHECK(vp_annot_key_from_highgui(0x01000004) == VP_KEY_ENTER); /* Qt::Key_Return */
    VP_CHECK(vp_annot_key_from_highgui(0xFF51) == VP_KEY_LEFT && vp_annot_key_from_highgui(0x01000014) == VP_KEY_RIGHT);
    VP_CHECK(vp_annot_key_from_highgui(8) == VP_KEY_BACKSPACE && vp_annot_key_from_highgui(27) == VP_KEY_ESC);
    VP_CHECK(vp_annot_key_from_highgui('Q' | (1 << 16)) == 'q'); /* shift in the GTK modifier bits */
    VP_CHECK(vp_annot_key_from_highgui(-1) == VP_KEY_NONE);
}

/* The writer: sub-pixel coordinates come back exactly; an id missing from the table or a ring
 * of 2 points is an error that leaves no file. */
static void check_writer(void)
{
    vp_tissue_table t;
    vp_tissue_table_init(&t);
    VP_CHECK_OK(vp_tissue_table_read_tsv(g_tsv, &t));
    double xy[] = {10.125, 1.0 / 3, 20.5, 2e-7, 15, 30.0 + 1.0 / 7};
    int counts[] = {3};
    vp_polygon p = {3, "avf1432a", 1, counts, xy};
    vp_polyset ps = {&p, 1}, back;
    unlink("w.json");
    VP_CHECK_OK(vp_polyset_write("w.json", &ps, &t, 2048, 1216));
    VP_CHECK_OK(vp_polyset_read("w.json", &t, &back));
    VP_CHECK(back.n == 1 && back.items[0].id == 3 && strcmp(back.items[0].slice, "avf1432a") == 0 &&
             back.items[0].n_rings == 1 && back.items[0].counts[0] == 3 && memcmp(back.items[0].xy, xy, sizeof xy) == 0);
    vp_polyset_free(&back);
    p.id = 999;
    unlink("w_bad.json");
    VP_CHECK(vp_polyset_write("w_bad.json", &ps, &t, 2048, 1216) == VP_ERR_ARG && access("w_bad.json", F_OK) != 0);
    p.id = 3, counts[0] = 2;
    VP_CHECK(vp_polyset_write("w_bad.json", &ps, &t, 2048, 1216) == VP_ERR_ARG && access("w_bad.json", F_OK) != 0);
    VP_CHECK(strstr(vp_error_message(), "ring 0 has 2 points") != NULL);
    VP_CHECK(no_tmp_left());
    vp_tissue_table_free(&t);
}

int main(void)
{
    const char *src = getenv("VP_SRC");
    snprintf(g_tsv, sizeof g_tsv, "%s/data/tissues_table51.tsv", src ? src : ".");
    check_view_and_keys();
    check_writer();

    VP_CHECK(system("rm -rf frames empty out*.json seg*.nii.gz s.nii.gz shot*.png") == 0);
    VP_CHECK(seg_run("phantom sphere --res 2 -o s.nii.gz -q") == 0);
    VP_CHECK(seg_run("cryosim s.nii.gz -o frames --slices 47:48 -q") == 0); /* two 98 x 98 frames */
    write_text("s1.txt", k_script1);
    write_text("s2.txt", k_script2);
    char args[8192];
    const char *imgs = "--images 'frames/slice_*.png'";
    snprintf(args, sizeof args, "annotate %s --tissues %s -o out.json --script s1.txt -q", imgs, g_tsv);
    VP_CHECK(seg_run(args) == 0);
    check_session1();
    check_snapshots();

    /* Painted areas. Axis-aligned rectangles with integer (pixel-centre) corners: rows
     * y0..y1-1 and columns x0..x1-1 are painted (half-open edges), exactly (x1-x0)(y1-y0).
     * The diamond |x-70| + |y-30| <= 20: row y paints 2(20 - |y-30|) pixels, summing to 800 =
     * its area, exactly; so muscle = 800 - 100 (hole) = 700. The skin triangle (10,50) (45,60)
     * (20,90), area |35*40 - 10*10|/2 = 650: each of its 40 rows paints ceil(b) - ceil(a) pixels
     * for a span of width b - a, off by less than 1; the rows' sum of widths equals the area
     * (the left Riemann sum of a piecewise-linear width with integer breaks is off by
     * -(w(top) - w(bottom))/2 = 0 at two apexes), so |pixels - 650| < 40. */
    snprintf(args, sizeof args, "segment %s --polygons out.json --tissues %s --spacing 2,2,2 -o seg1.nii.gz -q", imgs,
             g_tsv);
    VP_CHECK(seg_run(args) == 0);
    long n[16];
    count_labels("seg1.nii.gz", n);
    fprintf(stderr, "painted: skin %ld fat %ld muscle %ld skull %ld\n", n[1], n[2], n[3], n[4]);
    VP_CHECK(n[2] == 40 * 30);
    VP_CHECK(n[3] == 700);
    VP_CHECK(n[4] == 20 * 20);
    VP_CHECK_NEAR(n[1], 650, 40 - 1e-9);

    /* Session 2 resumes from the file, writing a second one. */
    snprintf(args, sizeof args, "annotate %s --tissues %s --polygons out.json -o out2.json --script s2.txt -q", imgs,
             g_tsv);
    VP_CHECK(seg_run(args) == 0);
    snprintf(args, sizeof args, "segment %s --polygons out2.json --tissues %s --spacing 2,2,2 -o seg2.nii.gz -q", imgs,
             g_tsv);
    VP_CHECK(seg_run(args) == 0);
    long n2[16];
    count_labels("seg2.nii.gz", n2);
    /* the triangle (70,10) (90,30) (70,50): row y paints 20 - |y-30| pixels, 400 in all */
    VP_CHECK(n2[3] == 400);
    VP_CHECK(n2[2] == n[2] && n2[4] == n[4] && n2[1] == n[1]); /* the rest is kept as loaded */
    vp_tissue_table t;
    vp_tissue_table_init(&t);
    vp_polyset ps;
    VP_CHECK_OK(vp_tissue_table_read_tsv(g_tsv, &t));
    VP_CHECK_OK(vp_polyset_read("out2.json", &t, &ps));
    VP_CHECK(ps.n == 4); /* the 2-node ring was dropped */
    vp_polyset_free(&ps);
    /* Rerunning without --polygons resumes from the existing output instead of overwriting it. */
    write_text("s3.txt", "key Enter\n");
    snprintf(args, sizeof args, "annotate %s --tissues %s -o out2.json --script s3.txt -q", imgs, g_tsv);
    VP_CHECK(seg_run(args) == 0);
    VP_CHECK_OK(vp_polyset_read("out2.json", &t, &ps));
    VP_CHECK(ps.n == 4 && find_poly(&ps, "slice_0000", 3) && find_poly(&ps, "slice_0000", 3)->counts[0] == 3);
    vp_polyset_free(&ps);
    vp_tissue_table_free(&t);

    /* Bad input: one line, exit 1, no output file. */
    char base[2048];
    snprintf(base, sizeof base, "annotate %s --tissues %s --script s1.txt", imgs, g_tsv);
    snprintf(args, sizeof args, "%s --tissue nosuch -o bad.json", base);
    fails(args, "bad.json", "--tissue nosuch: unknown tissue");
    VP_CHECK(system("mkdir -p empty") == 0);
    snprintf(args, sizeof args, "annotate --images empty --tissues %s --script s1.txt -o bad.json", g_tsv);
    fails(args, "bad.json", "empty: no images found");
    snprintf(args, sizeof args, "%s -o nodir/bad.json", base);
    fails(args, "nodir/bad.json", "does not exist");
    if (geteuid() != 0) { /* root may write anywhere */
        VP_CHECK(system("mkdir -p ro && chmod 555 ro") == 0);
        snprintf(args, sizeof args, "%s -o ro/bad.json", base);
        fails(args, "ro/bad.json", "not writable");
    }
    write_text("bad.txt", "click 10 10\nclick 10 x\n");
    snprintf(args, sizeof args, "annotate %s --tissues %s --script bad.txt -o bad.json", imgs, g_tsv);
    fails(args, "bad.json", "bad.txt:2");
    write_text("poly_bad.json", "{\"units\": \"px\", \"polygons\": [{\"tissue\": \"nosuch\", \"rings\": []}]}");
    snprintf(args, sizeof args, "%s --polygons poly_bad.json -o bad.json", base);
    fails(args, "bad.json", "unknown tissue 'nosuch'");
    snprintf(args, sizeof args, "annotate %s --tissues %s -o bad.json", imgs, g_tsv);
    char nodisp[8300];
    snprintf(nodisp, sizeof nodisp, "%s", args);
    unsetenv("DISPLAY"), unsetenv("WAYLAND_DISPLAY");
    fails(nodisp, "bad.json", "annotate: no display (set DISPLAY, or write polygon files by hand: docs/segmentation.md)");
    VP_TEST_END();
}
