/* `voxphantom annotate`: trace tissue polygons on the images of a stack with the mouse (the
 * study's main_direct_zoom.m), or headless from an event script, writing the polygon file that
 * `segment --polygons` and `--train-polygons` read. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "vp_annotate.h"
#include "vp_atomic.h"
#include "vp_cli.h"
#include "vp_image_io.h"
#include "vp_labels_io.h"
#include "vp_log.h"
#include "vp_polygons.h"
#include "vp_stack.h"

static const vp_opt_def opts[] = {
    {"images", 'i', "SPEC", "slices: a folder, a glob ('dir/*.png') or a list file; PNG/JPEG/TIFF or VHP .raw", NULL,
     VP_OPT_REQUIRED},
    {"tissues", 'T', "TSV", "tissue table (names and display colours)", NULL, VP_OPT_REQUIRED},
    {"tissue", 0, "NAME", "tissue to start with (default: the table's first; \"outside\" for background)"},
    {"polygons", 0, "POLY", "polygons to start from (shown and kept; default: the output file when it exists)"},
    {"output", 'o', "POLY", "polygon file to write (JSON, pixel units; saved after every image)", NULL, VP_OPT_REQUIRED},
    {"zoom", 'z', "F", "initial zoom, screen pixels per image pixel (0.5 for a VHP frame on a small screen)", "1"},
    {"view", 0, "W,H", "largest view in screen pixels", "1600,1000"},
    {"script", 0, "FILE", "read events from FILE instead of a window (tests, reproducible demos)"},
    VP_OPT_END};

static const char k_details[] =
    "Mouse: left click adds a node at the pixel under the cursor, right click removes the last node\n"
    "(again and again: closed rings and polygons of this image are undone in reverse order).\n"
    "Keys: c closes the ring (at least 3 nodes); h starts a hole in the polygon just closed; t cycles\n"
    "the tissue, 1..9 and 0 pick the table's first ten; + and - zoom about the cursor; arrows or WASD\n"
    "pan; Enter saves and goes to the next image (the last: saves and quits); Backspace goes back;\n"
    "q or Esc saves and quits. Leaving an image closes its open ring (fewer than 3 nodes: dropped).\n"
    "Script lines: click X Y [left|right], move X Y, resize W H, key NAME (a character, or Enter\n"
    "Backspace Esc Left Right Up Down Plus Minus), snapshot FILE.png (writes what the window would\n"
    "show); the end of the script saves and quits.\n"
    "Nodes are image pixel centres of the original image (x right, y down). See docs/segmentation.md.";

static void slice_name(const char *path, char *buf, size_t n)
{
    const char *b = strrchr(path, '/');
    snprintf(buf, n, "%s", b ? b + 1 : path);
    char *dot = strrchr(buf, '.');
    if (dot) *dot = '\0';
}

/* Every frame must have the first one's size, as `segment` requires (headers only). */
static vp_status check_sizes(const vp_stack *s, int *w, int *h)
{
    int ch;
    vp_status st = vp_image_probe(s->files[0].path, w, h, &ch);
    for (int i = 1; !st && i < s->n; i++) {
        int wi, hi;
        if ((st = vp_image_probe(s->files[i].path, &wi, &hi, &ch))) break;
        if (wi != *w || hi != *h)
            st = vp_error_set(VP_ERR_FORMAT, "%s: %d x %d pixels, but %s is %d x %d", s->files[i].path, wi, hi,
                              s->files[0].path, *w, *h);
    }
    return st;
}

static vp_status check_output(const char *out)
{
    struct stat sb;
    if (stat(out, &sb) == 0 && S_ISDIR(sb.st_mode)) return vp_error_set(VP_ERR_IO, "%s: is a folder", out);
    vp_atomic a; /* checks the folder exists and is writable; creates nothing */
    vp_status st = vp_atomic_begin(&a, out);
    vp_atomic_abort(&a);
    return st;
}

static vp_status load(const vp_stack *s, vp_annot_state *ed, vp_image *img)
{
    vp_image_free(img);
    vp_status st = vp_image_read(s->files[ed->cur].path, img);
    if (!st && (img->w != ed->file_w || img->h != ed->file_h))
        st = vp_error_set(VP_ERR_FORMAT, "%s: %d x %d pixels, but the stack's frames are %d x %d", s->files[ed->cur].path,
                          img->w, img->h, ed->file_w, ed->file_h);
    if (!st) vp_annot_set_image_size(ed, img->w, img->h);
    return st;
}

/* What the window would show now, as a PNG (script demos and tests). */
static vp_status snapshot(const vp_annot_state *ed, const vp_image *img, const char *png)
{
    vp_image shot;
    vp_image_init(&shot);
    vp_status st = vp_annot_render(ed, img, &shot);
    if (!st) st = vp_image_write(png, &shot);
    vp_image_free(&shot);
    return st;
}

