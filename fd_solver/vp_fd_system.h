/* The finite-difference conduction system div(sigma grad phi) = 0 on a box of voxels, and its
 * multigrid-preconditioned CG solve. This is the contract between the numerics (system,
 * operator, multigrid, Krylov: fd_solver/fd_*.c, mg_*.c, cg.c) and the application layer
 * (electrodes, montages, fields, metrics: fd_solver/electrode*.c, solve_*.c, cli/cmd_solve.c).
 *
 * Unknowns are potentials (V) at the centres of conducting cells. Cell c = i + n0*(j + n1*k).
 * Face conductance g (S) joins cell c with its + neighbour along axis a; current from c to the
 * neighbour is g * (phi[c] - phi[nb]). Non-conducting cells (sigma <= 0, air, sinus) and the box
 * edges carry no current: homogeneous Neumann. Boundary conditions are added per cell:
 *   Dirichlet: a conductance g_S from the cell centre to a node held at `volts` (for a pad's outer
 *              face: g_S = 2 sigma A / h, the half cell between centre and face);
 *   current:   `amps` injected into the cell (Neumann electrode; positive = into the body).
 * A system with no Dirichlet term is a pure-current problem: the currents must sum to zero, the
 * solver removes the constant from the right-hand side and returns the zero-mean solution.
 * Cells of connected components that touch no boundary condition are left out of the solve
 * (phi = NAN there) and counted in vp_fd_stats.n_floating.
 *
 * Numerics and figures: docs/solver.md. Validation reference (analytic N-shell sphere, point and
 * cap electrodes, RDM/MAG): tests/fd_solver/sphere_ref.h (library target vp_sphere_ref). */
#ifndef VP_FD_SYSTEM_H
#define VP_FD_SYSTEM_H

#include "vp_api.h"

#include <stddef.h>
#include <stdint.h>

#include "vp_error.h"
#include "vp_memory.h" /* the large arrays: vp_malloc_huge, vp_calloc_huge */

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    VP_FACES_HARMONIC = 0, /* g = A/h * harmonic mean of the two cell conductivities */
    VP_FACES_SUBVOXEL = 1  /* g from integrating 1/sigma along the centre-centre segment using
                              sub-voxel interface positions (see vp_fd_subvoxel) */
} vp_face_scheme;

/* Optional sub-voxel interface data for VP_FACES_SUBVOXEL: for each axis a and cell c, the
 * fraction f in [0,1] of the segment from the centre of c to the centre of its + neighbour that
 * lies on c's side of the interface between their tissues, and the per-cell aperture in [0,1] of
 * that face at the body surface (cut-cell). NULL arrays mean 0.5 and 1.
 * Instead of the arrays (all six NULL), `labels` (one per cell of the box) and `smooth_vox` let
 * vp_fd_system_create derive f and the aperture face by face, as vp_fd_subvoxel_from_labels
 * does, without the full-box arrays (the fast path of the solve). */
/* A face model's row of faces: stored cells i0 .. i0 + n - 1 of row (j,k) of the box, g[d][x] the
 * conductance (S) of cell i0 + x's face along d for each d with bit d of want[x] set (the rest
 * untouched). Called from several threads at once. */
typedef void (*vp_fd_face_row_fn)(const void *ctx, int i0, int n, int j, int k, const uint8_t *want, float *const g[3]);

typedef struct {
    const float *frac[3];
    const float *aperture[3];
    const uint16_t *labels;
    double smooth_vox;
    /* A face model of the caller's (sub-voxel geometry, fd_solver/vp_face_geom.h): when face_g
     * is set, the face between stored cell (i,j,k) of the box and its conducting + neighbour
     * along axis gets g = face_g(face_ctx, i, j, k, axis) in S, and the members above are not
     * used. Called from several threads at once. vp_fd_system_face_dsigma then returns NAN: the
     * model knows the derivatives (vp_face_geom_sdg). */
    double (*face_g)(const void *face_ctx, int i, int j, int k, int axis);
    const void *face_ctx;
    /* Optional with face_g: the faces of stored cells i0 .. i0 + n - 1 of row (j,k) of the box at
     * once, g[d][x] = (float)face_g(face_ctx, i0 + x, j, k, d) for each axis d with bit d of
     * want[x] set (the rest untouched): a model that walks a row's faces in order (the face
     * cache, vp_face_row) spares a search per face. Called from several threads at once. */
    vp_fd_face_row_fn face_row;
} vp_fd_subvoxel;

typedef struct vp_fd_system vp_fd_system; /* opaque */

