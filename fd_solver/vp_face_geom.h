/* Face conductances from a label volume's sub-voxel geometry (core/vp_geometry.h), for the
 * solve domain of fd_solver/vp_electrode.h. The face between cell c and its + neighbour along an
 * axis is the series connection of the tissue pieces that the centre-centre segment crosses
 * (each field interpolated linearly along it, so every level crossing is exact for a planar
 * interface and a layer thinner than a voxel keeps its thickness), times the fraction of the
 * face's own area that conducts (its aperture, sampled at 4 x 4 points of the face where a
 * non-conducting region cuts it: cut cells at the body surface):
 *     g = aperture * A/h / sum_p (len_p / sigma_p).
 * Outside pieces of a pad's faces are the pad's saline: the pad fills the air up to the true
 * skin. Series pieces make the normal current through a layer of any orientation and thickness
 * exact (the flux through each face crossing a planar interface equals the continuum's), but
 * they throttle the current along an oblique layer on every cut face, and the body beyond the
 * outermost faces carries none: both are an O(h) loss of a conducting layer's tangential
 * conductance. What a cut face leaves out (its dual cell's mean less its series value, all of
 * it: the field inside the conductor runs along the layer), and the body inside a face that air
 * takes out of the system, are moved onto the parallel face one cell over on the conducting
 * side, which keeps the normal resistance the series one (docs/solver.md, "Sub-voxel
 * interfaces"). The scheme is symmetric (one value per face) and conservative (the same current
 * leaves one cell and enters the other).
 *
 * A composition (vp_face_comp) holds geometry only: pieces, aperture, the donors' pieces,
 * normal shares and dual-cell volume fractions. It depends on the conductivities only through
 * which tissues conduct; the conductance for any conductivities is formed from it
 * (vp_face_geom_g), so one composition serves every sweep variant and sensitivity re-solve. */
#ifndef VP_FACE_GEOM_H
#define VP_FACE_GEOM_H

#include <math.h>

#include "vp_electrode.h"
#include "vp_geometry.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct vp_face_cache vp_face_cache;

typedef union {
    float c;   /* a field's constant in a block where it is not allocated */
    int32_t q; /* where it is: the block's index in its values (vp_levelset.val) */
} vp_face_blk;

/* One candidate: the cut face C along axis a between centres of tissues x0 (lower) and x1
 * (upper) holds a piece of tissue t; the receiving face (key: 3 * lower cell + axis, an axis other
 * than a) is one of the two faces along that axis of C's cell on side `side` (0: lower). */
typedef struct vp_face_layer {
    uint64_t key;
    float len_t, len_s, len_o; /* fractions of C's segment: t's piece, the side's centre tissue's, the other's */
    uint16_t t, xs, xo;        /* t, the side's centre tissue, the other centre's */
    uint8_t side;
} vp_face_layer;

/* Whether a candidate gives with conductivities sig: t conducts better than both centres' tissues
 * (both conducting: vp_face_layer_better), and its side's centre is the nearer of the two in resistance (len / sigma
 * of its tissue along C's segment; the lower one in a tie). Its conductance is then
 * len_t (sigma_t - sigma_xs) A/h / 2 on the receiving face: half of the layer's conductance
 * along that axis, the other half from the cut face at the face's other cell. */
static inline int vp_face_layer_better(float st, float s0, float s1) { return st > s0 && st > s1 && s0 > 0 && s1 > 0; }
static inline int vp_face_layer_gives(const vp_face_layer *e, const float *sig)
{
    const float ss = sig[e->xs], so = sig[e->xo];
    if (!vp_face_layer_better(sig[e->t], ss, so)) return 0;
    const double rs = e->len_s / ss, ro = e->len_o / so;
    return e->side ? rs < ro : rs <= ro;
}

#define VP_FG_ONE_TISSUES 128 /* tissue ids with a one-piece conductance in vp_face_geom.g_one */