static vp_status run_script(const char *path, const vp_stack *s, vp_annot_state *ed, vp_image *img)
{
    vp_annot_script_line *ev;
    int n;
    vp_status st = vp_annot_script_read(path, &ev, &n);
    char line[512];
    for (int i = 0; !st && i < n && !ed->done; i++) {
        if (ev[i].snapshot[0]) {
            st = snapshot(ed, img, ev[i].snapshot);
            continue;
        }
        if ((st = vp_annot_handle(ed, &ev[i].ev))) break;
        if (ed->image_changed) st = load(s, ed, img);
        vp_annot_status(ed, line, sizeof line);
        vp_log_debug("annotate: %s", line);
    }
    free(ev);
    if (!st && !ed->done) st = vp_annot_handle(ed, &(vp_annot_event){.type = VP_ANNOT_KEY, .key = 'q'});
    return st;
}

static vp_status run_window(const vp_stack *s, vp_annot_state *ed, vp_image *img)
{
    vp_annot_window *win;
    vp_status st = vp_annot_window_open("voxphantom annotate", &win);
    while (!st && !ed->done) {
        if ((st = vp_annot_window_draw(win, ed, img))) break;
        vp_annot_event ev;
        int open = vp_annot_window_next(win, &ev);
        if (!open) ev = (vp_annot_event){.type = VP_ANNOT_KEY, .key = 'q'}; /* closed */
        if ((st = vp_annot_handle(ed, &ev))) {
            if (!open || st != VP_ERR_IO) break;
            /* a failed save (disk full, folder gone) keeps the work on screen to try again */
            vp_log_error("annotate: %s", vp_error_message());
            snprintf(ed->message, sizeof ed->message, "NOT SAVED: %s", vp_error_message());
            st = VP_OK;
            continue;
        }
        if (ed->image_changed) st = load(s, ed, img);
    }
    if (win) vp_annot_window_close(win);
    return st;
}

static int run(const vp_cmd *cmd, vp_opts *o)
{
    const char *images = vp_opts_get(o, "images"), *tsv = vp_opts_get(o, "tissues"), *out = vp_opts_get(o, "output"),
               *script = vp_opts_get(o, "script"), *in = vp_opts_get(o, "polygons");
    if (o->n_pos) return vp_cli_usage_error(cmd, "takes no positional arguments (use --images)");
    double zoom = 1, view[2] = {1600, 1000};
    int nv = 2;
    if (vp_opts_double(o, "zoom", &zoom) || vp_opts_doubles(o, "view", view, 2, &nv)) return vp_cli_fail(cmd);
    if (!(zoom >= VP_ANNOT_ZOOM_MIN && zoom <= VP_ANNOT_ZOOM_MAX))
        return vp_cli_usage_error(cmd, "--zoom must lie in %g..%g", VP_ANNOT_ZOOM_MIN, VP_ANNOT_ZOOM_MAX);
    if (nv != 2 || !(view[0] >= 64 && view[1] >= 64 && view[0] <= 16384 && view[1] <= 16384))
        return vp_cli_usage_error(cmd, "--view needs W,H between 64 and 16384 screen pixels");

    vp_tissue_table t;
    vp_tissue_table_init(&t);
    vp_stack s = {0};
    vp_polyset ps = {0};
    vp_annot_state ed;
    memset(&ed, 0, sizeof ed);
    vp_image img;
    vp_image_init(&img);
    char (*names)[128] = NULL;
    int w = 0, h = 0;
    vp_status st = vp_tissue_table_read_tsv(tsv, &t);
    if (!st) st = vp_stack_list(images, &s);
    if (!st) st = check_sizes(&s, &w, &h);
    /* rerunning the same command after a crash or a break resumes instead of overwriting */
    struct stat sb;
    if (!in && stat(out, &sb) == 0 && S_ISREG(sb.st_mode)) {
        in = out;
        vp_log_info("annotate: resuming from %s (its polygons are kept)", out);
    }
    if (!st && in) st = vp_polyset_read(in, &t, &ps);
    if (!st) st = check_output(out);
    if (!st && !(names = calloc((size_t)s.n, sizeof *names))) st = vp_error_set(VP_ERR_MEM, "out of memory");
    for (int i = 0; !st && i < s.n; i++) slice_name(s.files[i].path, names[i], sizeof names[i]);
    if (!st) st = vp_annot_init(&ed, names, s.n, w, h, &t, vp_opts_get(o, "tissue"), &ps, zoom, (int)view[0],
                                (int)view[1], out);
    if (!st) st = load(&s, &ed, &img);
    if (!st) st = script ? run_script(script, &s, &ed, &img) : run_window(&s, &ed, &img);
    if (!st) vp_log_info("annotate: %d polygons saved to %s", ed.polys.n, out);
    vp_annot_free(&ed);
    vp_polyset_free(&ps);
    vp_image_free(&img);
    free(names);
    vp_stack_free(&s);
    vp_tissue_table_free(&t);
    return st ? vp_cli_fail(cmd) : 0;
}

const vp_cmd vp_cmd_annotate = {
    "annotate", "annotate --images SPEC --tissues T.tsv -o POLY.json [--tissue NAME --polygons IN.json --zoom F]",
    "trace tissue polygons on a stack's images with the mouse (or an event script)", k_details, opts, run};
