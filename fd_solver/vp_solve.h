/* tDCS current flow on a label volume: electrodes and montages, boundary conditions, the solve
 * (through vp_fd_system.h), fields at voxel centres, region and tissue metrics, exact voltage
 * responses (Eq. 5.2 of the study) and the output folder of `voxphantom solve`.
 * SI units inside (m, S/m, A, V); positions and pad sizes in mm. See docs/solver.md,
 * "Electrodes, outputs and sensitivities". */
#ifndef VP_SOLVE_H
#define VP_SOLVE_H

#include "vp_api.h"

#include <stddef.h>
#include <stdint.h>

#include "vp_electrode.h"
#include "vp_error.h"
#include "vp_fd_system.h"
#include "vp_labels.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    VP_BC_VOLTAGE = 0, /* fixed voltage on each pad's outer face, scaled to the currents */
    VP_BC_CURRENT = 1  /* uniform normal current density over the electrode face (Neumann) */
} vp_bc_kind;

typedef struct {
    char name[VP_NAME_MAX];  /* "anode", "cathode" or the montage's name */
    char position[128];      /* as given: 10-20 name, landmark or "x,y,z" mm */
    double current_A;        /* into the body (+) or out of it (-); currents sum to zero */
    vp_pad_spec pad;
} vp_electrode_spec;

/* The face scheme of `voxphantom solve` unless --faces says otherwise (docs/validation.md has
 * the sphere errors of both). */
#define VP_FACES_DEFAULT VP_FACES_SUBVOXEL
#define VP_FACES_DEFAULT_NAME "subvoxel"

typedef enum {
    VP_BACKEND_NATIVE = 0, /* multigrid-preconditioned CG (vp_fd_solve_x) */
    VP_BACKEND_PETSC = 1   /* PETSc's KSP over MPI ranks (vp_petsc.h; after vp_petsc_init) */
} vp_solve_backend;

/* Where a label volume can be read box by box (the PETSc backend on several ranks, which reads
 * each rank's sub-box): read(ctx, lo, hi, out) reads the cells lo .. hi (inclusive) of the
 * volume's grid into out, a volume of its own with origin at cell lo and the whole volume's
 * tables; with a geometry, lo is a multiple of 8 (VP_LS_DIM) on every axis. scan(ctx, out): one
 * streamed pass over the volume's labels (io/vp_labels_scan.h: the body's box and mask), from
 * which rank 0 places the domain. */
struct vp_labels_scan;
typedef struct {
    vp_status (*read)(void *ctx, const int lo[3], const int hi[3], vp_labels *out);
    vp_status (*scan)(void *ctx, struct vp_labels_scan *out);
    void *ctx;
} vp_labels_source;

typedef struct {
    vp_electrode_spec *el;
    int n_el;
    vp_solve_backend backend;
    vp_bc_kind bc;
    int bc_given;              /* the user chose bc (--bc): a montage file's "bc" must agree */
    double pad_sigma;          /* S/m; < 0: the tissue table's saline row, else 2 */
    vp_face_scheme faces;
    vp_fd_solve_opts solve;
    int check_sensitivity;     /* also re-solve with each conductivity +20% */
    const vp_labels_source *source; /* NULL: the volume given to vp_solve_run is whole on every
                                  rank. Else, with the PETSc backend on several ranks, it is its
                                  tables and grid spacing only, as a box read gives them, on every
                                  rank: rank 0 places the domain and the pads from the source's
                                  pass and boxes, and every rank reads its boxes from here
                                  (solve_part.c, solve_part_place.c) */
} vp_solve_config;

VP_API void vp_solve_config_default(vp_solve_config *c);
/* Default electrode: 50 x 50 mm rectangle, 3 mm thick, angle 0. */
VP_API void vp_electrode_spec_default(vp_electrode_spec *e);

/* Parses "skin=0.25,csf=1.79" and applies it to t (names case-insensitive); NaN, negative or
 * unknown names are errors. */
VP_API vp_status vp_sigma_overrides_apply(vp_tissue_table *t, const char *spec);
/* Parses a montage file (JSON, see docs/solver.md): {"bc": "voltage"|"current", "electrodes":
 * [{"name", "position", "current" (A or "2mA"), "shape", "size", "thickness", "angle"}]}; the
 * pad fields default to *pad_default. Appends to c->el (freed by vp_solve_config_free). */