typedef struct {
    const vp_geometry *geo;
    const vp_domain *dom;     /* labels (pads included), owner, pad_id, grid, offset to the labels */
    const float *sigma_of_id; /* S/m per tissue id */
    double Aoh[3];            /* face area over centre distance per axis (m) */
    const vp_face_cache *cache; /* compositions made earlier, or NULL (vp_face_geom_use_cache) */
    /* with a cache: vp_face_geom_g of a face inside one tissue t < VP_FG_ONE_TISSUES (one piece,
     * whole, nothing moved onto it: nine faces in ten) per axis, for the conductivities as they
     * were at vp_face_geom_use_cache (use it again after changing them) */
    double g_one[VP_FG_ONE_TISSUES][3];
    /* the same faces' sigma_t dg/dsigma_t (vp_face_geom_sdg's one entry; NAN where it gives none) */
    double sdg_one[VP_FG_ONE_TISSUES][3];
    /* while the face cache is built (else NULL): per block of the geometry's grid, the fields
     * allocated there (bit f) and for every field (n_field entries per block) its constant there
     * or, where allocated, its block's index in the field's values: a table read instead of a
     * level-set look-up per field and voxel (vp_fg_get) */
    const uint64_t *blk_alloc;
    const vp_face_blk *blk;
    /* with them: per block, the fields whose every value there lies strictly on one side of each
     * of their levels (blk_still) and those fields' sides there (blk_side: a bit for value above
     * each level, field after field, level after level), so that a stencil within blocks where a
     * field keeps one side need not read it (vp_fg_still) */
    const uint64_t *blk_still, *blk_side;
    uint8_t blk_bit_field[64]; /* the field of each bit of blk_side */
    /* the faces round the edges of the edge links (vp_face_links_faces): sorted keys
     * (3 * lower cell + axis) << 1 | side of the link's tissue; NULL: none */
    const uint64_t *linked;
    size_t nlinked;
    /* the candidates of the layers between the centres (fd_solver/face_layers.h), sorted by
     * key; NULL: none. The faces' conductances and responses (vp_face_geom_face_g, _face_row,
     * _row_sdg) add those that give. layered: they were made for this domain (layers may be
     * NULL: none there); a cut face that holds one that gives then moves and keeps no deficit. */
    const vp_face_layer *layers;
    size_t nlayers;
    int layered;
} vp_face_geom;

#define VP_FACE_SAMPLES 4  /* aperture samples along each edge of a cut face */
#define VP_FACE_VSAMPLES 3 /* dual-cell samples along each edge where an interface cuts a face */

/* A cut face C beside this one (one cell over along a tangential axis) that gives it the
 * tangential conductance its series value leaves out,
 *     D = coef (sum_t w_t sigma_t - 1 / sum_p (len_p / sigma_p)),   when D > 0,
 * provided its conducting side lies this way ((sigma[l1] > sigma[l0]) == qc), this face's
 * tissue conducts at least as well as both of C's centres, and C does not keep D itself.
 * C keeps D (an entry with qc = VP_DONOR_SELF, C's own) where its conductor K ends at C in the
 * receiving direction (next[] on K's side conducts worse than K: no parallel face inside K can
 * take D), its two pieces are its centres' tissues K and X, and along the axis X is neither a
 * resistive layer between better conductors (beyond[] on X's side conducts no better than X)
 * nor the worse of K's two neighbours (beyond[] on K's side conducts no better than X): a
 * conducting layer too thin for its cells to join through faces joins the cells on its less
 * resistive side (docs/solver.md, "Sub-voxel interfaces"). Where an edge link of K passes round
 * C's edge (linked), the link carries that conductance and C keeps nothing. */
typedef struct {
    const vp_geom_piece *p;   /* C's series pieces */
    const vp_geom_piece *w;   /* C's dual cell: conducting tissues and volume fractions (of the conducting samples) */
    float coef;               /* C's aperture A/h (m) */
    uint16_t l0, l1;          /* tissues of C's two centres (lower, upper along the axis) */
    uint16_t beyond[2];       /* along the axis, the first other tissue below l0's cell, above l1's (0: none) */
    uint16_t next[2];         /* for qc = 0, 1: the tissue one cell over from K's cell towards the receiver (0: none;
                                 K's own where a third tissue lies between the centres) */
    uint8_t n, nw, qc;
    uint8_t linked;           /* bit s: an edge link of the tissue of C's centre s (0 lower, 1 upper) passes
                                 round one of C's edges (face_links.c): that conductor goes on through the
                                 link, and C does not keep D for it */
} vp_face_donor;

#define VP_DONOR_SELF 2