typedef struct {
    double tol;       /* relative residual ||r||/||b||, default 1e-8 */
    int max_iter;     /* default 200 */
    int verbose;      /* 1: residual history and per-level timings to the log */
    int n_threads;    /* 0: all cores (OpenMP default) */
    /* multigrid tuning (0: default); for tests and benchmarks */
    int jacobi;       /* 1: Jacobi-preconditioned CG instead of multigrid (reference only) */
    int mg_gamma;     /* coarse iterations per level: 1 V-cycle, 2 W-cycle (default) */
    double mg_scale;  /* coarse-grid correction factor, default 1.6 */
    int mg_sweeps;    /* symmetric Gauss-Seidel sweeps before and after on the fine level, default 1 */
    int mg_direct_max;/* coarsest level solved directly below this many cells, default 400 */
    int mg_sweeps_coarse; /* the same on coarse levels, default 2 */
    const double *x0; /* initial guess in storage order (vp_fd_solve_x), or NULL for 0 */
    /* cell sets whose constant modes the preconditioner deflates (box cells defl_cell[q] in set
     * defl_set[q] of 0..n_defl-1; disjoint; none may be a whole body part): the saline pads and
     * the skin under them, which cost the plain multigrid-CG tens of iterations each with current
     * electrodes and about five in all with voltage ones */
    const size_t *defl_cell;
    const int32_t *defl_set;
    size_t n_defl_cell;
    int n_defl;
    int no_deflation; /* 1: the caller adds no deflation sets (comparisons in tests) */
} vp_fd_solve_opts;

typedef struct {
    int iterations;
    double rel_residual;      /* CG's recursive residual ||r|| / ||b|| at the stop */
    double true_rel_residual; /* ||b - A x|| / ||b|| recomputed from the solution */
    int converged;
    int levels;
    size_t n_active;        /* cells in the solve */
    size_t n_floating;      /* conducting cells left out: no electrode on their body part */
    int n_floating_parts;   /* how many such connected components */
    double setup_s, solve_s;
    size_t bytes;           /* solver memory (all levels, vectors) */
    double cpu_setup_s, cpu_solve_s; /* process CPU seconds (all threads) of the same two stages */
} vp_fd_stats;

/* Process CPU seconds so far, all threads (CLOCK_PROCESS_CPUTIME_ID): the time splits report
 * them beside wall seconds, which a shared machine inflates. */
VP_API double vp_fd_cpu_now(void);

VP_API void vp_fd_solve_opts_default(vp_fd_solve_opts *o);

/* Builds the system from per-cell conductivities (S/m) on a box of n cells, spacing h (m).
 * sigma is copied (or turned into face conductances) and may be freed afterwards. NaN or
 * negative sigma is an error. sv is used only with VP_FACES_SUBVOXEL and may be NULL. */
VP_API vp_status vp_fd_system_create(vp_fd_system **s, const int n[3], const double h_m[3], const float *sigma,
                              vp_face_scheme scheme, const vp_fd_subvoxel *sv);
/* The same system for the conductivities sigma_of_id[labels[c]] (a table per label id), without
 * a box of conductivities: for VP_FACES_HARMONIC and face models (sv->face_g); sub-voxel faces
 * from the labels need vp_fd_system_create. */
VP_API vp_status vp_fd_system_create_labels(vp_fd_system **s, const int n[3], const double h_m[3], const uint16_t *labels,
                                            const float *sigma_of_id, vp_face_scheme scheme, const vp_fd_subvoxel *sv);
VP_API void vp_fd_system_free(vp_fd_system *s);
/* Edge links (docs/solver.md): conductances g[q] (S) between box cells a[q] and c[q], beside the
 * faces, replacing the links set before; a link with g[q] <= 0, or a cell that is not stored,
 * is left out. The next solve rebuilds the multigrid hierarchy. */
VP_API vp_status vp_fd_system_set_links(vp_fd_system *s, size_t n, const size_t *a, const size_t *c, const float *g);
/* The same with the quantisation unit taken from gmax, the largest conductance of the links of
 * the whole grid (vp_fd_links_max of them), not of these: a PETSc rank's sub-box holds some of
 * the grid's links, which must get the whole grid's conductances to the bit. */
VP_API vp_status vp_fd_system_set_links_max(vp_fd_system *s, size_t n, const size_t *a, const size_t *c, const float *g,
                                            float gmax);
VP_API float vp_fd_links_max(size_t n, const float *g);
/* The links kept: storage indices a[q], c[q], the conductance g[q] (S) of the last solve (0 where
 * it was left out: a cell with a Dirichlet term or outside the solve) and src[q], the link's
 * place in the list given to vp_fd_system_set_links; returns how many. */
VP_API size_t vp_fd_system_links(const vp_fd_system *s, const size_t **a, const size_t **c, const float **g,
                                 const size_t **src);

VP_API vp_status vp_fd_system_add_dirichlet(vp_fd_system *s, size_t cell, double g_S, double volts);
VP_API vp_status vp_fd_system_add_current(vp_fd_system *s, size_t cell, double amps);
/* Replaces every face conductance between two conducting stored cells with what a caller's face
 * model gives, a row at a time (face_row, as vp_fd_subvoxel.face_row); the next solve rebuilds
 * the multigrid hierarchy. */
