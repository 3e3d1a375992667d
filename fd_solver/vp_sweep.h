/* tDCS sweeps: the cross product of axes (montages, conductivity variants, body scaling,
 * resolution) solved case by case with the work shared where cases share it: the geometry of a
 * resolution and scale, the pads of a montage (of every montage, by superposition of basis solves
 * with current electrodes), the operator until conductivities change, each solve started from the
 * nearest finished case. Results: one row per case in sweep.csv and sweep.json, a file per
 * finished case (an interrupted sweep resumes without redoing them), fields for the cases asked.
 * The spec format is docs/sweep.md. */
#ifndef VP_SWEEP_H
#define VP_SWEEP_H

#include "vp_solve.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VP_SWEEP_MAX_AXES 8
#define VP_SWEEP_MAX_SET 64

typedef struct {
    char name[VP_NAME_MAX];
    vp_solve_config el;       /* electrodes (names, positions, currents, pads) and a file's "bc" */
} vp_sweep_montage;

typedef struct {
    char tissue[VP_NAME_MAX];
    int factor;               /* 0: value is S/m; 1: value multiplies the conductivity so far */
    double value;
} vp_sweep_set;

typedef struct {
    char name[VP_NAME_MAX];
    int n_set;
    vp_sweep_set set[VP_SWEEP_MAX_SET];
    int n_homog;              /* tissues replaced by their volume-weighted mean conductivity */
    char homog[16][VP_NAME_MAX];
} vp_sweep_sigma;

typedef enum { VP_AXIS_MONTAGE, VP_AXIS_SIGMA, VP_AXIS_SCALE, VP_AXIS_RES } vp_axis_kind;

typedef struct {
    char name[VP_NAME_MAX];
    vp_axis_kind kind;
    int n;                    /* values */
    vp_sweep_montage *montage;
    vp_sweep_sigma *sigma;
    double *num;              /* scale factors, or resolutions (mm) */
} vp_sweep_axis;

typedef struct {
    char path[4096];          /* the spec file, for messages */
    int n_axis;
    vp_sweep_axis axis[VP_SWEEP_MAX_AXES];
    vp_solve_config base;     /* bc, faces, tolerances, pad conductivity (no electrodes) */
    int superposition;        /* current BC: all montages on one set of pads, by superposition */
    double current_A;         /* of anode/cathode montages */
    vp_pad_spec pad;          /* pads not specified by a montage */
    int n_fields;             /* cases whose fields are written, by name */
    char (*fields)[256];
    int fields_max;           /* or the first fields_max cases (0: none) */
    unsigned field_bits;      /* VP_OUT_* of those cases (default magE,phi) */
    int png;                  /* their figures too */
    int measure_cold;         /* also solve each warm-started case from zero, to count the iterations saved */
    size_t n_cases;           /* the cross product */
} vp_sweep_spec;

/* Reads and checks a spec: unknown keys, axes, tissue names (against `tissues`, the volume's
 * table), a product of zero cases and duplicate case names are errors naming the file. */
vp_status vp_sweep_spec_read(const char *path, const vp_tissue_table *tissues, vp_sweep_spec *spec);
void vp_sweep_spec_free(vp_sweep_spec *spec);
/* Case q (0 <= q < n_cases) as axis value indices (idx[a]) and its name (values joined by '/'). */
void vp_sweep_case(const vp_sweep_spec *spec, size_t q, int idx[VP_SWEEP_MAX_AXES], char name[256]);

typedef struct {
    int resume;               /* keep the finished cases of an earlier run into the same folder */
    int progress;             /* a progress line on the terminal */
    const char *labels_path;  /* for results and messages */
    /* the volume at another resolution (the resolution axis): the caller's way to make it (a
     * built-in phantom made anew, a label file resampled); NULL refuses resolution axes */
    vp_status (*labels_at)(void *ctx, double res_mm, vp_labels *out);
    void *labels_ctx;
} vp_sweep_opts;

/* Runs the sweep on v into folder out_dir (sweep.json, sweep.csv, cases/, fields/). A failing
 * case is recorded with its message and the sweep goes on; the status is an error only when the
 * sweep itself cannot go on (or every case failed). */
vp_status vp_sweep_run(const vp_labels *v, const vp_sweep_spec *spec, const vp_sweep_opts *o, const char *out_dir);

#ifdef __cplusplus
}
#endif
#endif
