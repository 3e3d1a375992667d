/* The streaming segmentation pipeline: plans the output slices of a stack (slice step, gaps,
 * keyframes), segments batches of slices in parallel (OpenMP), interpolates between keyframes
 * and hands every finished slice to the .vdb streaming writer (or a dense volume for other
 * formats), so memory holds a batch of frames plus the output grid, not the stack. */
#include <malloc.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_classifier.h"
#include "vp_cleanup3d.h"
#include "vp_image_io.h"
#include "vp_labels_io.h"
#include "vp_log.h"
#include "vp_register.h"
#include "vp_segment.h"
#include "vp_stack.h"
#include "vp_vdb.h"

void vp_seg_config_init(vp_seg_config *c)
{
    memset(c, 0, sizeof *c);
    c->step = 1, c->downsample = 1, c->keyframes = 1;
    c->spacing_mm[0] = c->spacing_mm[1] = c->spacing_mm[2] = 0.33;
    snprintf(c->ref_slice, sizeof c->ref_slice, "avf1152a");
    c->body_min_area_mm2 = 300;
    c->context_mm = 0;
    c->register_window = 10;
    vp_tissue_table_init(&c->tissues);
}

void vp_seg_config_free(vp_seg_config *c) { vp_tissue_table_free(&c->tissues); }

void vp_seg_report_free(vp_seg_report *r)
{
    free(r->shifts);
    r->shifts = NULL, r->n_shifts = 0;
}

/* ---- frames: crop, downsample, colour checks ---- */

typedef struct {
    int W, H;        /* original frame size */
    int cx, cy, cw, ch; /* crop box */
    int ds, w, h;    /* downsampling and processed size */
} frame_geom;

static const char *base_name(const char *path, char *buf, size_t n)
{
    const char *b = strrchr(path, '/');
    b = b ? b + 1 : path;
    snprintf(buf, n, "%s", b);
    char *dot = strrchr(buf, '.');
    if (dot) *dot = '\0';
    return buf;
}

/* Crop + box-average downsampling of an RGB frame into out (w x h x 3, 8-bit). */
static vp_status frame_rgb(const vp_image *in, const frame_geom *g, const char *path, uint8_t *out)
{
    if (in->w != g->W || in->h != g->H)
        return vp_error_set(VP_ERR_FORMAT, "%s: %d x %d pixels, but the stack's frames are %d x %d", path, in->w, in->h,
                            g->W, g->H);
    if (in->channels != 3)
        return vp_error_set(VP_ERR_FORMAT, "%s: a grey image; colour (RGB) is needed to segment", path);
    const int ds = g->ds;
    if (ds == 1 && in->bits == 8) {
        /* the common case, full resolution: a crop is a row copy */
        for (int y = 0; y < g->h; y++)
            memcpy(out + (size_t)3 * g->w * y, (const uint8_t *)in->data + 3 * ((size_t)(g->cy + y) * g->W + g->cx),
                   (size_t)3 * g->w);
        return VP_OK;
    }
    for (int y = 0; y < g->h; y++)
        for (int x = 0; x < g->w; x++)
            for (int c = 0; c < 3; c++) {
                unsigned sum = 0;
                for (int v = 0; v < ds; v++) {
                    size_t row = (size_t)(g->cy + y * ds + v) * g->W;
                    for (int u = 0; u < ds; u++) {
                        size_t i = 3 * (row + (size_t)(g->cx + x * ds + u)) + c;
                        sum += in->bits == 8 ? ((const uint8_t *)in->data)[i] : ((const uint16_t *)in->data)[i] >> 8;
                    }
                }
                out[3 * ((size_t)y * g->w + x) + c] = (uint8_t)((sum + ds * ds / 2) / (ds * ds));
            }
    return VP_OK;
}

/* A label image (grey, 8/16-bit ids) cropped and downsampled by taking each block's centre. */
static vp_status frame_labels(const vp_image *in, const frame_geom *g, const char *path, const vp_tissue_table *t,
                              uint16_t *out)
{
    if (in->w != g->W || in->h != g->H)
        return vp_error_set(VP_ERR_FORMAT, "%s: %d x %d pixels, but the frames are %d x %d", path, in->w, in->h, g->W, g->H);
    if (in->channels != 1) return vp_error_set(VP_ERR_FORMAT, "%s: a label image must be grey (tissue ids)", path);
    for (int y = 0; y < g->h; y++)
        for (int x = 0; x < g->w; x++) {
            size_t i = (size_t)(g->cy + y * g->ds + g->ds / 2) * g->W + (size_t)(g->cx + x * g->ds + g->ds / 2);
            uint16_t v = in->bits == 8 ? ((const uint8_t *)in->data)[i] : ((const uint16_t *)in->data)[i];
            if (v && v != VP_SEG_UNSET && !vp_tissue_table_find_id(t, v))
                return vp_error_set(VP_ERR_FORMAT, "%s: pixel (%zu, %zu) has id %u, not in the tissue table", path,
                                    i % g->W, i / g->W, v);
            out[(size_t)y * g->w + x] = v;
        }
    return VP_OK;
}

