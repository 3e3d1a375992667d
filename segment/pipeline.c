/* The streaming segmentation pipeline: plans the output slices of a stack (slice step, gaps,
 * keyframes), registers the stack when asked, segments batches of slices in parallel (OpenMP),
 * interpolates between keyframes and hands every finished slice to the .vdb streaming writer
 * (or a dense volume for other formats), so memory holds a batch of frames plus the output
 * grid, not the stack. */
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "seg_internal.h"
#include "vp_cleanup3d.h"
#include "vp_labels_io.h"
#include "vp_log.h"
#include "vp_seg2d.h"
#include "vp_vdb.h"

void vp_seg_config_init(vp_seg_config *c)
{
    memset(c, 0, sizeof *c);
    c->step = 1, c->downsample = 1, c->keyframes = 1;
    c->spacing_mm[0] = c->spacing_mm[1] = c->spacing_mm[2] = 0.33;
    snprintf(c->ref_slice, sizeof c->ref_slice, "avf1152a");
    c->body_min_area_mm2 = 300;
    c->context_mm = 0;
    c->depth_prior = 1;
    c->register_window = 0;
    c->interpolation = VP_SEG_INTERP_GUIDED;
    vp_tissue_table_init(&c->tissues);
}

int vp_seg_interp_parse(const char *name, vp_seg_interp *m)
{
    if (strcmp(name, "guided") == 0) *m = VP_SEG_INTERP_GUIDED;
    else if (strcmp(name, "nested") == 0) *m = VP_SEG_INTERP_NESTED;
    else if (strcmp(name, "per-tissue") == 0) *m = VP_SEG_INTERP_PER_TISSUE;
    else return -1;
    return 0;
}

void vp_seg_config_free(vp_seg_config *c) { vp_tissue_table_free(&c->tissues); }

void vp_seg_report_free(vp_seg_report *r)
{
    free(r->shifts);
    r->shifts = NULL, r->n_shifts = 0;
}

/* ---- output sink: streaming .vdb or a dense volume ---- */

typedef struct {
    vp_vdb_writer *vdb;
    vp_labels dense;
    int use_dense, need3d;
} sink;

static vp_status sink_slice(sink *s, int k, const uint16_t *lab)
{
    if (!s->use_dense) return vp_vdb_writer_slice(s->vdb, k, lab, NULL);
    size_t n = (size_t)s->dense.grid.nx * s->dense.grid.ny;
    memcpy(s->dense.labels + n * k, lab, n * sizeof *lab);
    return VP_OK;
}

/* ---- the state of one run ---- */

typedef struct {
    const vp_seg_config *c;
    vp_seg_report *rep;
    vp_stack s;
    vp_seg_plan p;
    vp_seg_methods M;
    vp_classifier *clf;
    vp_polyset polys;
    vp_grid grid;
    int *shx, *shy; /* whole-pixel shift of every output slice (registration) */
    sink out;
    uint16_t **buf; /* per output slice; only a window of slices is allocated at a time */
    double t_seg, t_interp, t_sink; /* wall time per phase, logged with -v */
    char msg[1024];
} run_state;

/* The first error of a parallel loop (its message kept; the loop's other iterations skip). */
static void keep_error(run_state *R, vp_status *bad, vp_status r)
{
    if (!r) return;
#pragma omp critical(vp_seg_err)
    if (!*bad) *bad = r, snprintf(R->msg, sizeof R->msg, "%s", vp_error_message());
}

/* Stack, plan, frame geometry, classifier, polygons and the output grid. */
static vp_status run_setup(run_state *R)
{
    const vp_seg_config *c = R->c;
    vp_status st;
    if ((st = vp_stack_list(c->images, &R->s))) return st;
    if ((st = vp_seg_plan_make(c, &R->s, &R->p, &R->rep->gaps_filled))) return st;
    if ((st = vp_seg_geom_setup(c, R->s.files[0].path, &R->M.g))) return st;
    if ((st = vp_seg_plan_grid(c, &R->s, &R->p, &R->M.g, &R->grid))) return st;
    R->M.c = c;
    /* in the output's pixels: --like may give another spacing than --spacing */
    R->M.pixel_mm = 0.5 * (R->grid.spacing_mm[0] + R->grid.spacing_mm[1]);
    R->M.body_min_area_px = c->body_min_area_mm2 / (R->grid.spacing_mm[0] * R->grid.spacing_mm[1]);
    if ((st = vp_seg_train_classifier(c, &R->s, &R->M, &R->clf))) return st;
    R->M.clf = R->clf;
    if (c->polygons[0]) {
        if ((st = vp_polyset_read(c->polygons, &c->tissues, &R->polys))) return st;
        vp_seg_polys_sort(&R->polys, &c->tissues);
        R->M.polys = &R->polys;
    }
    const size_t n = (size_t)R->p.n;
    R->shx = calloc(n, sizeof *R->shx), R->shy = calloc(n, sizeof *R->shy), R->buf = calloc(n, sizeof *R->buf);
    if (!R->shx || !R->shy || !R->buf) return vp_error_set(VP_ERR_MEM, "segment: out of memory");
    return VP_OK;
}

