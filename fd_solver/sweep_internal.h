/* Internals of the sweep shared by sweep_run.c and sweep_output.c: the log of finished cases
 * (resume), the record of one case, the geometry of a resolution and scale, timers. */
#ifndef VP_SWEEP_INTERNAL_H
#define VP_SWEEP_INTERNAL_H

#include "vp_log.h"
#include "vp_sweep.h"

typedef struct {
    double t0;
} sweep_timer;
static inline void sweep_timer_start(sweep_timer *t) { t->t0 = vp_time_now(); }
static inline double sweep_timer_wall(const sweep_timer *t) { return vp_time_now() - t->t0; }

/* What one case cost. Work shared by several cases (a montage's domain and pads, a basis of
 * superposed cases) is charged to the first case that needed it. Wall seconds. */
typedef struct {
    int iterations;       /* CG iterations of the case's own solves (the basis's, shared) */
    int iterations_cold;  /* the same without the warm start (measure_cold), else -1 */
    int solves;
    double t_prepare;     /* domain and pads */
    double t_assembly;    /* conductivities and the operator's faces */
    double t_setup;       /* the multigrid hierarchy */
    double t_solve;       /* CG (without the cold re-solves of measure_cold) */
    double t_metrics;     /* superposition, power pass and metrics */
} sweep_case_stats;

typedef struct {
    char out[4096];       /* the sweep folder */
    const vp_sweep_spec *spec;
    const vp_sweep_opts *o;
    uint8_t *done;        /* per case: finished in this or an earlier run */
    size_t n_ok, n_failed;
    char first_error[256 + 2 + 512]; /* "case: message": a case name (vp_sweep_case, < 256) and a
                                         sweep_record message (< 512) whole */
    vp_progress prog;
    size_t n_done;
    int fields_written;   /* for fields_max */
} vp_sweep_log;

/* Opens out_dir for the sweep (new, or with o->resume the earlier one, whose finished cases are
 * marked done) and writes the spec's echo. */
vp_status sweep_log_open(vp_sweep_log *log, const vp_sweep_spec *spec, const vp_sweep_opts *o, const char *out_dir);
/* Writes sweep.json and sweep.csv from every case file and frees the log. */
vp_status sweep_log_close(vp_sweep_log *log);
/* Case q finished: its file (metrics of sol, or the error), its fields when the spec asks. */
void sweep_record(vp_sweep_log *log, const char *out_dir, const vp_sweep_spec *spec, const vp_labels *v, size_t q,
                  const char *name, const vp_solution *sol, const sweep_case_stats *cst, const char *error,
                  const vp_sweep_opts *o);
/* The label volume of a resolution (res_mm, 0: the input's) and a body scale (voxels and
 * landmarks scaled about the origin, pads keep their size): *g is v itself when neither changes
 * (then g->labels == v->labels and the caller must not free it). */
vp_status sweep_geometry(const vp_labels *v, const vp_sweep_opts *o, double res_mm, double scale, vp_labels *g);

#endif