/* ---- the plan: which output slice comes from which file ---- */

typedef struct {
    int n;          /* output slices */
    int *file;      /* stack file of output slice m (m in increasing sequence order), -1: missing */
    uint8_t *seg;   /* 1: segmented, 0: interpolated */
    int reverse;    /* VHP names: z index k = n - 1 - m (superior up) */
} plan;

static vp_status make_plan(const vp_seg_config *c, const vp_stack *s, plan *p, int *gaps_filled)
{
    memset(p, 0, sizeof *p);
    long after[4], missing[4];
    int ng = vp_stack_gaps(s, after, missing, 4);
    if (ng && !c->fill_gaps) {
        const char *where = s->files[0].path;
        for (int i = 0; i < s->n; i++)
            if (s->files[i].index == after[0]) where = s->files[i].path;
        return vp_error_set(VP_ERR_FORMAT,
                            "%s: %d gap(s) in the slice numbers (first: %ld slice(s) missing after %s); "
                            "--fill-gaps interpolates them",
                            c->images, ng, missing[0], where);
    }
    long step = s->stride * c->step, first = s->files[0].index, last = s->files[s->n - 1].index;
    p->n = (int)((last - first) / step) + 1;
    p->file = malloc((size_t)p->n * sizeof *p->file);
    p->seg = malloc((size_t)p->n);
    if (!p->file || !p->seg) return vp_error_set(VP_ERR_MEM, "segment: out of memory");
    int f = 0;
    *gaps_filled = 0;
    for (int m = 0; m < p->n; m++) {
        long want = first + m * step;
        while (f < s->n && s->files[f].index < want) f++;
        p->file[m] = (f < s->n && s->files[f].index == want) ? f : -1;
        *gaps_filled += p->file[m] < 0;
    }
    /* The last selected file closes the stack (it may fall off the step grid). */
    int K = c->keyframes > 0 ? c->keyframes : 1;
    for (int m = 0; m < p->n; m++) p->seg[m] = p->file[m] >= 0 && (m % K == 0 || m == p->n - 1);
    if (p->file[p->n - 1] < 0) return vp_error_set(VP_ERR_INTERNAL, "segment: plan ends on a missing slice");
    p->reverse = s->vhp_names;
    return VP_OK;
}

/* ---- the method chain on one slice ---- */

typedef struct {
    const vp_seg_config *c;
    const vp_classifier *clf;
    const vp_polyset *polys;
    frame_geom g;
    double body_min_area_px;
} methods;

/* Reads one frame at the processed size (crop, downsampling) into rgb (w x h x 3). */
static vp_status load_frame(const methods *M, const char *path, uint8_t *rgb)
{
    const frame_geom *g = &M->g;
    vp_image im;
    vp_status st = vp_image_read(path, &im);
    if (st) return st;
    size_t np = (size_t)g->w * g->h;
    int needs_colour = M->clf || M->c->body_mask || M->c->register_slices;
    if (!needs_colour && im.channels != 3) {
        /* polygons only: colour is not needed; any frame is fine */
        if (im.w != g->W || im.h != g->H)
            st = vp_error_set(VP_ERR_FORMAT, "%s: %d x %d pixels, but the stack's frames are %d x %d", path, im.w, im.h,
                              g->W, g->H);
        memset(rgb, 0, 3 * np);
    } else {
        st = frame_rgb(&im, g, path, rgb);
    }
    vp_image_free(&im);
    return st;
}

/* Segments one frame, shifted by (sx, sy) whole pixels first (registration). */
static vp_status segment_frame(const methods *M, const char *path, int sx, int sy, uint16_t *lab)
{
    const frame_geom *g = &M->g;
    vp_status st = VP_OK;
    size_t np = (size_t)g->w * g->h;
    uint8_t *rgb = malloc(3 * np), *mask = M->c->body_mask ? malloc(np) : NULL;
    if (!rgb || (M->c->body_mask && !mask)) st = vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    if (!st) st = load_frame(M, path, rgb);
    if (!st) st = vp_seg_shift_rgb(rgb, g->w, g->h, sx, sy);
    vp_image fr = {g->w, g->h, 3, 8, rgb};
    if (!st && mask) st = vp_seg_body_mask(&fr, M->body_min_area_px, mask);
    if (!st) {
        if (M->clf) st = vp_classifier_apply(M->clf, &fr, mask, lab);
        else if (mask)
            for (size_t i = 0; i < np; i++) lab[i] = 0;
        else memset(lab, 0, np * sizeof *lab);
    }
    for (int q = 0; !st && q < M->c->n_grow; q++) {
        const vp_seg_grow *gr = &M->c->grow[q];
        char nm[256];
        if (strcmp(gr->slice, "*") != 0 && strcmp(gr->slice, base_name(path, nm, sizeof nm)) != 0) continue;
        int xy[2 * VP_SEG_MAX_SEEDS];
        for (int i = 0; i < gr->n_seeds; i++) {
            xy[2 * i] = (gr->xy[2 * i] - g->cx) / g->ds;
            xy[2 * i + 1] = (gr->xy[2 * i + 1] - g->cy) / g->ds;
        }
        uint8_t *gm = calloc(np, 1);
        if (!gm) st = vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
        else st = vp_seg_region_grow(&fr, xy, gr->n_seeds, gr->tol, mask, gm);
        for (size_t i = 0; !st && i < np; i++)
            if (gm[i]) lab[i] = gr->id;
        free(gm);
    }
    if (!st && M->polys) {
        char nm[256];
        int painted;
        st = vp_polyset_paint(M->polys, base_name(path, nm, sizeof nm), g->cx, g->cy, g->ds, lab, g->w, g->h, &painted);
    }
    if (!st) {
        vp_seg_clean cl = {M->c->min_area_px, M->c->rules, M->c->n_rules};
        st = vp_seg_cleanup(lab, g->w, g->h, &cl);
    }
    if (!st && mask)
        for (size_t i = 0; i < np; i++)
            if (!mask[i]) lab[i] = 0;
    free(rgb), free(mask);
    return st;
}