VP_API vp_status vp_montage_read(const char *path, const vp_pad_spec *pad_default, vp_solve_config *c);
/* "50x50" or "10" (disc diameter) into spec->size_mm. */
VP_API vp_status vp_pad_size_parse(const char *s, vp_pad_spec *spec);
/* Checks the currents: finite, not all zero, summing to zero (relative 1e-9). */
VP_API vp_status vp_montage_check(const vp_solve_config *c);
VP_API void vp_solve_config_free(vp_solve_config *c);

typedef struct {
    char name[VP_NAME_MAX];
    uint16_t id;
    double sigma;        /* S/m as solved */
    size_t n_cells;
    double volume_m3;
    double jz_avg, jxy_avg; /* Eq. 5.1, A/m^2 */
    double e_mean, j_mean;  /* mean |E| (V/m), mean |J| (A/m^2) */
    double power_W;         /* dissipated in the tissue (faces split half and half) */
    double S, S_fd;         /* voltage response Eq. 5.2: exact; by re-solving (+20%), NAN if not done */
} vp_metric_row;

typedef struct {
    vp_metric_row *tissue;
    int n_tissue;
    vp_metric_row *region;
    int n_region;
    int have_gm;
    size_t gm_cells;
    double gm_p95, gm_p99, gm_p999;       /* |E| percentiles in grey matter (V/m) */
    double gm_focal50_m3, gm_focal75_m3;  /* volume with |E| >= 50% / 75% of the 99.9th percentile */
} vp_metrics;

/* The outer half cell of an electrode face on the body (no pad cells): the tissues the
 * segment from the face's cell centre outward crosses up to the body's true surface, from the
 * sub-voxel geometry, each with its length in cell widths along the face's axis; in series they
 * are the half cell's resistance, as the tissue pieces of an inner face are (vp_face_geom.h). */
typedef struct {
    uint8_t n;                           /* pieces; 0: the cell's tissue over half a cell */
    vp_geom_piece p[VP_GEOM_MAX_PIECES];
} vp_half_cell;

typedef struct {
    vp_electrode_spec spec;
    double position_mm[3]; /* resolved, before projection onto the skin */
    vp_pad pad;
    size_t *outer_x;       /* storage index (vp_fd_system_index) of each outer face's cell */
    uint16_t *outer_id;    /* tissue id of each outer face's cell (pads included): the faces'
                              conductances without the domain's labels */
    vp_half_cell *outer_half; /* per outer face, or NULL: its half cell from the geometry where
                              the face lies on the body (vp_electrode_outer_geometry) */
    double voltage_V;      /* electrode potential (for --bc current: the face-area-weighted mean
                              of the potential on its faces, outer half cells included) */
} vp_electrode_state;

typedef struct {
    double t_domain, t_pads, t_assembly, t_setup, t_solve, t_fields, t_metrics, t_sensitivity;
} vp_solve_times;

