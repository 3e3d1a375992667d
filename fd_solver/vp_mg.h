/* Internals of the finite-difference solver: the row-span storage of one grid level, the
 * multigrid hierarchy built on it (cell-centred 2x2x2 agglomeration, Galerkin coarse operators)
 * and the kernels (operator, smoother, transfers, cycle, CG). Layout after HPGMG-FV's level.h:
 * the hierarchy is data, one struct per level, each kernel one OpenMP loop nest over rows.
 *
 * Storage: a level is a box of n[0] x n[1] x n[2] cells; each row (j,k) holds one contiguous span
 * [a, b) of cells in x, from its first to its last conducting cell; cells outside every span are
 * never stored. Cell (i,j,k) of a non-empty row lives at index off[r] - a[r] + i, r = j + n1*k.
 * Index 0 and ncell+1 are zero pads, so reading the x-neighbours of a span's end cells is safe (the
 * face conductance there is 0). Per cell: g[a] = conductance (S) of the face to the + neighbour
 * along axis a, and dg = Dirichlet conductance to ground (S), or -1 for a cell outside the solve
 * (non-conducting, or in a floating component). The diagonal is dg + sum of the six face
 * conductances, computed on the fly so that the operator stays exactly singular where it should. */
#ifndef VP_MG_H
#define VP_MG_H

#include <stddef.h>
#include <stdint.h>

#include "vp_fd_system.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VP_MG_MAX_LEVELS 24
/* levels with fewer stored cells run their kernels on one thread: a parallel region costs more
 * than the work there, worst on a loaded machine */
#define VP_MG_PAR_MIN 65536
/* cells per chunk of the vector loops (CG's updates and dot products), scheduled dynamically: a
 * thread that another process starves of its core takes fewer chunks instead of holding up the
 * barrier with a fixed half (bench/shared_core/run.sh) */
#define VP_MG_CHUNK 16384

/* The per-row kernels (sweeps, A x, residual, transfers) in an AVX2 version beside the baseline
 * x86-64 one (SSE2), the loader picking one for the CPU at hand (gcc's function multiversioning,
 * an ifunc): the build stays portable and the vector loops get 32-byte lanes where the CPU has
 * them. "avx2" implies no FMA, so both versions round every cell alike (only the order of the
 * simd reductions differs). -DVP_MG_NO_CLONES builds the baseline alone. */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(VP_MG_NO_CLONES)
#define VP_MG_KERNEL __attribute__((target_clones("avx2", "default")))
#else
#define VP_MG_KERNEL
#endif

typedef struct {
    int n[3];          /* cells per axis */
    size_t nrow;       /* n[1] * n[2] */
    size_t *off;       /* nrow + 1 entries: first storage index of row r; off[r] == off[r+1]: empty */
    int32_t *a;        /* nrow entries: i of the first cell of the row's span */
    size_t ncell;      /* stored cells (indices 1..ncell) */
    int max_span;      /* longest span (row buffer size) */
    float *g[3];       /* ncell + 2 each */
    float *dg;         /* ncell + 2 */
    float *zeros;      /* max_span + 2 zeros: the absent neighbour row */
    /* row segments (see vp_mg_row_segments), computed once per level */
    uint32_t *seg_off; /* nrow + 1 */
    int32_t *seg_lo;   /* per segment: first i; its end is the next segment's lo or the span end */
    uint8_t *seg_nb;   /* per segment: bit q set when neighbour row q (y-, y+, z-, z+) is present */
    size_t n_active;   /* cells with dg >= 0 */
    /* the fine level's edge links (fd_solver/face_links.c; owned by the system): cells
     * link_a[q] and link_c[q] joined by conductance link_g[q] (S) in this solve, 0 where a
     * cell has a Dirichlet term or is outside the solve. The diagonal's part of them is in dg
     * (vp_fd_problem_setup); the kernels of CG add their off-diagonals, the smoother does not
     * see them (it relaxes dg + the faces), and the first coarse level takes them into its
     * faces. Coarse levels have none. */
    size_t nlink;
    size_t *link_a, *link_c;
    float *link_g;
    /* the links' cells, once each: 4 per cell, the cell and its + neighbours along x, y, z (0 where
     * none is stored); link_dg0 their dg before the links' part (vp_mg_energy) */
    size_t nlinkcell;
    size_t *link_cell;
    float *link_dg0;
    /* multigrid work vectors (coarse levels own them; level 0 uses the CG's) */
    float *z;          /* correction */
    double *b;         /* right-hand side (overwritten by the residual for a W-cycle's second visit) */
    float *z2;         /* correction of the second visit */
    /* per-level timers (s) */
    double t_smooth, t_restrict, t_prolong, t_direct;
    long n_visits;
} vp_mg_level;