/* Polygons of higher-priority tissues are painted last, so they win overlaps (stable sort). */
static const vp_tissue_table *g_sort_tissues;
static int prio(uint16_t id)
{
    const vp_tissue *t = id ? vp_tissue_table_find_id(g_sort_tissues, id) : NULL;
    return t ? t->priority : -1000000;
}
static int cmp_prio(const void *a, const void *b)
{
    const vp_polygon *x = a, *y = b;
    int px = prio(x->id), py = prio(y->id);
    return px < py ? -1 : px > py;
}
static void sort_by_priority(vp_polyset *ps, const vp_tissue_table *t)
{
    /* insertion sort: stable, and polygon files are short */
    g_sort_tissues = t;
    for (int i = 1; i < ps->n; i++)
        for (int j = i; j > 0 && cmp_prio(&ps->items[j - 1], &ps->items[j]) > 0; j--) {
            vp_polygon tmp = ps->items[j];
            ps->items[j] = ps->items[j - 1], ps->items[j - 1] = tmp;
        }
}

/* ---- training ---- */

/* The stack's file whose base name is `slice`, or NULL. */
static const char *stack_slice(const vp_stack *s, const char *slice)
{
    char nm[256];
    for (int i = 0; i < s->n; i++)
        if (strcmp(base_name(s->files[i].path, nm, sizeof nm), slice) == 0) return s->files[i].path;
    return NULL;
}

static vp_status train(const vp_seg_config *c, const vp_stack *s, const frame_geom *g, vp_classifier **out)
{
    *out = NULL;
    if (!c->n_train) return VP_OK;
    vp_classifier *clf;
    vp_status st = vp_classifier_new(&clf);
    if (st) return st;
    int ctx = c->context_mm > 0 ? (int)(c->context_mm / (c->spacing_mm[0] * g->ds) + 0.5) | 1 : 0;
    if (ctx && ctx < 5) ctx = 5;
    if ((st = vp_classifier_set_context(clf, ctx > 255 ? 255 : ctx))) {
        vp_classifier_free(clf);
        return st;
    }
    size_t np = (size_t)g->w * g->h;
    uint8_t *rgb = malloc(3 * np);
    uint16_t *lab = malloc(np * sizeof *lab);
    if (!rgb || !lab) st = vp_error_set(VP_ERR_MEM, "training: out of memory");
    for (int t = 0; !st && t < c->n_train; t++) {
        const vp_seg_train *tr = &c->train[t];
        vp_image im, li;
        const char *ipath = tr->image[0] ? tr->image : stack_slice(s, tr->slice);
        if (!ipath) {
            st = vp_error_set(VP_ERR_ARG, "%s: training slice '%s' is not in the stack", c->images, tr->slice);
            break;
        }
        if ((st = vp_image_read(ipath, &im))) break;
        st = frame_rgb(&im, g, ipath, rgb);
        vp_image_free(&im);
        if (st) break;
        for (size_t i = 0; i < np; i++) lab[i] = VP_SEG_UNSET;
        if (tr->labels[0]) {
            if ((st = vp_image_read(tr->labels, &li))) break;
            st = frame_labels(&li, g, tr->labels, &c->tissues, lab);
            vp_image_free(&li);
            if (st) break;
        }
        if (tr->polygons[0]) {
            vp_polyset ps;
            if ((st = vp_polyset_read(tr->polygons, &c->tissues, &ps))) break;
            char nm[256];
            int painted;
            st = vp_polyset_paint(&ps, base_name(ipath, nm, sizeof nm), g->cx, g->cy, g->ds, lab, g->w, g->h, &painted);
            vp_polyset_free(&ps);
            if (!st && !painted)
                st = vp_error_set(VP_ERR_ARG, "%s: no polygon for slice %s", tr->polygons, nm);
            if (st) break;
        }
        vp_image fr = {g->w, g->h, 3, 8, rgb};
        st = vp_classifier_add(clf, &fr, lab, ipath);
    }
    free(rgb), free(lab);
    if (!st) st = vp_classifier_train(clf);
    for (int i = 0; !st && i < c->n_thresholds; i++) st = vp_classifier_set_threshold(clf, c->thresholds[i].id, c->thresholds[i].p);
    for (int k = 0; !st && k < vp_classifier_n_classes(clf); k++) {
        uint16_t id = vp_classifier_class_id(clf, k);
        if (id && !vp_tissue_table_find_id(&c->tissues, id))
            st = vp_error_set(VP_ERR_ARG, "training: tissue id %u is not in the tissue table", id);
        else
            vp_log_debug("trained tissue %u on %lld pixels", id, (long long)vp_classifier_class_pixels(clf, k));
    }
    if (st) {
        vp_classifier_free(clf);
        return st;
    }
    *out = clf;
    return VP_OK;
}