typedef struct vp_kept_fields vp_kept_fields;
typedef struct {
    vp_domain dom;
    vp_tissue_table tissues;  /* as solved (overrides applied, saline row for the pads) */
    float *sigma_of_id;       /* 65536 entries, S/m */
    vp_fd_system *sys;
    double *phi;              /* V in the system's storage order (vp_fd_system_size entries); NAN
                                 outside the solve: vp_solution_phi reads it by domain cell */
    vp_electrode_state *el;
    int n_el;
    vp_bc_kind bc;
    vp_face_scheme faces;
    const vp_geometry *geo;   /* the volume's sub-voxel geometry the faces came from, or NULL
                                 (borrowed from the label volume during vp_solve_run) */
    struct vp_face_cache *face_cache; /* geo's face compositions on dom, made by the first
                                 assembly (fd_solver/vp_face_geom.h), or NULL */
    struct vp_face_links *links; /* EXPERIMENT */
    uint64_t *link_faces;     /* the keys of the faces round the links (vp_face_geom.linked) in the
                                 cells of the domain the power pass reads (vp_solve_domain_view),
                                 where no face cache holds them (the PETSc backend's output
                                 system), or NULL */
    size_t n_link_faces;
    struct vp_face_layer *layers; /* the layer candidates of the domain's faces (vp_face_geom.layers),
                                 made with the face cache, or NULL */
    size_t n_layers;
    double I_in;              /* sum of the positive currents (A) */
    double V0, impedance, power_W;
    double J_in;              /* I_in / anode pad area (A/m^2) */
    vp_fd_stats stats;        /* of the last solve; iterations summed over solves */
    int n_solves;
    int sens_solves, sens_iterations; /* of the --check-sensitivity re-solves, kept apart */
    size_t n_floating;
    int n_floating_parts;
    vp_metrics metrics;
    vp_solve_times times;
    vp_solve_times cpu;       /* the same stages in process CPU seconds (all threads) */
    struct vp_solve_part *part; /* with cfg.source on several ranks: what rank 0 placed and this
                                 rank's box of the domain (fd_solver/solve_part.h); while it holds
                                 the box, dom.labels is NULL; else NULL */
    vp_kept_fields *kept;     /* vp_solve_output_prepare: |E| of the metrics pass for the writer, or NULL */
    vp_geometry *release_geometry; /* NULL, or geo itself, set after vp_solve_prepare by a caller that
                                 reads nothing of it afterwards and assembles once (no sensitivity
                                 re-solves): its values are freed as soon as the face cache holds
                                 every face (vp_geometry_release_values), for the system and solver */
} vp_solution;

/* Runs the whole solve on v with conductivities from v->tissues (after the caller's overrides):
 * domain, pads, system, boundary conditions, superposition, scaling to the currents, fields,
 * metrics and sensitivities. On failure sol is freed and the message set. */
VP_API vp_status vp_solve_run(const vp_labels *v, const vp_solve_config *c, vp_solution *sol);
/* The part of vp_solve_run after vp_solve_prepare: the solve, fields, metrics and
 * sensitivities; frees sol on failure. Between the two a caller may check what depends on the
 * domain and pads (vp_solve_output_prepare), so that a doomed run fails before its solve. */
VP_API vp_status vp_solve_run_prepared(const vp_labels *v, const vp_solve_config *c, vp_solution *sol);
VP_API void vp_solution_free(vp_solution *sol);

/* The stages of vp_solve_run, for callers that share work between solves (sweep, leadfield):
 *   prepare:  conductivity table, positions, the domain and a pad for every electrode of c;
 *   assemble: the system for sol->sigma_of_id (again after a change of conductivities: with a
 *             geometry only the face conductances are recomputed, the cells and pads stay);
 *   currents: the solve of the currents in sol->el[e].spec.current_A (x0: a guess for the first
 *             solve in storage order, e.g. the previous case's potential, or NULL);
 *   finish:   power, exact responses and metrics.
 * vp_solve_set_potential puts a potential made by superposition of current-electrode solves
 * (storage order) in place, with the electrode voltages, V0 and J_in of sol->el's currents. On
 * failure the stages leave sol for vp_solution_free. */
VP_API vp_status vp_solve_prepare(const vp_labels *v, const vp_solve_config *c, vp_solution *sol);
/* vp_solve_prepare for a caller that frees v's voxels next (vp_labels_free_voxels): the domain
 * may take v->labels and v->regions and crop them in place (they become NULL), so that no
 * second copy of the cells is made (vp_domain_build_taking). */
VP_API vp_status vp_solve_prepare_taking(vp_labels *v, const vp_solve_config *c, vp_solution *sol);
VP_API vp_status vp_solve_assemble(vp_solution *sol);
VP_API vp_status vp_solve_currents(vp_solution *sol, const vp_solve_config *c, const double *x0);
VP_API vp_status vp_solve_set_potential(vp_solution *sol, const double *phi);
VP_API vp_status vp_solve_finish(vp_solution *sol, const vp_labels *v);
/* The electrode voltages V[e] (reference at 0) of sol->el's currents into sol, with I_in, J_in
 * (over the anodes' nominal area), V0 = sum_e I_e V_e / I_in and the impedance. */
VP_API void vp_solution_set_voltages(vp_solution *sol, const double *V);

/* Potential (V) of domain cell `cell`; NAN outside the solve. */
VP_API double vp_solution_phi(const vp_solution *sol, size_t cell);

/* Fields at voxel centres, computed row by row when asked (fd_solver/fields.c): no field is
 * stored, so a solution costs its potential, not three vector fields over the box. */