typedef struct {
    int n;                    /* pieces along the centre-centre segment */
    vp_geom_piece p[VP_GEOM_MAX_PIECES];
    float aperture;           /* conducting fraction of the face's area, (0, 1] */
    int nd;                   /* cut faces that may give this face their tangential deficit */
    vp_face_donor d[4];
    int ns;                   /* 1: a cut face's own donor geometry in self, which it may keep */
    vp_face_donor self;
    vp_geom_piece self_w[VP_GEOM_MAX_PIECES];
    int nl;                   /* body beside it that air takes out of the system: + A/h sum w sigma */
    vp_geom_piece lin[VP_GEOM_MAX_PIECES]; /* tissue, volume fraction of the faces' dual cells */
    vp_geom_piece store[8 * VP_GEOM_MAX_PIECES]; /* the donors' pieces when composed afresh (d points here) */
} vp_face_comp;

/* A composition of one piece of tissue t, whole, nothing moved onto it (nine faces in ten). */
static inline void vp_face_comp_one(vp_face_comp *c, uint16_t t)
{
    c->n = 1, c->p[0] = (vp_geom_piece){t, 1.0f};
    c->aperture = 1.0f;
    c->nd = c->nl = c->ns = 0;
}

void vp_face_geom_init(vp_face_geom *m, const vp_geometry *geo, const vp_domain *dom, const float *sigma_of_id);
/* The composition of the face from domain cell (i,j,k) to its + neighbour along axis (both cells
 * in the domain; tissue 0 pieces beside a pad are already the pad's tissue). A composition's
 * donors may point into itself: use it where it was made, do not copy it. */
void vp_face_geom_compose(const vp_face_geom *m, int i, int j, int k, int axis, vp_face_comp *out);
/* Conductance (S) of a composed face with conductivities sigma_of_id (any with the conducting
 * tissues of m's). */
double vp_face_geom_g(const vp_face_geom *m, int axis, const vp_face_comp *c, const float *sigma_of_id);
/* sigma_t * dg/dsigma_t of a composed face for each tissue t in it (tissue[q], sdg[q], at most
 * VP_GEOM_MAX_PIECES entries) at m's conductivities; returns the count. The sum over t is g. */
int vp_face_geom_sdg(const vp_face_geom *m, int axis, const vp_face_comp *c, uint16_t *tissue, double *sdg);
/* The face_g callback of vp_fd_subvoxel: ctx is a vp_face_geom. */
double vp_face_geom_face_g(const void *ctx, int i, int j, int k, int axis);
/* The face_row callback of vp_fd_subvoxel (ctx a vp_face_geom): face_g's values, a row's faces
 * walked in order (vp_face_row). */
void vp_face_geom_face_row(const void *ctx, int i0, int n, int j, int k, const uint8_t *want, float *const g[3]);

/* The compositions of every face between two conducting cells of a domain, kept so that the
 * conductances for other conductivities (sweep variants, sensitivity re-solves, the power pass)
 * cost a look-up instead of composing the face again (fd_solver/face_cache.c). A composition
 * depends on the conductivities only through which tissues conduct, so the cache serves any
 * sigma_of_id with the same conducting tissues as m's at its making; the results are those of
 * vp_face_geom_compose bit for bit. About 1.5 bytes per cell of the body's rows and 16 per face record. */
vp_status vp_face_cache_build(const vp_face_geom *m, vp_face_cache **out);
void vp_face_cache_free(vp_face_cache *c);
/* m takes its compositions from c where c fits m's conductivities (else m composes afresh). */
void vp_face_geom_use_cache(vp_face_geom *m, const vp_face_cache *c);
/* The kept composition of a face into out (1), or 0 when c does not hold that face. */
int vp_face_cache_get(const vp_face_cache *c, int i, int j, int k, int axis, vp_face_comp *out);
/* 1 where c keeps the face as one piece of its cell's tissue (*tissue), as vp_face_cache_get would
 * give it; 0 elsewhere. */
int vp_face_cache_one(const vp_face_cache *c, int i, int j, int k, int axis, uint16_t *tissue);

/* Row (j,k) of a face cache, its faces walked in storage order: each record follows from the
 * last one asked for, where vp_face_cache_get searches the row and its group of cells for every
 * face (the system build and the power pass ask for every face of every row, cell after cell). */