/* ---- output sink: streaming .vdb or a dense volume ---- */

typedef struct {
    vp_vdb_writer *vdb;
    vp_labels dense;
    int use_dense;
} sink;

static vp_status sink_slice(sink *s, int k, const uint16_t *lab)
{
    if (!s->use_dense) return vp_vdb_writer_slice(s->vdb, k, lab, NULL);
    size_t n = (size_t)s->dense.grid.nx * s->dense.grid.ny;
    memcpy(s->dense.labels + n * k, lab, n * sizeof *lab);
    return VP_OK;
}

static vp_status geometry(const vp_seg_config *c, const vp_stack *s, const plan *p, const frame_geom *g, vp_grid *grid)
{
    grid->nx = g->w, grid->ny = g->h, grid->nz = p->n;
    double step = (double)s->stride * c->step;
    grid->spacing_mm[0] = c->spacing_mm[0] * g->ds;
    grid->spacing_mm[1] = c->spacing_mm[1] * g->ds;
    grid->spacing_mm[2] = c->spacing_mm[2] * step;
    if (c->like[0]) {
        vp_labels ref;
        vp_status st = vp_labels_read(c->like, NULL, &ref);
        if (st) return st;
        vp_grid r = ref.grid;
        vp_labels_free(&ref);
        if (r.nx != grid->nx || r.ny != grid->ny || r.nz != grid->nz)
            return vp_error_set(VP_ERR_ARG, "%s: grid %d x %d x %d, but the stack gives %d x %d x %d", c->like, r.nx, r.ny,
                                r.nz, grid->nx, grid->ny, grid->nz);
        *grid = r;
        return VP_OK;
    }
    if (c->has_origin) {
        memcpy(grid->origin_mm, c->origin_mm, sizeof grid->origin_mm);
        return VP_OK;
    }
    /* VHP-F: x/y origin at the centre of the original frame, z at the reference slice. */
    grid->origin_mm[0] = (g->cx + (g->ds - 1) / 2.0 - (g->W - 1) / 2.0) * c->spacing_mm[0];
    grid->origin_mm[1] = (g->cy + (g->ds - 1) / 2.0 - (g->H - 1) / 2.0) * c->spacing_mm[1];
    long first = s->files[0].index, lastm = first + (long)(p->n - 1) * (long)step;
    if (s->vhp_names) {
        char name[80];
        snprintf(name, sizeof name, "%s.png", c->ref_slice);
        int vhp;
        long ref = vp_stack_name_index(name, &vhp);
        if (!vhp) return vp_error_set(VP_ERR_ARG, "reference slice '%s' is not a VHP name (avfNNNNa)", c->ref_slice);
        /* VHP numbers grow towards the feet; k = 0 is the most inferior slice. */
        grid->origin_mm[2] = (double)(ref - lastm) * c->spacing_mm[2];
    } else {
        grid->origin_mm[2] = 0;
    }
    return VP_OK;
}

/* ---- registration: the shift of every slice, before any is segmented ---- */

/* Every frame present is registered, also between keyframes: neighbouring slices differ least,
 * which keeps the anatomy's share of each step small. Chunks of frames are read in parallel;
 * each frame's grey signal is phase-correlated with the previous frame's (the last one of a
 * chunk is kept for the next); vp_seg_register_chain turns the steps into shifts. sx/sy get the shift of output slice m (0 for missing ones). */
/* Refinement (one Jacobi sweep): every frame is registered again, now against the mean of its two
 * neighbours as registered so far; the anatomy of slice i is close to the mean of slices i-1 and
 * i+1, so its share of the estimate cancels to second order and the shift comes out absolute,
 * not as a chained step. cx/cy (per present frame) are updated in place after the sweep. */