static vp_status run_register(run_state *R)
{
    vp_seg_set_cv_threads(1);
    vp_status st = vp_seg_register_stack(&R->M, &R->s, &R->p, R->shx, R->shy);
    if (st) return st;
    int big = 0, nreg = 0, moved = 0;
    for (int m = 0; m < R->p.n; m++) {
        if (!R->p.seg[m]) continue;
        int a = abs(R->shx[m]) > abs(R->shy[m]) ? abs(R->shx[m]) : abs(R->shy[m]);
        nreg++, moved += a > 0;
        big = a > big ? a : big;
        vp_log_debug("registration: %s shifted by (%d, %d) px", R->s.files[R->p.file[m]].path, R->shx[m], R->shy[m]);
    }
    vp_log_info("registration: %d of %d slice(s) shifted, largest shift %d px", moved, nreg, big);
    return VP_OK;
}

/* The .vdb streaming writer, or a dense volume (other formats, 3D clean-up). */
static vp_status sink_open(run_state *R, const char *out_path)
{
    const vp_seg_config *c = R->c;
    sink *o = &R->out;
    o->need3d = c->min_voxels3d > 0 || c->n_keep3d > 0;
    o->use_dense = o->need3d || vp_format_from_path(out_path) != VP_FMT_VDB;
    if (!o->use_dense) return vp_vdb_writer_open(&o->vdb, out_path, &R->grid, &c->tissues);
    vp_status st = vp_labels_alloc(&o->dense, &R->grid, 0);
    return st ? st : vp_tissue_table_copy(&o->dense.tissues, &c->tissues);
}

/* Segments the slices todo[0 .. nt) while one thread hands the finished slices pend0 .. pend1
 * to the output (in slice order; the .vdb writer is serial) and then segments too. */
static vp_status segment_batch(run_state *R, const int *todo, int nt, int pend0, int pend1)
{
    const vp_seg_plan *p = &R->p;
    const size_t np = (size_t)R->M.g.w * R->M.g.h;
    for (int i = 0; i < nt; i++)
        if (!(R->buf[todo[i]] = malloc(np * sizeof **R->buf))) return vp_error_set(VP_ERR_MEM, "segment: out of memory");
    vp_status bad = VP_OK, sbad = VP_OK;
    char smsg[1024] = "";
    double tp = vp_time_now();
#pragma omp parallel
    {
#pragma omp single nowait
        {
            double t0 = vp_time_now();
            for (int q = pend0; !bad && !sbad && q <= pend1; q++) {
                vp_status r = sink_slice(&R->out, p->reverse ? p->n - 1 - q : q, R->buf[q]);
                if (r) sbad = r, snprintf(smsg, sizeof smsg, "%s", vp_error_message());
            }
            R->t_sink += vp_time_now() - t0;
        }
        /* dynamic: a thread that a busy machine starves holds up one slice, not a share */
#pragma omp for schedule(dynamic, 1) nowait
        for (int i = 0; i < nt; i++) {
            if (bad) continue;
            int m = todo[i];
            keep_error(R, &bad, vp_seg_frame_segment(&R->M, R->s.files[p->file[m]].path, R->shx[m], R->shy[m], NULL, R->buf[m]));
        }
    }
    R->t_seg += vp_time_now() - tp;
    if (bad) return vp_error_set(bad, "%s", R->msg);
    if (sbad) return vp_error_set(sbad, "%s", smsg);
    return VP_OK;
}