/* Dense factorisation of the coarsest level (LDL^T, pivots under a threshold dropped: the
 * pseudo-inverse on a singular pure-Neumann component). */
typedef struct {
    int m;             /* active cells */
    size_t *cell;      /* m storage indices */
    double *L;         /* m*m lower factor, unit diagonal */
    double *dinv;      /* m inverse pivots (0 where dropped) */
    double *work;      /* m */
} vp_mg_direct;

typedef struct {
    int nlev;
    vp_mg_level lev[VP_MG_MAX_LEVELS]; /* lev[0] is the fine level (owned by the system) */
    vp_mg_direct direct;
    int gamma;         /* 1: V-cycle, 2: W-cycle */
    int nu;            /* symmetric Gauss-Seidel sweeps before and after on the fine level */
    int nu_coarse;     /* the same on the coarse levels (cheap, and they carry the jumps) */
    double scale;      /* coarse-grid correction factor (over-correction for piecewise-constant P) */
    /* the fine level's edge links in the cycle (mg_links.c), 2 entries per link: */
    size_t *link_cz;   /* the coarse cells of its two cells */
    double *link_save; /* b there before a pass */
    float *link_zold;  /* z there as the pass finds it */
} vp_mg;

struct vp_fd_system {
    int nfull[3];      /* box given by the caller */
    int lo[3];         /* crop: cell (i,j,k) of level 0 is full cell (lo + ijk) */
    double h[3];       /* spacing (m) */
    vp_face_scheme scheme;
    int face_model;    /* faces came from the caller's model (vp_fd_subvoxel.face_g) */
    vp_mg_level fine;  /* g, spans; dg is rebuilt per solve */
    float *sigma;      /* per stored cell (S/m), 0 for non-conducting */
    /* sub-voxel interface fractions f != 1/2 (VP_FACES_SUBVOXEL only; what dg/dsigma needs), stored
     * once per such face, sorted: key 3 * storage index + axis; frow[r]..frow[r+1] are row r's */
    size_t nfrac;
    uint32_t *frac_key;
    float *frac_val;
    size_t *frow;      /* nrow + 1, or NULL when nfrac == 0 */
    float *link_base;  /* fine.nlink: the links' conductances as set (S), before the solve's BCs */
    size_t *link_src;  /* fine.nlink: each link's place in the list vp_fd_system_set_links had */
    /* boundary conditions, in storage indices */
    size_t nd, capd, nc, capc;
    size_t *d_cell;
    double *d_g, *d_v;
    size_t *c_cell;
    double *c_amps;
    /* hierarchy of the last solve, reused while the Dirichlet pattern is unchanged */
    vp_mg mg;
    int mg_ready;
    uint64_t mg_sig;   /* hash of the dg pattern the hierarchy was built for */
    /* component roots of the faces as they are (vp_fd_components_roots), labelled by the
     * connectivity check (vp_fd_system_connected) and taken by the next solve's set-up; NULL:
     * none kept (vp_fd_system_set_faces drops them) */
    int32_t *comp_root;
};

