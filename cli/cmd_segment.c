/* `voxphantom segment`: colour cryosection stack -> tissue label volume (.vdb streamed, or any
 * label format), by the colour classifier trained on annotated slices, VHP background removal,
 * polygons and clean-up; --config seg.json for the full pipeline (docs/segmentation.md). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_cli.h"
#include "vp_labels_io.h"
#include "vp_log.h"
#include "vp_segment.h"

/* Options override the --config file, so the defaults below are those of vp_seg_config_init,
 * stated in the help text rather than as table defaults (which would override the config). */
static const vp_opt_def opts[] = {
    {"images", 'i', "SPEC", "slices: a folder, a glob ('dir/*.png') or a list file; PNG/JPEG/TIFF or VHP .raw"},
    {"config", 'c', "JSON", "segmentation configuration (options given here override it)"},
    {"train", 0, "IMG=LABELS", "training pair: image and its label image (grey tissue ids; 0 = outside); repeatable"},
    {"train-polygons", 0, "IMG=POLY", "training pair: image and a polygon file (examples/vhp/); repeatable"},
    {"tissues", 'T', "TSV", "tissue table (id name r g b conductivity gabriel priority)"},
    {"spacing", 's', "X,Y,Z", "pixel x, pixel y and slice spacing in mm (default 0.33,0.33,0.33, VHP-F)"},
    {"origin", 0, "X,Y,Z", "RAS mm of the centre of voxel (0,0,0) (default: VHP-F system)"},
    {"reference-slice", 0, "NAME", "z origin of the VHP-F system (default avf1152a)"},
    {"like", 0, "LABELS", "take the output geometry (spacing, origin) from this label volume"},
    {"step", 0, "K", "use every K-th image (default 1)"},
    {"downsample", 0, "D", "average D x D pixel blocks (default 1)"},
    {"crop", 0, "X,Y,W,H", "crop box in original pixels"},
    {"keyframes", 'k', "K", "segment every K-th slice, interpolate the rest (shape-based; default 1)"},
    {"interpolate", 0, "METHOD", "between keyframes: guided (nested, then each photograph classified with it as prior; default), nested or per-tissue"},
    {"register", 0, NULL, "align the slices first (phase correlation, significant whole-pixel shifts only; off by default)"},
    {"register-window", 0, "N", "leave a slow drift alone: shifts relative to a straight-line fit over +-N slices (default 0: corrected)"},
    {"fill-gaps", 0, NULL, "interpolate missing numbers in the sequence instead of failing"},
    {"vhp-background", 0, NULL, "remove the blue gelatin, black surround, grey scale and slice card"},
    {"body-min-area", 0, "MM2", "VHP background removal keeps body parts of at least MM2 mm^2 (default 300)"},
    {"polygons", 0, "POLY", "paint these per-slice polygons over the result"},
    {"min-area", 0, "PX", "remove components smaller than PX pixels (2D, every tissue; default 0)"},
    {"min-volume", 0, "VOX", "remove 3D components smaller than VOX voxels (holds the volume in memory; default 0)"},
    {"keep-largest", 0, "TISSUE", "keep only the largest 3D component of TISSUE; repeatable"},
    {"context-mm", 0, "MM", "classifier context features over MM mm (at least 5 pixels; default off)"},
    {"no-depth", 0, NULL, "classifier without its depth prior (how deep under the body's surface each tissue lies)"},
    {"threshold", 0, "TISSUE=P", "confidence threshold of a tissue (posterior 0..1); repeatable"},
    {"output", 'o', "OUT", "label volume (.vdb streamed; .nii.gz .mha .vti)", NULL, VP_OPT_REQUIRED},
    {"json", 0, NULL, "print a JSON summary"},
    VP_OPT_DEPRECATED(NULL, 't', "train"),
    VP_OPT_END};

static int split_pair(const char *s, char *a, size_t na, char *b, size_t nb)
{
    const char *eq = strchr(s, '=');
    if (!eq || eq == s || !eq[1]) return -1;
    snprintf(a, na, "%.*s", (int)(eq - s), s);
    snprintf(b, nb, "%s", eq + 1);
    return 0;
}

/* A training pair IMAGE=LABELS (polygons: IMAGE=POLYGONS) appended to c->train; -1 when it is
 * malformed or the list is full. */