/* The slices between keyframes a and b: shape-based interpolation; guided, each slice's own
 * photograph is then classified with the interpolation as its prior (a missing frame keeps
 * the interpolation). */
static vp_status interpolate_run(run_state *R, int a, int b)
{
    const vp_seg_geom *g = &R->M.g;
    const vp_seg_interp m = R->c->interpolation;
    vp_status st = vp_seg_interpolate(R->buf[a], R->buf[b], g->w, g->h, b - a - 1,
                                      m == VP_SEG_INTERP_PER_TISSUE ? m : VP_SEG_INTERP_NESTED, &R->buf[a + 1]);
    for (int q = a + 1; !st && m == VP_SEG_INTERP_GUIDED && R->clf && q < b; q++) {
        int f = R->p.file[q];
        if (f >= 0) st = vp_seg_frame_segment(&R->M, R->s.files[f].path, R->shx[q], R->shy[q], R->buf[q], R->buf[q]);
    }
    return st;
}

/* The interpolated runs between each segmented slice of the batch and the one before it. */
static vp_status interpolate_runs(run_state *R, const int *todo, int nt, int prev)
{
    const vp_seg_geom *g = &R->M.g;
    const size_t np = (size_t)g->w * g->h;
    double tp = vp_time_now();
    int runs = 0;
    for (int i = 0; i < nt; i++) {
        int a = i ? todo[i - 1] : prev;
        runs += a >= 0 && todo[i] - a >= 2;
        for (int q = a + 1; q < todo[i]; q++)
            if (!(R->buf[q] = malloc(np * sizeof **R->buf))) return vp_error_set(VP_ERR_MEM, "segment: out of memory");
    }
    vp_status bad = VP_OK;
    if (runs) {
#pragma omp parallel for schedule(dynamic, 1)
        for (int i = 0; i < nt; i++) {
            int a = i ? todo[i - 1] : prev, b = todo[i];
            if (bad || a < 0 || b - a < 2) continue;
            keep_error(R, &bad, interpolate_run(R, a, b));
        }
    }
    R->t_interp += vp_time_now() - tp;
    return bad ? vp_error_set(bad, "%s", R->msg) : VP_OK;
}

/* Every output slice, batch after batch: 2 x threads segmented slices are segmented in
 * parallel, the interpolated runs between them follow, and all of it goes to the output with
 * the next batch (the batch's last slice stays as the left end of the next run). */
static vp_status run_slices(run_state *R)
{
    const vp_seg_plan *p = &R->p;
    const int B = 2 * omp_get_max_threads();
    int *todo = malloc((size_t)B * sizeof *todo);
    if (!todo) return vp_error_set(VP_ERR_MEM, "segment: out of memory");
    vp_seg_set_cv_threads(1);
    vp_progress prog = vp_progress_start("segment", (size_t)p->n);
    int prev = -1, m0 = 0, done = 0;
    int pend0 = 0, pend1 = -1; /* finished slices waiting for the output */
    vp_status st = VP_OK;
    while (!st && (m0 < p->n || pend0 <= pend1)) {
        int nt = 0, m = m0;
        for (; m < p->n && nt < B; m++)
            if (p->seg[m]) todo[nt++] = m;
        st = segment_batch(R, todo, nt, pend0, pend1);
        /* the slices handed over are done; the last one stays as the left end of the next run */
        for (int q = pend0; !st && q <= pend1; q++) {
            if (p->seg[q]) R->rep->slices_segmented++;
            else R->rep->slices_interpolated++;
            done++;
            if (q != prev) free(R->buf[q]), R->buf[q] = NULL;
        }
        vp_progress_step(&prog, (size_t)done);
        if (st || !nt) break;
        st = interpolate_runs(R, todo, nt, prev);
        if (prev >= 0) free(R->buf[prev]), R->buf[prev] = NULL;
        pend0 = prev + 1, pend1 = todo[nt - 1];
        prev = pend1;
        m0 = m;
    }
    free(todo);
    vp_progress_end(&prog);
    vp_log_debug("segment: %.2f s segmenting, %.2f s interpolating, %.2f s handing slices to the output (wall)",
                 R->t_seg, R->t_interp, R->t_sink);
    return st;
}