#define REFINE_PASSES 2
static vp_status refine(const methods *M, const vp_stack *s, const plan *p, const int *seg, int ns, int *cx, int *cy)
{
    const frame_geom *g = &M->g;
    size_t np = (size_t)g->w * g->h;
    const int C = 2 * omp_get_max_threads();
    int *nx = malloc((size_t)ns * sizeof *nx), *ny = malloc((size_t)ns * sizeof *ny);
    float **sig = calloc((size_t)C + 2, sizeof *sig), **ref = calloc((size_t)C, sizeof *ref),
          **tmp = calloc((size_t)C, sizeof *tmp);
    uint8_t **rgb = calloc((size_t)C + 2, sizeof *rgb);
    vp_status st = (nx && ny && sig && ref && tmp && rgb) ? VP_OK : vp_error_set(VP_ERR_MEM, "registration: out of memory");
    for (int i = 0; !st && i < C + 2; i++)
        if (!(sig[i] = malloc(np * sizeof **sig)) || !(rgb[i] = malloc(3 * np)) ||
            (i < C && (!(ref[i] = malloc(np * sizeof **ref)) || !(tmp[i] = malloc(np * sizeof **tmp)))))
            st = vp_error_set(VP_ERR_MEM, "registration: out of memory");
    char msg[1024] = "";
    for (int i0 = 0; !st && i0 < ns; i0 += C) {
        int nc = ns - i0 < C ? ns - i0 : C;
        /* frames i0-1 .. i0+nc (those that exist) into sig[0 .. nc+1] */
        int lo = i0 - 1 < 0 ? 0 : i0 - 1, hi = i0 + nc >= ns ? ns - 1 : i0 + nc;
        vp_status bad = VP_OK;
#pragma omp parallel for schedule(dynamic, 1)
        for (int i = lo; i <= hi; i++) {
            int q = i - (i0 - 1);
            vp_status r = load_frame(M, s->files[p->file[seg[i]]].path, rgb[q]);
            if (!r) vp_seg_register_signal(rgb[q], g->w, g->h, sig[q]);
            if (r) {
#pragma omp critical(vp_seg_err)
                if (!bad) bad = r, snprintf(msg, sizeof msg, "%s", vp_error_message());
            }
        }
#pragma omp parallel for schedule(dynamic, 1)
        for (int q = 0; q < nc; q++) {
            int i = i0 + q, a = i > 0 ? i - 1 : i + 1, b = i < ns - 1 ? i + 1 : i - 1;
            if (bad) continue;
            float *rf = ref[q], *t = tmp[q];
            vp_seg_shift_float(sig[a - (i0 - 1)], g->w, g->h, cx[a], cy[a], rf);
            vp_seg_shift_float(sig[b - (i0 - 1)], g->w, g->h, cx[b], cy[b], t);
            for (size_t k = 0; k < np; k++) rf[k] = 0.5f * (rf[k] + t[k]);
            double dx = 0, dy = 0, resp = 0;
            vp_status r = vp_seg_phase_shift(rf, sig[q + 1], g->w, g->h, &dx, &dy, &resp);
            if (r) {
#pragma omp critical(vp_seg_err)
                if (!bad) bad = r, snprintf(msg, sizeof msg, "%s", vp_error_message());
            }
            /* a weak peak (featureless slice) keeps the estimate it had */
            nx[i] = resp >= VP_REGISTER_MIN_RESPONSE ? (int)lround(dx) : cx[i];
            ny[i] = resp >= VP_REGISTER_MIN_RESPONSE ? (int)lround(dy) : cy[i];
        }
        if (bad) st = vp_error_set(bad, "%s", msg);
    }
    if (!st) memcpy(cx, nx, (size_t)ns * sizeof *cx), memcpy(cy, ny, (size_t)ns * sizeof *cy);
    for (int i = 0; i < C + 2; i++) {
        if (sig) free(sig[i]);
        if (rgb) free(rgb[i]);
        if (i < C && ref) free(ref[i]);
        if (i < C && tmp) free(tmp[i]);
    }
    free(sig), free(rgb), free(ref), free(tmp), free(nx), free(ny);
    return st;
}