static int add_train(vp_seg_config *c, const char *pair, int polygons)
{
    if (c->n_train >= VP_SEG_MAX_TRAIN) return -1;
    vp_seg_train *t = &c->train[c->n_train];
    memset(t, 0, sizeof *t);
    char *b = polygons ? t->polygons : t->labels;
    size_t nb = polygons ? sizeof t->polygons : sizeof t->labels;
    if (split_pair(pair, t->image, sizeof t->image, b, nb)) return -1;
    c->n_train++;
    return 0;
}

static int run(const vp_cmd *cmd, vp_opts *o)
{
    static vp_seg_config c; /* large: keep it off the stack */
    vp_seg_config_init(&c);
    int rc = 0;
    const char *v;
#define FAIL_USAGE(...) do { rc = vp_cli_usage_error(cmd, __VA_ARGS__); goto out; } while (0)
#define FAIL() do { rc = vp_cli_fail(cmd); goto out; } while (0)
    const char *outp = vp_opts_get(o, "output");
    if (o->n_pos) FAIL_USAGE("unexpected argument '%s'", o->pos[0]);
    if ((v = vp_opts_get(o, "config")) && vp_seg_config_read(v, &c)) FAIL();
    if ((v = vp_opts_get(o, "tissues"))) {
        vp_tissue_table_free(&c.tissues);
        if (vp_tissue_table_read_tsv(v, &c.tissues)) FAIL();
    }
    if (c.tissues.n == 0) FAIL_USAGE("--tissues TSV (or \"tissues\" in the config) is required");
    if ((v = vp_opts_get(o, "images"))) snprintf(c.images, sizeof c.images, "%s", v);
    if (!c.images[0]) FAIL_USAGE("--images is required");
    const char *vals[VP_SEG_MAX_TRAIN];
    int n = vp_opts_all(o, "train", vals, VP_SEG_MAX_TRAIN);
    for (int i = 0; i < n; i++)
        if (add_train(&c, vals[i], 0)) FAIL_USAGE("--train %s: expected IMAGE=LABELS", vals[i]);
    n = vp_opts_all(o, "train-polygons", vals, VP_SEG_MAX_TRAIN);
    for (int i = 0; i < n; i++)
        if (add_train(&c, vals[i], 1)) FAIL_USAGE("--train-polygons %s: expected IMAGE=POLYGONS", vals[i]);
    n = vp_opts_all(o, "threshold", vals, VP_SEG_MAX_RULES);
    for (int i = 0; i < n; i++) {
        char name[VP_NAME_MAX], num[64];
        char *end;
        if (split_pair(vals[i], name, sizeof name, num, sizeof num)) FAIL_USAGE("--threshold %s: expected TISSUE=P", vals[i]);
        const vp_tissue *t = vp_tissue_table_find_name(&c.tissues, name);
        if (!t) FAIL_USAGE("--threshold %s: unknown tissue '%s'", vals[i], name);
        double p = strtod(num, &end);
        if (*end || p < 0 || p > 1) FAIL_USAGE("--threshold %s: P must be in 0..1", vals[i]);
        c.thresholds[c.n_thresholds].id = t->id;
        c.thresholds[c.n_thresholds++].p = p;
    }
    int nd;
    if (vp_opts_has(o, "spacing")) {
        if (vp_opts_doubles(o, "spacing", c.spacing_mm, 3, &nd)) FAIL();
        if (nd != 3 || !(c.spacing_mm[0] > 0 && c.spacing_mm[1] > 0 && c.spacing_mm[2] > 0))
            FAIL_USAGE("--spacing: needs three positive numbers X,Y,Z (mm)");
    }
    if (vp_opts_has(o, "origin")) {
        if (vp_opts_doubles(o, "origin", c.origin_mm, 3, &nd)) FAIL();
        if (nd != 3) FAIL_USAGE("--origin: needs X,Y,Z (mm)");
        c.has_origin = 1;
    }
    if (vp_opts_has(o, "crop")) {
        double cr[4];
        if (vp_opts_doubles(o, "crop", cr, 4, &nd)) FAIL();
        if (nd != 4) FAIL_USAGE("--crop: needs X,Y,W,H (pixels)");
        for (int i = 0; i < 4; i++) c.crop[i] = (int)cr[i];
    }
    if ((v = vp_opts_get(o, "reference-slice"))) snprintf(c.ref_slice, sizeof c.ref_slice, "%s", v);
    if ((v = vp_opts_get(o, "like"))) snprintf(c.like, sizeof c.like, "%s", v);
    if ((v = vp_opts_get(o, "polygons"))) snprintf(c.polygons, sizeof c.polygons, "%s", v);
    if (vp_opts_int(o, "step", &c.step) || vp_opts_int(o, "downsample", &c.downsample) ||
        vp_opts_int(o, "keyframes", &c.keyframes) || vp_opts_int(o, "min-area", &c.min_area_px))
        FAIL();
    if (c.step < 1 || c.downsample < 1 || c.keyframes < 1) FAIL_USAGE("--step, --downsample and --keyframes must be >= 1");
    if (vp_opts_double(o, "context-mm", &c.context_mm) || vp_opts_double(o, "body-min-area", &c.body_min_area_mm2)) FAIL();
    if (c.body_min_area_mm2 < 0) FAIL_USAGE("--body-min-area must be >= 0");
    if (c.context_mm < 0) FAIL_USAGE("--context-mm must be >= 0");
    int mv = 0;
    if (vp_opts_int(o, "min-volume", &mv)) FAIL();
    if (mv < 0) FAIL_USAGE("--min-volume must be >= 0");
    if (mv) c.min_voxels3d = mv;
    n = vp_opts_all(o, "keep-largest", vals, VP_SEG_MAX_RULES);
    for (int i = 0; i < n; i++) {
        const vp_tissue *t = vp_tissue_table_find_name(&c.tissues, vals[i]);
        if (!t) FAIL_USAGE("--keep-largest %s: unknown tissue", vals[i]);
        if (c.n_keep3d < VP_SEG_MAX_RULES) c.keep3d[c.n_keep3d++] = t->id;
    }
    if ((v = vp_opts_get(o, "interpolate")) && vp_seg_interp_parse(v, &c.interpolation))
        FAIL_USAGE("--interpolate %s: expected guided, nested or per-tissue", v);
    if (vp_opts_has(o, "fill-gaps")) c.fill_gaps = 1;
    if (vp_opts_has(o, "register")) c.register_slices = 1;
    if (vp_opts_int(o, "register-window", &c.register_window)) FAIL();
    if (c.register_window < 0) FAIL_USAGE("--register-window must be >= 0");
    if (vp_opts_has(o, "vhp-background")) c.body_mask = 1;
    if (vp_opts_has(o, "no-depth")) c.depth_prior = 0;
    if (vp_format_from_path(outp) == VP_FMT_UNKNOWN) FAIL_USAGE("%s: unknown output format (use .vdb, .nii.gz, .mha, .vti)", outp);
    vp_seg_report rep;
    if (vp_segment_run(&c, outp, &rep)) FAIL();
    if (vp_opts_has(o, "json")) {
        printf("{\"output\": \"%s\", \"segmented\": %d, \"interpolated\": %d, \"gaps_filled\": %d, \"seconds\": %.3f", outp,
               rep.slices_segmented, rep.slices_interpolated, rep.gaps_filled, rep.seconds);
        if (c.register_slices) {
            printf(", \"shifts_px\": [");
            for (int i = 0; i < rep.n_shifts; i++)
                printf("%s{\"z\": %d, \"dx\": %d, \"dy\": %d}", i ? ", " : "", rep.shifts[3 * i], rep.shifts[3 * i + 1],
                       rep.shifts[3 * i + 2]);
            printf("]");
        }
        printf("}\n");
    } else
        vp_log_info("segment: %d slice(s) segmented, %d interpolated (%d gap slice(s)) in %.1f s -> %s",
                    rep.slices_segmented, rep.slices_interpolated, rep.gaps_filled, rep.seconds, outp);
    vp_seg_report_free(&rep);
out:
    vp_seg_config_free(&c);
    return rc;
}

const vp_cmd vp_cmd_segment = {
    "segment", "segment --images SPEC --train IMG=LABELS [--train ...] --tissues T.tsv -o OUT",
    "segment a colour cryosection stack into a tissue label volume",
    "Slices are ordered by the number in their names (VHP avfNNNN{a,b,c}: the number, then the\n"
    "letter; VHP stacks are stored with z growing towards the head). Geometry: the VHP-F system\n"
    "(x/y origin at the image centre, z origin at --reference-slice), or --origin / --like.\n"
    "Gaps in the numbering are an error unless --fill-gaps. A .vdb output is written slice by slice.\n"
    "--register (off by default) first aligns every slice to its neighbours (phase correlation); the\n"
    "shifts are logged (-v) and listed by --json.",
    opts, run};