/* Provenance, the 3D clean-up of a dense volume, and writing the output (atomically). */
static vp_status run_finish(run_state *R, const char *out_path)
{
    const vp_seg_config *c = R->c;
    double tp = vp_time_now();
    char prov[8192];
    snprintf(prov, sizeof prov,
             "voxphantom segment: %s (%d file(s), step %d, downsample %d, keyframes every %d, %d interpolated (%s), %d "
             "gap slice(s) filled%s); %s%s%s; geometry %s",
             c->images, R->s.n, c->step, c->downsample, c->keyframes, R->rep->slices_interpolated,
             c->interpolation == VP_SEG_INTERP_PER_TISSUE ? "per tissue"
             : c->interpolation == VP_SEG_INTERP_NESTED || !R->clf ? "nested boundaries"
                                                                  : "nested boundaries, guided by each photograph", R->rep->gaps_filled,
             c->register_slices ? ", slices registered by phase correlation" : "",
             R->clf ? "colour classifier" : "no classifier", c->body_mask ? " + VHP background removal" : "",
             c->polygons[0] ? " + polygons" : "",
             c->like[0]        ? "from the reference volume"
             : c->has_origin ? "explicit origin"
                             : "VHP-F (x/y origin at the image centre, z origin at the reference slice)");
    vp_status st;
    sink *o = &R->out;
    if (o->use_dense) {
        st = o->need3d ? vp_seg_cleanup3d(&o->dense, c->min_voxels3d, c->keep3d, c->n_keep3d) : VP_OK;
        if (!st) st = vp_labels_set_provenance(&o->dense, prov);
        if (!st) st = vp_labels_write(out_path, &o->dense);
    } else {
        vp_labels meta;
        vp_labels_init(&meta);
        st = vp_labels_set_provenance(&meta, prov);
        if (!st && c->ref_slice[0] && !c->has_origin && !c->like[0] && R->s.vhp_names) {
            double z0[3] = {0, 0, 0};
            st = vp_labels_set_landmark(&meta, c->ref_slice, z0);
        }
        if (!st) st = vp_vdb_writer_close(o->vdb, &meta);
        o->vdb = NULL;
        vp_labels_free(&meta);
    }
    vp_log_debug("segment: %.2f s writing %s (wall)", vp_time_now() - tp, out_path);
    return st;
}

/* The shifts applied, one (z index, dx, dy) per segmented slice. */
static void report_shifts(run_state *R)
{
    const vp_seg_plan *p = &R->p;
    vp_seg_report *rep = R->rep;
    if (!(rep->shifts = malloc((size_t)3 * p->n * sizeof *rep->shifts))) return;
    for (int m = 0; m < p->n; m++)
        if (p->seg[m]) {
            int *t = rep->shifts + 3 * rep->n_shifts++;
            t[0] = p->reverse ? p->n - 1 - m : m, t[1] = R->shx[m], t[2] = R->shy[m];
        }
}

static void run_free(run_state *R)
{
    if (R->out.vdb) vp_vdb_writer_abort(R->out.vdb);
    for (int q = 0; R->buf && q < R->p.n; q++) free(R->buf[q]);
    free(R->buf);
    vp_labels_free(&R->out.dense);
    vp_polyset_free(&R->polys);
    vp_classifier_free(R->clf);
    free(R->shx), free(R->shy);
    vp_seg_plan_free(&R->p);
    vp_stack_free(&R->s);
}

vp_status vp_segment_run(const vp_seg_config *c, const char *out_path, vp_seg_report *rep)
{
    memset(rep, 0, sizeof *rep);
    double t0 = vp_time_now();
    if (c->step < 1 || c->downsample < 1 || c->keyframes < 1)
        return vp_error_set(VP_ERR_ARG, "segment: step, downsample and keyframes must be >= 1");
    static const run_state zero;
    run_state R = zero;
    R.c = c, R.rep = rep;
    vp_labels_init(&R.out.dense);
    vp_status st = run_setup(&R);
    if (!st && c->register_slices) st = run_register(&R);
    if (!st) st = sink_open(&R, out_path);
    if (!st && rep->gaps_filled)
        vp_log_warn("%s: %d missing slice(s) will be interpolated (--fill-gaps)", c->images, rep->gaps_filled);
    if (!st) st = run_slices(&R);
    if (!st) st = run_finish(&R, out_path);
    if (!st && c->register_slices) report_shifts(&R);
    run_free(&R);
    rep->seconds = vp_time_now() - t0;
    return st;
}