typedef struct vp_field_rows vp_field_rows;
VP_API vp_status vp_field_rows_init(const vp_solution *sol, vp_field_rows **fr);
/* J (A/m^2) and E (V/m) of domain cells i0 .. i1-1 of row (j,k), 3 floats per cell (x,y,z),
 * NaN outside the solve; E may be NULL. Thread-safe. */
VP_API void vp_field_rows_get(const vp_field_rows *fr, int j, int k, int i0, int i1, float *J, float *E);
VP_API void vp_field_rows_free(vp_field_rows *fr);
/* Any source of such rows (the solution's, or a test's). */
typedef void (*vp_field_row_fn)(const void *ctx, int j, int k, int i0, int i1, float *J, float *E);

/* The power pass (P, per-tissue power and exact voltage responses S) and the metrics of a
 * solution (called by vp_solve_run; exposed for tests). vp_solve_power fills the tissue rows
 * that vp_solve_metrics completes; vp_solve_metrics_from takes the fields from fn. */
VP_API vp_status vp_solve_power(vp_solution *sol);
VP_API vp_status vp_solve_metrics(vp_solution *sol, const vp_labels *v);
VP_API vp_status vp_solve_metrics_from(vp_solution *sol, const vp_labels *v, vp_field_row_fn fn, const void *ctx);
/* Percentile p (0..100) of n values by linear interpolation between order statistics (the
 * array is reordered). */
VP_API double vp_percentile(float *x, size_t n, double p);

/* The four PNG cut planes of |J|/J_in (fd_solver/figure.c) into folder dir. */
VP_API vp_status vp_solve_figures(const vp_solution *sol, const char *dir);

/* The output folder: results.json, regions.csv, the chosen fields (NIfTI and/or fields.vdb) and
 * (png) the figures; written into a temporary folder beside out_dir and renamed into place at
 * the end. Fields are float32 on the box of the conducting body (pads included) or of the head,
 * computed and written slab by slab. */
enum {
    VP_OUT_PHI = 1,  /* phi (V) */
    VP_OUT_E = 2,    /* E (V/m), vector */
    VP_OUT_J = 4,    /* J (A/m^2), vector */
    VP_OUT_MAGE = 8  /* |E| (V/m), as SimNIBS's magnE */
};
#define VP_OUT_DEFAULT (VP_OUT_MAGE | VP_OUT_PHI)
typedef enum { VP_CROP_BODY = 0, VP_CROP_HEAD = 1 } vp_crop;
typedef struct {
    int png;
    const char *input_path;
    const char *command_line;
    unsigned fields;   /* VP_OUT_* bits; 0: metrics only */
    int nifti;         /* 0: none, 1: .nii.gz (zlib level 1), 2: .nii */
    int vdb;           /* also fields.vdb (active voxels only) */
    int hdf5;          /* also fields.h5, written by every rank in parallel (--backend petsc) */
    vp_crop crop;
} vp_solve_output_opts;
/* Defaults: png, VP_OUT_DEFAULT as .nii.gz, no .vdb, cropped to the body. */
VP_API void vp_solve_output_opts_default(vp_solve_output_opts *o);
/* Parses "E,J,phi,magE" or "none" into VP_OUT_* bits. */
VP_API vp_status vp_solve_fields_parse(const char *s, unsigned *bits);
VP_API vp_status vp_solve_write(const vp_solution *sol, const vp_labels *v, const vp_solve_config *c,
                         const vp_solve_output_opts *o, const char *out_dir);
/* What vp_solve_write would refuse once the domain and pads are built (vp_solve_prepare), checked
 * before the solve (under --backend petsc a NIfTI or .vdb field over the size rank 0 may hold),
 * and what the solve keeps for the writer (call it before vp_solve_run_prepared): where |E| is
 * the only field of E or J that o asks for (the default outputs) and the solve is native, the
 * metrics pass keeps |E| on the field box (one float a cell), so the writer computes no row of J
 * and E a second time (fd_solver/fields_kept.c). */
VP_API vp_status vp_solve_output_prepare(vp_solution *sol, const vp_solve_config *c, const vp_solve_output_opts *o);

#ifdef __cplusplus
}
#endif
#endif