static vp_status register_stack(const methods *M, const vp_stack *s, const plan *p, int *sx, int *sy)
{
    const frame_geom *g = &M->g;
    size_t np = (size_t)g->w * g->h;
    int ns = 0;
    int *seg = malloc((size_t)p->n * sizeof *seg), *cx = malloc((size_t)p->n * sizeof *cx),
        *cy = malloc((size_t)p->n * sizeof *cy);
    double *stx = calloc((size_t)p->n, sizeof *stx), *sty = calloc((size_t)p->n, sizeof *sty),
           *rsp = calloc((size_t)p->n, sizeof *rsp);
    const int C = 2 * omp_get_max_threads();
    float **sig = calloc((size_t)C + 1, sizeof *sig);
    uint8_t **rgb = calloc((size_t)C, sizeof *rgb);
    vp_status st = (seg && stx && sty && rsp && cx && cy && sig && rgb) ? VP_OK : vp_error_set(VP_ERR_MEM, "registration: out of memory");
    for (int i = 0; !st && i <= C; i++)
        if (!(sig[i] = malloc(np * sizeof **sig)) || (i < C && !(rgb[i] = malloc(3 * np))))
            st = vp_error_set(VP_ERR_MEM, "registration: out of memory");
    for (int m = 0; m < p->n && seg; m++)
        if (p->file[m] >= 0) seg[ns++] = m;
    char msg[1024] = "";
    /* sig[0] holds the frame before the chunk; sig[1..C] the chunk's frames */
    for (int i0 = 0; !st && i0 < ns; i0 += C) {
        int nc = ns - i0 < C ? ns - i0 : C;
        vp_status bad = VP_OK;
#pragma omp parallel for schedule(dynamic, 1)
        for (int q = 0; q < nc; q++) {
            int i = i0 + q;
            vp_status r = load_frame(M, s->files[p->file[seg[i]]].path, rgb[q]);
            if (!r) vp_seg_register_signal(rgb[q], g->w, g->h, sig[q + 1]);
            if (r) {
#pragma omp critical(vp_seg_err)
                if (!bad) bad = r, snprintf(msg, sizeof msg, "%s", vp_error_message());
            }
        }
#pragma omp parallel for schedule(dynamic, 1)
        for (int q = 0; q < nc; q++) {
            int i = i0 + q;
            double dx = 0, dy = 0, resp = 0;
            vp_status r = bad || i == 0 ? VP_OK : vp_seg_phase_shift(sig[q], sig[q + 1], g->w, g->h, &dx, &dy, &resp);
            if (r) {
#pragma omp critical(vp_seg_err)
                if (!bad) bad = r, snprintf(msg, sizeof msg, "%s", vp_error_message());
            }
            stx[i] = dx, sty[i] = dy, rsp[i] = resp;
            vp_log_debug("registration: step %d: (%.2f, %.2f) px, response %.3f", i, dx, dy, resp);
        }
        if (bad) {
            st = vp_error_set(bad, "%s", msg);
            break;
        }
        float *t = sig[0];
        sig[0] = sig[nc], sig[nc] = t;
    }
    if (!st) vp_seg_register_chain(stx, sty, rsp, ns, M->c->register_window, cx, cy);
    for (int pass = 0; !st && pass < REFINE_PASSES && ns >= 3; pass++) st = refine(M, s, p, seg, ns, cx, cy);
    if (!st) {
        for (int m = 0; m < p->n; m++) sx[m] = sy[m] = 0;
        for (int i = 0; i < ns; i++) sx[seg[i]] = cx[i], sy[seg[i]] = cy[i];
    }
    for (int i = 0; sig && i <= C; i++) free(sig[i]);
    for (int i = 0; rgb && i < C; i++) free(rgb[i]);
    free(sig), free(rgb), free(seg), free(stx), free(sty), free(rsp), free(cx), free(cy);
    return st;
}