/* One solve's linear problem (fd_solve.c), the single definition of the equations that the
 * native CG and the PETSc backend (petsc_solve.c) both solve: vp_fd_problem_setup finds the
 * floating parts, sets the fine level's dg (Dirichlet conductances, -1 outside the solve) and
 * builds b (boundary terms, projected onto the range of A on every pure-current part); with
 * vp_fd_stencil's faces, row c of A is diag = dg[c] + sum g, off-diagonals -g. */
typedef struct {
    size_t n;             /* stored cells (b, part: n + 2 entries in storage order) */
    double *b;
    int32_t *part;        /* pure-current part of each cell (its null vector), -1 elsewhere; NULL: none */
    int n_neumann;        /* pure-current parts */
    double *part_count;   /* cells per pure-current part */
    double *bmean;        /* per pure-current part: the mean removed from b */
    size_t n_active, n_float;
    int n_float_parts;
    double bnorm;         /* ||b|| */
    const struct vp_fd_problem_dist *dist; /* split over ranks (vp_fd_problem_setup_dist), else NULL */
} vp_fd_problem;
vp_status vp_fd_problem_setup(vp_fd_system *s, vp_fd_problem *P);
/* What a connected component of conducting cells touches: its cells, boundary conditions and
 * injected currents (sums over the cells a rank owns, then over the ranks). */
typedef struct {
    int has_dir, has_cur;
    double amps, abs_amps;
    size_t count;
} vp_fd_comp;
/* A problem split over ranks (the PETSc backend, petsc_dmda.c): each rank's system holds the
 * cells it owns (own[c] = 1, storage index c) and a halo, with the boundary conditions of its own
 * cells only. merge(ctx, comp, ncomp, ci, nglob, gci, map) receives the components of the owned
 * cells (comp[c]: 0..ncomp-1, -1 elsewhere; ci: their sums over this rank) and returns the
 * components over all ranks (*nglob, *gci malloc'd, the same on every rank) and map[q], the global
 * component of local component q; sum(ctx, v, n) adds v over the ranks in place. Collective: a
 * rank without conducting cells calls vp_fd_problem_setup_dist with s = NULL. */
typedef struct vp_fd_problem_dist {
    const uint8_t *own;
    vp_status (*merge)(void *ctx, const int32_t *comp, size_t ncomp, const vp_fd_comp *ci, size_t *nglob,
                       vp_fd_comp **gci, int32_t *map);
    vp_status (*sum)(void *ctx, double *v, size_t n);
    void *ctx;
    /* halo(ctx, dg, out): dg, the Dirichlet part of the diagonal (-1 outside the solve) of the
     * owned cells, to the other ranks, and into out (a copy of dg, storage order; NULL where the
     * rank's system holds no link) that of every halo cell next to an owned cell, as its owner
     * has it: the edge links' rule reads both cells'. Collective (dg NULL without a system);
     * NULL: no links across the ranks. */
    vp_status (*halo)(void *ctx, const float *dg, float *out);
} vp_fd_problem_dist;
/* vp_fd_problem_setup of the owned cells of a split problem: the floating and pure-current parts,
 * their cell counts, the projection of b and ||b|| over all ranks (d: NULL for the whole system,
 * which is vp_fd_problem_setup). Only owned cells' dg, b and part are meaningful. */
vp_status vp_fd_problem_setup_dist(vp_fd_system *s, const vp_fd_problem_dist *d, vp_fd_problem *P);
/* x (storage order, n + 2) to xout: zero mean on every pure-current part, NAN outside the solve. */
void vp_fd_problem_output(const vp_fd_system *s, const vp_fd_problem *P, double *x, double *xout);
void vp_fd_problem_free(vp_fd_problem *P);
/* The off-diagonal neighbours of stored cell c = off[r] + t of the fine level: their storage
 * indices and face conductances (S; 0 where the face carries no current), at most 6; returns
 * how many. Order: x-, x+, y-, y+, z-, z+. */
int vp_fd_stencil(const vp_mg_level *L, size_t r, size_t t, size_t nb[6], float g[6]);