typedef struct {
    const vp_face_cache *c; /* NULL: no cache (every face is composed afresh) */
    int j, k, i0, len;      /* the row's kept cells i0 .. i0 + len - 1 (len 0: none) */
    size_t x0;              /* cell i0's index among the kept cells */
    const uint8_t *flag;    /* from cell i0: 2 bits per axis, VP_FACE_KEPT_* */
    const uint16_t *lab;    /* labels from cell (i0, j, k) */
    int at;                 /* the walk's position: kept cell i0 + at's first record is q */
    uint32_t q;
    const vp_face_layer *ly; /* the row's layer candidates (vp_face_geom.layers; set by vp_face_geom_row) */
    size_t nly, ly_at;       /* their count; the walk's position among them (the first at or past the last face asked) */
    uint64_t key0;           /* the key of cell (0, j, k)'s face along axis 0 (vp_face_key) */
} vp_face_row;
/* how a face cache keeps a face (the odd kinds: one piece of the cell's tissue, whole) */
enum { VP_FACE_KEPT_NONE = 0, VP_FACE_KEPT_ONE = 1, VP_FACE_KEPT_REC = 2 };
/* r for row (j,k) of c (c may be NULL). */
void vp_face_cache_row(const vp_face_cache *c, int j, int k, vp_face_row *r);
/* The face from cell (i, r's row) along axis, as vp_face_cache_get gives it: 0 where the cache
 * does not hold it, 1 where it keeps one piece of the cell's tissue whole (*tissue; out
 * untouched: vp_face_comp_one), 2 with the composition in out. Fastest with i increasing (a
 * step back walks from the row's start). */
int vp_face_row_get(vp_face_row *r, int i, int axis, uint16_t *tissue, vp_face_comp *out);
/* 1 where vp_face_row_get gives 1 (*tissue), else 0: inline, for the nine faces in ten. */
static inline int vp_face_row_one(const vp_face_row *r, int i, int axis, uint16_t *tissue)
{
    const unsigned t = (unsigned)(i - r->i0);
    if (t >= (unsigned)r->len || !(r->flag[t] >> (2 * axis) & 1u)) return 0;
    *tissue = r->lab[t];
    return 1;
}
/* r for row (j,k) of m's cache (none: r composes every face afresh), with the row's layer
 * candidates. */
void vp_face_geom_row(const vp_face_geom *m, int j, int k, vp_face_row *r);
/* The key of the face from domain cell (i,j,k) along axis in m's layer candidates. */
static inline uint64_t vp_face_key(const vp_face_geom *m, int i, int j, int k, int axis)
{
    return 3 * (uint64_t)vp_grid_index(&m->dom->grid, i, j, k) + (uint64_t)axis;
}
/* The candidates of the face from cell (i, r's row) along axis among the row's (*e, their count;
 * none: 0), walked in order as the faces are asked for (a step back walks from the row's first). */
static inline size_t vp_face_row_layers(vp_face_row *r, int i, int axis, const vp_face_layer **e)
{
    if (!r->nly) return 0;
    const uint64_t key = r->key0 + 3 * (uint64_t)i + (uint64_t)axis;
    size_t q = r->ly_at, n = 0;
    if (q < r->nly && r->ly[q].key > key && (q == 0 || r->ly[q - 1].key < key)) return 0; /* (most faces) */
    if (q > 0 && r->ly[q - 1].key >= key) q = 0;
    while (q < r->nly && r->ly[q].key < key) q++;
    while (q + n < r->nly && r->ly[q + n].key == key) n++;
    r->ly_at = q;
    *e = r->ly + q;
    return n;
}
/* vp_face_geom_sdg of the face from cell (i, r's row) along axis, r opened by vp_face_geom_row
 * for m; the same values (a face of one tissue from m's table, inline, where it has no layer
 * candidate). */
int vp_face_geom_row_sdg_any(const vp_face_geom *m, vp_face_row *r, int i, int axis, uint16_t *tissue, double *sdg);
static inline int vp_face_geom_row_sdg(const vp_face_geom *m, vp_face_row *r, int i, int axis, uint16_t *tissue,
                                       double *sdg)
{
    uint16_t t;
    const vp_face_layer *e;
    if (vp_face_row_one(r, i, axis, &t) && t < VP_FG_ONE_TISSUES && !isnan(m->sdg_one[t][axis]) &&
        !vp_face_row_layers(r, i, axis, &e)) {
        tissue[0] = t, sdg[0] = m->sdg_one[t][axis];
        return 1;
    }
    return vp_face_geom_row_sdg_any(m, r, i, axis, tissue, sdg);
}

#ifdef __cplusplus
}
#endif
#endif