vp_status vp_segment_run(const vp_seg_config *c, const char *out_path, vp_seg_report *rep)
{
    memset(rep, 0, sizeof *rep);
#ifdef __GLIBC__
    /* Every frame allocates the same large buffers again (OpenCV temporaries included). Keeping
     * them in the heap instead of fresh mmap()s saves the page faults of touching new memory,
     * which on virtual machines cost more than the segmentation itself. */
    mallopt(M_MMAP_THRESHOLD, 256 << 20);
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
    double t0 = vp_time_now();
    if (c->step < 1 || c->downsample < 1 || c->keyframes < 1)
        return vp_error_set(VP_ERR_ARG, "segment: step, downsample and keyframes must be >= 1");
    vp_stack s;
    vp_status st = vp_stack_list(c->images, &s);
    if (st) return st;
    plan p = {0};
    methods M = {0};
    vp_classifier *clf = NULL;
    vp_polyset polys = {0};
    sink out = {0};
    vp_labels_init(&out.dense);
    uint16_t **buf = NULL;
    int *shx = NULL, *shy = NULL;
    int nb = 0;
    frame_geom *g = &M.g;
    int ch;
    if ((st = make_plan(c, &s, &p, &rep->gaps_filled))) goto done;
    if ((st = vp_image_probe(s.files[0].path, &g->W, &g->H, &ch))) goto done;
    g->cx = c->crop[2] ? c->crop[0] : 0, g->cy = c->crop[2] ? c->crop[1] : 0;
    g->cw = c->crop[2] ? c->crop[2] : g->W, g->ch = c->crop[2] ? c->crop[3] : g->H;
    if (g->cx < 0 || g->cy < 0 || g->cw <= 0 || g->ch <= 0 || g->cx + g->cw > g->W || g->cy + g->ch > g->H) {
        st = vp_error_set(VP_ERR_ARG, "--crop %d,%d,%d,%d: outside the %d x %d frames", g->cx, g->cy, g->cw, g->ch, g->W, g->H);
        goto done;
    }
    g->ds = c->downsample, g->w = g->cw / g->ds, g->h = g->ch / g->ds;
    if (g->w < 1 || g->h < 1) {
        st = vp_error_set(VP_ERR_ARG, "--downsample %d: larger than the frame", g->ds);
        goto done;
    }
    M.c = c;
    M.body_min_area_px = c->body_min_area_mm2 / (c->spacing_mm[0] * c->spacing_mm[1] * g->ds * g->ds);
    if ((st = train(c, &s, g, &clf))) goto done;
    M.clf = clf;
    if (c->polygons[0]) {
        if ((st = vp_polyset_read(c->polygons, &c->tissues, &polys))) goto done;
        sort_by_priority(&polys, &c->tissues);
        M.polys = &polys;
    }
    vp_grid grid;
    if ((st = geometry(c, &s, &p, g, &grid))) goto done;
    if (!(shx = calloc((size_t)p.n, sizeof *shx)) || !(shy = calloc((size_t)p.n, sizeof *shy))) {
        st = vp_error_set(VP_ERR_MEM, "segment: out of memory");
        goto done;
    }
    if (c->register_slices) {
        vp_seg_set_cv_threads(1);
        if ((st = register_stack(&M, &s, &p, shx, shy))) goto done;
        int big = 0, nreg = 0;
        for (int m = 0; m < p.n; m++) {
            if (!p.seg[m]) continue;
            nreg++;
            int a = abs(shx[m]) > abs(shy[m]) ? abs(shx[m]) : abs(shy[m]);
            big = a > big ? a : big;
            vp_log_debug("registration: %s shifted by (%d, %d) px", s.files[p.file[m]].path, shx[m], shy[m]);
        }
        vp_log_info("registration: %d slice(s) aligned, largest shift %d px", nreg, big);
    }
    int need3d = c->min_voxels3d > 0 || c->n_keep3d > 0;
    out.use_dense = need3d || vp_format_from_path(out_path) != VP_FMT_VDB;
    if (out.use_dense) {
        if ((st = vp_labels_alloc(&out.dense, &grid, 0))) goto done;
        if ((st = vp_tissue_table_copy(&out.dense.tissues, &c->tissues))) goto done;
    } else if ((st = vp_vdb_writer_open(&out.vdb, out_path, &grid, &c->tissues))) {
        goto done;
    }
    if (rep->gaps_filled) vp_log_warn("%s: %d missing slice(s) will be interpolated (--fill-gaps)", c->images, rep->gaps_filled);

    /* Batches of segmented slices; the interpolated runs between them follow each batch. */
    int nthreads = omp_get_max_threads();
    int B = 2 * nthreads;
    size_t np = (size_t)g->w * g->h;
    nb = p.n;
    buf = calloc((size_t)p.n, sizeof *buf); /* per output slice; only a window is allocated */
    if (!buf) {
        st = vp_error_set(VP_ERR_MEM, "segment: out of memory");
        goto done;
    }
    vp_seg_set_cv_threads(1);
    /* wall time per phase, logged with -v: segmenting, interpolating, handing to the output */
    double t_seg = 0, t_interp = 0, t_sink = 0, tp;
    vp_progress prog = vp_progress_start("segment", (size_t)p.n);
    int prev = -1, m0 = 0, done_slices = 0;
    int pend0 = 0, pend1 = -1; /* finished slices waiting for the output */
    int *todo = malloc((size_t)B * sizeof *todo);
    if (!todo) {
        st = vp_error_set(VP_ERR_MEM, "segment: out of memory");
        goto done;
    }
    while (!st && (m0 < p.n || pend0 <= pend1)) {
        int nt = 0, m = m0;
        for (; m < p.n && nt < B; m++)
            if (p.seg[m]) todo[nt++] = m;
        for (int i = 0; i < nt && !st; i++)
            if (!(buf[todo[i]] = malloc(np * sizeof **buf))) st = vp_error_set(VP_ERR_MEM, "segment: out of memory");
        vp_status bad = st, sbad = VP_OK;
        char msg[1024] = "", smsg[1024] = "";
        tp = vp_time_now();
        /* One thread hands the previous batch to the output (in slice order; the .vdb writer is
         * serial) while the others, and then it too, segment this batch. */
#pragma omp parallel
        {
#pragma omp single nowait
            {
                double t0 = vp_time_now();
                for (int q = pend0; !bad && !sbad && q <= pend1; q++) {
                    vp_status r = sink_slice(&out, p.reverse ? p.n - 1 - q : q, buf[q]);
                    if (r) sbad = r, snprintf(smsg, sizeof smsg, "%s", vp_error_message());
                }
                t_sink += vp_time_now() - t0;
            }
#pragma omp for schedule(dynamic, 1) nowait
            for (int i = 0; i < nt; i++) {
                if (bad) continue;
                vp_status r = segment_frame(&M, s.files[p.file[todo[i]]].path, shx[todo[i]], shy[todo[i]], buf[todo[i]]);
                if (r) {
#pragma omp critical(vp_seg_err)
                    if (!bad) bad = r, snprintf(msg, sizeof msg, "%s", vp_error_message());
                }
            }
        }
        if (bad && !st) st = vp_error_set(bad, "%s", msg);
        if (sbad && !st) st = vp_error_set(sbad, "%s", smsg);
        t_seg += vp_time_now() - tp, tp = vp_time_now();
        /* The slices handed over are done; the last one stays as the left end of the next run. */
        for (int q = pend0; !st && q <= pend1; q++) {
            if (p.seg[q]) rep->slices_segmented++;
            else rep->slices_interpolated++;
            done_slices++;
            if (q != prev) free(buf[q]), buf[q] = NULL;
        }
        pend0 = 0, pend1 = -1;
        vp_progress_step(&prog, (size_t)done_slices);
        if (st || !nt) break;
        /* Interpolated runs: between each segmented slice and the one before it. */
        int *left = malloc((size_t)nt * sizeof *left), runs = 0;
        if (!left) st = vp_error_set(VP_ERR_MEM, "segment: out of memory");
        for (int i = 0; !st && i < nt; i++) {
            left[i] = i ? todo[i - 1] : prev;
            runs += left[i] >= 0 && todo[i] - left[i] >= 2;
            for (int q = left[i] + 1; q < todo[i]; q++)
                if (!(buf[q] = malloc(np * sizeof **buf))) st = vp_error_set(VP_ERR_MEM, "segment: out of memory");
        }
        if (!st && runs) {
            bad = VP_OK;
#pragma omp parallel for schedule(dynamic, 1)
            for (int i = 0; i < nt; i++) {
                int a = left[i], b = todo[i];
                if (bad || a < 0 || b - a < 2) continue;
                vp_status r = vp_seg_interpolate(buf[a], buf[b], g->w, g->h, b - a - 1, &buf[a + 1]);
                if (r) {
#pragma omp critical(vp_seg_err)
                    if (!bad) bad = r, snprintf(msg, sizeof msg, "%s", vp_error_message());
                }
            }
            if (bad) st = vp_error_set(bad, "%s", msg);
        }
        free(left);
        t_interp += vp_time_now() - tp;
        /* Everything after the old left end up to the batch's last segmented slice goes to the
         * output with the next batch; the old left end has been handed over and is done. */
        if (prev >= 0) free(buf[prev]), buf[prev] = NULL;
        pend0 = prev + 1, pend1 = todo[nt - 1];
        prev = pend1;
        m0 = m;
    }
    free(todo);
    vp_progress_end(&prog);
    vp_log_debug("segment: %.2f s segmenting, %.2f s interpolating, %.2f s handing slices to the output (wall)", t_seg,
                 t_interp, t_sink);
    tp = vp_time_now();
    if (!st) {
        char prov[8192];
        snprintf(prov, sizeof prov,
                 "voxphantom segment: %s (%d file(s), step %d, downsample %d, keyframes every %d, %d interpolated, %d gap "
                 "slice(s) filled%s); %s%s%s; geometry %s",
                 c->images, s.n, c->step, c->downsample, c->keyframes, rep->slices_interpolated, rep->gaps_filled,
                 c->register_slices ? ", slices registered by phase correlation" : "",
                 clf ? "colour classifier" : "no classifier", c->body_mask ? " + VHP background removal" : "",
                 c->polygons[0] ? " + polygons" : "",
                 c->like[0] ? "from the reference volume" : c->has_origin ? "explicit origin" : "VHP-F (x/y origin at the image centre, z origin at the reference slice)");
        if (out.use_dense) {
            if (need3d) st = vp_seg_cleanup3d(&out.dense, c->min_voxels3d, c->keep3d, c->n_keep3d);
            if (!st) st = vp_labels_set_provenance(&out.dense, prov);
            if (!st) st = vp_labels_write(out_path, &out.dense);
        } else {
            vp_labels meta;
            vp_labels_init(&meta);
            st = vp_labels_set_provenance(&meta, prov);
            if (!st && c->ref_slice[0] && !c->has_origin && !c->like[0] && s.vhp_names) {
                double z0[3] = {0, 0, 0};
                st = vp_labels_set_landmark(&meta, c->ref_slice, z0);
            }
            if (!st) {
                st = vp_vdb_writer_close(out.vdb, &meta);
                out.vdb = NULL;
            }
            vp_labels_free(&meta);
        }
        vp_log_debug("segment: %.2f s writing %s (wall)", vp_time_now() - tp, out_path);
    }
done:
    if (out.vdb) vp_vdb_writer_abort(out.vdb);
    if (buf)
        for (int q = 0; q < nb; q++) free(buf[q]);
    free(buf);
    vp_labels_free(&out.dense);
    vp_polyset_free(&polys);
    vp_classifier_free(clf);
    if (!st && c->register_slices && (rep->shifts = malloc((size_t)3 * p.n * sizeof *rep->shifts)))
        for (int m = 0; m < p.n; m++)
            if (p.seg[m]) {
                int *t = rep->shifts + 3 * rep->n_shifts++;
                t[0] = p.reverse ? p.n - 1 - m : m, t[1] = shx[m], t[2] = shy[m];
            }
    free(shx), free(shy);
    free(p.file), free(p.seg);
    vp_stack_free(&s);
    rep->seconds = vp_time_now() - t0;
    return st;
}