/* Sub-voxel faces (fd_subvoxel.c) ------------------------------------------------------ */
#define VP_SV_MAXW 4
/* Label volume, conductivities and the Gaussian window of vp_fd_subvoxel_from_labels. */
typedef struct {
    int n[3];
    size_t stride[3];
    const uint16_t *lab;
    const float *sig;
    double smooth;     /* Gaussian sigma (voxels) */
    int W;             /* window half width */
    double w[VP_SV_MAXW + 1];
    double sw_inner;   /* sum of the window's weights */
} vp_sv_ctx;
vp_status vp_sv_init(vp_sv_ctx *x, const int n[3], const uint16_t *labels, const float *sigma, double smooth_vox);
/* 1 when a non-conducting cell lies within the window along any axis of cell (i,j,k): the
 * faces of that cell need an aperture */
int vp_sv_near_air(const vp_sv_ctx *x, int i, int j, int k);
/* The smoothed fractions at cell (i,j,k) itself, kept between the faces of that cell (its three
 * + faces often see the same neighbour tissue); n = 0 before the first face of a cell. */
typedef struct {
    int n;
    uint16_t B[3];
    double u[3][3];
} vp_sv_cache;
/* f and aperture of the face from conducting cell (i,j,k) to its conducting + neighbour along d
 * (near_air: vp_sv_near_air of (i,j,k); cache: NULL, or reset to n = 0 for each new cell) */
void vp_sv_face(const vp_sv_ctx *x, int i, int j, int k, int d, int near_air, vp_sv_cache *cache, float *frac,
                float *aperture);

/* Level storage --------------------------------------------------------------------------- */
/* Allocates g/dg for spans given by a[r] and len[r] (len 0: empty row); zeroes them. */
vp_status vp_mg_level_alloc(vp_mg_level *L, const int n[3], const int32_t *a, const int32_t *len);
/* The same with g and dg left unset: the caller writes all ncell + 2 entries (in parallel, so that
 * the first touch of a fine level's pages is not one thread's serial pass). */
vp_status vp_mg_level_alloc_unset(vp_mg_level *L, const int n[3], const int32_t *a, const int32_t *len);
void vp_mg_level_free(vp_mg_level *L);
/* Storage index of cell (i,j,k) or 0 when it is not stored. */
size_t vp_mg_level_index(const vp_mg_level *L, int i, int j, int k);
/* Storage index -> (i,j,k) of the cell, by binary search over rows. */
void vp_mg_level_ijk(const vp_mg_level *L, size_t s, int ijk[3]);
size_t vp_mg_level_bytes(const vp_mg_level *L, int with_vectors);

/* Operator (mg_operator.c) --------------------------------------------------------------- */
/* A row is cut into at most 9 segments over which each y/z neighbour row is either stored for
 * every cell or absent; an absent neighbour reads from the level's zero row. Inside a segment
 * the 7-point stencil is one branch-free loop: with t = i - lo,
 *   diag = dg[t] + gx[t-1] + gx[t] + gym[t] + gy[t] + gzm[t] + gz[t]
 *   offd = gx[t-1] x[t-1] + gx[t] x[t+1] + gym[t] xym[t] + gy[t] xyp[t] + gzm[t] xzm[t] + gz[t] xzp[t]
 * (the + face conductances live on the cell, the - ones on the neighbour). */
typedef struct {
    int lo, hi;        /* i range of the segment */
    long s;            /* storage index of cell lo */
    const float *gx, *gy, *gz, *dg, *x;       /* this row, indexed [t] */
    const float *gym, *gzm, *xym, *xyp, *xzm, *xzp; /* neighbour rows, indexed [t] */
} vp_mg_seg;

/* Fills seg[] for row r with x as the operand; returns the number of segments. */
int vp_mg_row_segments(const vp_mg_level *L, size_t r, const float *x, vp_mg_seg seg[9]);
/* Computes the segment tables of a level (after its spans are set). */
vp_status vp_mg_level_segments(vp_mg_level *L);