VP_API vp_status vp_fd_system_set_faces(vp_fd_system *s, vp_fd_face_row_fn face_row, const void *ctx);
/* Removes all boundary conditions (keeps the operator and the multigrid hierarchy when the
 * Dirichlet pattern is unchanged), for superposition and sensitivity re-solves. */
VP_API void vp_fd_system_clear_bc(vp_fd_system *s);

/* Solves; phi has n0*n1*n2 entries (V), NAN outside the solve. */
VP_API vp_status vp_fd_solve(vp_fd_system *s, const vp_fd_solve_opts *o, double *phi, vp_fd_stats *st);

/* Storage order: the system keeps, for each row (j,k) of the box, the cells from its first to its
 * last conducting cell (vp_fd_system_row_span); an array in storage order has
 * vp_fd_system_size(s) entries (index 0 and the last are unused pads) and holds one value per
 * such cell, so that a potential costs the body, not the box. */
VP_API size_t vp_fd_system_size(const vp_fd_system *s);
/* Storage index of box cell `cell`, 0 when it is not stored. */
VP_API size_t vp_fd_system_index(const vp_fd_system *s, size_t cell);
/* Row (j,k) of the box: stored cells i0 .. i0 + len - 1 at storage indices first .. first + len - 1
 * (returns len, 0 for a row without a stored cell). */
VP_API int vp_fd_system_row_span(const vp_fd_system *s, int j, int k, int *i0, size_t *first);
/* The box of stored cells: lo[a] .. hi[a] (inclusive) along each axis. */
VP_API void vp_fd_system_box(const vp_fd_system *s, int lo[3], int hi[3]);
/* Solves into x in storage order (V; NAN outside the solve). With o->x0 set, CG starts from it
 * (a warm start: the potential of a neighbouring case, in storage order; it may be x itself).
 * x holds the iterate while the solve runs: after an error its contents are undefined. */
VP_API vp_status vp_fd_solve_x(vp_fd_system *s, const vp_fd_solve_opts *o, double *x, vp_fd_stats *st);
/* vp_fd_system_components in storage order: comp[storage index]. */
VP_API int vp_fd_system_components_x(const vp_fd_system *s, int32_t *comp);
/* The connectivity check before a solve: whether the storage cells cell[e][0 .. n[e] - 1] of every
 * set e < nset lie in the component of cell[0][0] (returns -1; else the first set with a cell
 * elsewhere), and then the conducting cells (*left) and components (*parts) outside it; -2 on an
 * error (vp_error set). The components stay kept in s for the next solve's set-up, which would
 * otherwise label them again. */
VP_API int vp_fd_system_connected(vp_fd_system *s, const size_t *const *cell, const size_t *n, int nset, size_t *left,
                                  int *parts);

/* Face conductance (S) between cell and its + neighbour along axis (0 where none). */
VP_API double vp_fd_system_face(const vp_fd_system *s, int axis, size_t cell);
/* d g / d sigma of that face with respect to the conductivity of the cell on `side` (0: cell,
 * 1: the + neighbour), in S per S/m: what exact sensitivities (voltage response S) need. */
VP_API double vp_fd_system_face_dsigma(const vp_fd_system *s, int axis, size_t cell, int side);
/* Row access for sweeps over the box (fields): of the box row (j,k), the stored cells are
 * i0 .. i0 + len - 1 (returns len; 0 when the row has no conducting cell, and every cell outside
 * that range is non-conducting); g[a][t] is the face conductance along axis a of cell i0 + t, as
 * vp_fd_system_face returns it. */
VP_API int vp_fd_system_row(const vp_fd_system *s, int j, int k, int *i0, const float *g[3]);
/* Connected components of conducting cells (through faces with g > 0): comp[c] = 0 for
 * non-conducting cells, 1..n otherwise; returns n. */
VP_API int vp_fd_system_components(const vp_fd_system *s, int32_t *comp);

/* Sub-voxel data from a label volume (fd_subvoxel.c): every tissue's indicator smoothed with a
 * Gaussian of smooth_vox voxels (about 1; at most 2), the interface between the tissues of two
 * face neighbours at the zero crossing of u_A - u_B between the centres (f clamped to
 * [0.05, 0.95]), and at the body surface the face aperture from the distance to the smoothed
 * surface of the conducting cells (sigma > 0). labels and sigma: one entry per cell of the n box.
 * Allocates sv's arrays (full box, 24 bytes per cell); free them with vp_fd_subvoxel_free. */
VP_API vp_status vp_fd_subvoxel_from_labels(const int n[3], const uint16_t *labels, const float *sigma, double smooth_vox,
                                     vp_fd_subvoxel *sv);
VP_API void vp_fd_subvoxel_free(vp_fd_subvoxel *sv);

#ifdef __cplusplus
}
#endif
#endif