static inline void vp_mg_seg_cell(const vp_mg_seg *q, long t, double *diag, double *offd)
{
    double gxm = q->gx[t - 1], gxp = q->gx[t], gym = q->gym[t], gyp = q->gy[t], gzm = q->gzm[t], gzp = q->gz[t];
    *diag = (double)q->dg[t] + gxm + gxp + gym + gyp + gzm + gzp;
    *offd = gxm * q->x[t - 1] + gxp * q->x[t + 1] + gym * q->xym[t] + gyp * q->xyp[t] + gzm * q->xzm[t] +
            gzp * q->xzp[t];
}

/* The same in single precision, for the smoother only: a preconditioner step needs no double
 * arithmetic, and float SIMD lanes and divisions are twice as fast (CG's A p stays double). */
static inline void vp_mg_seg_cell_f(const vp_mg_seg *q, long t, float *diag, float *offd)
{
    float gxm = q->gx[t - 1], gxp = q->gx[t], gym = q->gym[t], gyp = q->gy[t], gzm = q->gzm[t], gzp = q->gz[t];
    *diag = q->dg[t] + gxm + gxp + gym + gyp + gzm + gzp;
    *offd = gxm * q->x[t - 1] + gxp * q->x[t + 1] + gym * q->xym[t] + gyp * q->xyp[t] + gzm * q->xzm[t] +
            gzp * q->xzp[t];
}

/* x . A x from the faces (sum of g (x_i - x_j)^2 and dg x^2, float per cell, double sum); x must
 * be 0 outside the solve. */
double vp_mg_energy(const vp_mg_level *L, const float *x);
/* CG's update x += alpha p, r -= alpha A p over all stored cells (A p in double, 0 outside the
 * solve); returns r . r after. */
double vp_mg_cg_update(const vp_mg_level *L, const float *p, double alpha, double *x, double *r);
/* y = A x over all stored cells with x and the arithmetic in double (0 outside the solve). x must
 * be finite at every stored cell and at the pads 0 and ncell + 1. */
vp_status vp_mg_apply_double(const vp_mg_level *L, const double *x, double *y);
/* The plane blocks of the one-pass sweeps (mg_smooth.c): about four per thread for the dynamic
 * schedule (a starved thread's share moves), at least 8 planes thick (the edge
 * planes done beforehand are 2 of every bk) and even, so that a coarse plane never straddles two
 * blocks. Returns the thickness bk; *nb: the number of blocks. */
size_t vp_mg_plane_blocks(const vp_mg_level *L, int par, size_t *nb);
/* Row q of the list of the blocks' edge rows, 2 n1 per block (its first plane's rows, then its
 * last plane's): the row index, or (size_t)-1 for the last plane of a one-plane block (it is the
 * first). */
static inline size_t vp_mg_edge_row(const vp_mg_level *L, size_t bk, size_t q)
{
    const size_t n1 = (size_t)L->n[1], n2 = (size_t)L->n[2];
    const size_t k0 = q / (2 * n1) * bk, k1 = k0 + bk < n2 ? k0 + bk : n2;
    const size_t k = (q / n1) & 1 ? k1 - 1 : k0;
    if ((q / n1) & 1 && k == k0) return (size_t)-1;
    return q % n1 + n1 * k;
}

/* What rides on a cycle's last post-smoothing sweep, after it, instead of passes of their own:
 * CG's r . z (*bz = b . z when bz != NULL, the fine level), and for a W-cycle's further visit of
 * a coarse level res = b - A z (res != NULL; it may be b itself: vp_mg_residual) and add += z
 * (add != NULL: the visit's correction added to the first visit's z). */
typedef struct {
    double *bz;
    double *res;
    float *add;
} vp_mg_post;

/* Smoother (mg_smooth.c): one red-black Gauss-Seidel sweep, red first when `forward`, black
 * first otherwise (the adjoint), so a forward pre- and backward post-sweep keep M symmetric. */
void vp_mg_smooth(const vp_mg_level *L, const double *b, float *z, int forward);
/* vp_mg_smooth with *post (NULL: nothing) fused into its pass; the results are those of the
 * separate passes bit for bit (the sums change order only). */
void vp_mg_smooth_post(const vp_mg_level *L, const double *b, float *z, int forward, const vp_mg_post *post);
/* The same forward sweep starting from z = 0 (z need not be cleared). */
void vp_mg_smooth_from_zero(const vp_mg_level *L, const double *b, float *z);
/* A forward sweep (from z = 0 when from_zero) and then bc = P^T (b - A z), in one pass over the
 * level: vp_mg_smooth or vp_mg_smooth_from_zero followed by vp_mg_restrict_residual, bit for bit. */
void vp_mg_smooth_restrict(const vp_mg_level *L, const double *b, float *z, int from_zero, const vp_mg_level *C,
                           double *bc);
/* z += scale * P zc, then a backward sweep with *post (NULL: nothing), in one pass:
 * vp_mg_prolong_add followed by vp_mg_smooth_post(L, b, z, 0, post), bit for bit. */
void vp_mg_prolong_smooth(const vp_mg_level *L, const double *b, float *z, const vp_mg_level *C, const float *zc,
                          double scale, const vp_mg_post *post);
/* w = b - A z (w may be b itself: each cell reads only its own b). */
void vp_mg_residual(const vp_mg_level *L, const double *b, const float *z, double *w);
/* The same on row r only (the rows a fused sweep trails). */
void vp_mg_residual_row(const vp_mg_level *L, const double *b, const float *z, double *w, size_t r);

/* The damping of the edge links in the fine sweeps (mg_links.c): dg holds (1 + VP_MG_LINK_DAMP) g
 * of each link at both its cells, the diagonal the smoother's link step divides by. 0 is the
 * plain Jacobi step on the links, which leaves a chain of links' alternating mode undamped; the
 * heads at 4, 2 and 1 mm take the same 19, 14 and 13 CG iterations with either. */
#define VP_MG_LINK_DAMP 1.0
/* The fine level's edge links in the cycle (mg_links.c): the coarse cells of the links' cells,
 * after the first coarse level is made; around each pass over the fine level, b += G z_old
 * before it (z NULL: z is 0; zc != NULL: the pass adds scale * P zc first) and after it b put
 * back, bc (NULL: none) and CG's b . z (bz, NULL: none) corrected to what b gives. */
vp_status vp_mg_links_setup(vp_mg *mg);
void vp_mg_links_before(vp_mg *mg, const double *b, const float *z, const float *zc, double scale);
void vp_mg_links_after(vp_mg *mg, const double *b, const float *z, double *bc, double *bz);

/* Transfers (mg_transfer.c) -------------------------------------------------------------- */
/* bc = P^T (b - A z): residual of the fine level summed over each 2x2x2 aggregate. */
void vp_mg_restrict_residual(const vp_mg_level *F, const double *b, const float *z, const vp_mg_level *C,
                             double *bc);
/* The same for coarse row R only (bc's other rows untouched); res: F->max_span + 2 doubles. */
void vp_mg_restrict_row(const vp_mg_level *F, const double *b, const float *z, const vp_mg_level *C, size_t R,
                        double *bc, double *res);
/* z += scale * P zc (piecewise constant). */
void vp_mg_prolong_add(const vp_mg_level *F, float *z, const vp_mg_level *C, const float *zc, double scale);
/* The same on fine row r only. */
void vp_mg_prolong_row(const vp_mg_level *F, float *z, const vp_mg_level *C, const float *zc, double scale, size_t r);
/* Galerkin coarse level C = P^T A P of F: coarse face conductance = sum of the fine ones crossing
 * the coarse face, coarse dg = sum of the fine dg (cells outside the solve excluded). */
vp_status vp_mg_coarsen(const vp_mg_level *F, vp_mg_level *C);

/* Coarsest level (mg_direct.c): factorise its active cells; z = A^+ b there. */
vp_status vp_mg_direct_setup(vp_mg_direct *D, const vp_mg_level *L);
void vp_mg_direct_solve(const vp_mg_direct *D, const double *b, float *z);
void vp_mg_direct_free(vp_mg_direct *D);

/* Hierarchy and cycle (mg_hierarchy.c, mg_cycle.c) --------------------------------------- */
/* Builds levels below mg->lev[0] (which the caller fills) until the coarsest has at most
 * `direct_max` active cells; factorises the coarsest. */
vp_status vp_mg_setup(vp_mg *mg, int direct_max);
void vp_mg_free(vp_mg *mg); /* frees levels 1.. and the direct solver, not lev[0] */
size_t vp_mg_bytes(const vp_mg *mg); /* levels 1.. and direct solver */
/* z = M b: one cycle from z = 0 on level 0. */
void vp_mg_precondition(vp_mg *mg, const double *b, float *z);
/* The same, returning b . z (computed in the last smoothing sweep when there is one). */
double vp_mg_precondition_dot(vp_mg *mg, const double *b, float *z);
/* r . z over cells 1 .. n, the same bit for bit on any number of threads (cg.c) */
double vp_mg_dot(size_t n, const double *r, const float *z);
void vp_mg_log_timers(const vp_mg *mg);

/* Deflation (cg_deflation.c) --------------------------------------------------------------- */
/* A few disjoint cell sets whose constant modes the 2x2x2 agglomeration cannot represent: the
 * saline pads of current electrodes, conductors a voxel or two thick joined to the body only
 * through the resistive skin. Each such pad is an almost free constant mode of A that costs CG
 * tens of iterations; deflating the pads' indicators removes them. */
typedef struct {
    int m;             /* sets */
    size_t nh;         /* halo: the set cells and their neighbours, sorted storage indices */
    size_t *hcell;
    int32_t *hset;     /* set of each halo cell, -1 for a neighbour outside every set */
    int32_t (*hnb)[6]; /* its stencil: neighbours as halo indices (-1: none, or a face without
                        * current), conductances, diagonal. A set cell's neighbours are all in the
                        * halo; another halo cell's are where they belong to a set. */
    float (*hg)[6];
    double *hdiag;
    double *einv;      /* m x m: (Z^T A Z)^-1 */
    double *w, *saved; /* work: 2m, nh */
} vp_cg_deflation;
/* cell[q] (storage indices) belongs to set set[q] in 0..m-1. */
vp_status vp_cg_deflation_setup(vp_cg_deflation *D, const vp_mg_level *L, const size_t *cell, const int32_t *set,
                                size_t nc, int m);
void vp_cg_deflation_free(vp_cg_deflation *D);
size_t vp_cg_deflation_bytes(const vp_cg_deflation *D); /* its halo's stencils and the coarse inverse */
/* z = P^T M P r + Q r (M: the multigrid cycle); r is restored on return. Returns r . z, from the
 * cycle's fused dot corrected on the halo (no pass of its own). */
double vp_cg_deflation_apply(vp_cg_deflation *D, vp_mg *mg, double *r, float *z);

/* Krylov (cg.c) ------------------------------------------------------------------------- */
typedef struct {
    double tol;
    int max_iter;
    int verbose;
    int use_mg;        /* 0: Jacobi-preconditioned CG (reference) */
    /* pure-Neumann components: z is made zero-mean on each (its constant part is in the null
     * space of A, and left there it would swamp the float search direction) */
    const int32_t *part; /* per storage cell: component index 0..nparts-1, or -1 */
    int nparts;
    const double *part_count; /* cells per component */
    vp_cg_deflation *defl;    /* NULL, or sets to deflate (multigrid only) */
} vp_cg_opts;
/* Solves A x = b on level 0 of mg (x starts at 0). x, b: ncell+2 doubles; b is overwritten by
 * the residual. Returns iterations in *it and the relative residual in *rel. */
vp_status vp_cg_solve(vp_mg *mg, const vp_cg_opts *o, double *b, double *x, int *it, double *rel,
                      double bnorm);

#ifdef __cplusplus
}
#endif
#endif
