/* Electrodes on a label volume: positions (10-20 names from the landmarks, landmark names, RAS
 * coordinates), the solve domain (the body's bounding box grown to hold the pads), and pads
 * grown outward from the skin under their footprint, with the faces where their boundary
 * conditions act. Lengths at this interface are in mm, as everywhere a user sees them. */
#ifndef VP_ELECTRODE_H
#define VP_ELECTRODE_H

#include "vp_api.h"

#include <stddef.h>
#include <stdint.h>

#include "vp_error.h"
#include "vp_labels.h"
#include "vp_positions.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- positions (fd_solver/positions1010.c; the 10-10 system, landmarks and caps: vp_positions.h) ---- */

/* The 10-20 names this module knows, NULL-terminated (Nz Fpz Fp1 Fp2 Fz F3 F4 F7 F8 Cz C3 C4
 * T7 T8 P7 P8 Pz P3 P4 O1 O2 Oz Iz, and the old names T3 T4 T5 T6). */
extern VP_API const char *const vp_1020_names[];

/* A 10-20 position on the scalp of v, by the standard proportional arcs measured over the
 * scalp surface (the 0.5 level of the trilinear body indicator) from the landmarks nasion,
 * inion, preauricular_left, preauricular_right and vertex. Fails for an unknown name or when a
 * landmark is missing. */
VP_API vp_status vp_1020_position(const vp_labels *v, const char *name, double xyz_mm[3]);

/* Resolves a position given as a landmark name (given, detected, measured or placed by a cap), a
 * 10-10 name (10-20 names included) or "x,y,z" in RAS mm. The point is not yet projected onto the
 * skin (vp_pad_build does that). */
VP_API vp_status vp_position_resolve(const vp_labels *v, const char *spec, double xyz_mm[3]);
/* The same for several positions on one v: *table holds the 10-10 positions once the first
 * 10-10 name needed them (NULL before; the caller frees it), so that the arcs are cast once. */
VP_API vp_status vp_position_resolve_table(const vp_labels *v, const char *spec, double (**table)[3], double xyz_mm[3]);

/* ---- the solve domain (fd_solver/electrode_domain.c) ---- */

typedef struct {
    vp_grid grid;        /* the solve box, with its own origin (RAS mm) */
    int off[3];          /* source voxel of box voxel (0,0,0); may be negative (grown box) */
    uint16_t *labels;    /* tissue id per cell; pad cells get pad_id */
    uint16_t *regions;   /* region id per cell, or NULL */
    uint16_t pad_id;     /* tissue id of the pads (the "saline" row) */
    uint8_t *owner;      /* per cell: 0, or 1 + the electrode whose pad or contact it is */
    int win_lo[3], win_n[3]; /* win_n[0] > 0: labels and owner hold only the window of cells win_lo ..
                                win_lo + win_n - 1 of grid (x fastest), for vp_pad_build on a box
                                of the file (fd_solver/solve_part_place.c); 0: the whole grid */
} vp_domain;

/* Crops v to the bounding box of its body (label != 0) grown by margin cells on every side
 * (cells beyond the source grid are air). pad_id must be a tissue id (the caller adds the
 * saline row when the volume has none). */
VP_API vp_status vp_domain_build(const vp_labels *v, int margin, uint16_t pad_id, vp_domain *d);
/* The same domain, but where the grown box lies inside the volume it is cropped in place in
 * v's own arrays, which it takes (v->labels and v->regions become NULL): for a caller that
 * frees them next, no second copy of the cells is allocated and first touched. */
VP_API vp_status vp_domain_build_taking(vp_labels *v, int margin, uint16_t pad_id, vp_domain *d);
VP_API void vp_domain_free(vp_domain *d);
/* The domain's grid and offset (d->grid, d->off) for the body's box lo .. hi of volume grid g (the
 * cells with a label, inclusive) grown by margin cells; fails when the box is empty. */
vp_status vp_domain_grid(const vp_grid *g, const int lo[3], const int hi[3], int margin, vp_domain *d);
/* Where grid index c of d's grid is stored in d's arrays: c, or its place in d's window. */
static inline size_t vp_domain_at(const vp_domain *d, size_t c)
{
    if (!d->win_n[0]) return c;
    const size_t nx = (size_t)d->grid.nx, ny = (size_t)d->grid.ny;
    const size_t i = c % nx - (size_t)d->win_lo[0], j = c / nx % ny - (size_t)d->win_lo[1],
                 k = c / (nx * ny) - (size_t)d->win_lo[2];
    return i + (size_t)d->win_n[0] * (j + (size_t)d->win_n[1] * k);
}

/* ---- pads (fd_solver/electrode_pad.c) ---- */

typedef enum { VP_PAD_RECT = 0, VP_PAD_DISC = 1 } vp_pad_shape;

typedef struct {
    vp_pad_shape shape;
    double size_mm[2];    /* rect: along t1 and t2; disc: diameter in [0] */
    double thickness_mm;  /* 0: no pad cells (the boundary condition acts on the skin) */
    double angle_deg;     /* rotation of the footprint about the skin normal */
} vp_pad_spec;

/* A cell face where a boundary condition acts: the face of `cell` on its `dir` side (+1/-1)
 * along `axis`; the cell is inside the body (or the pad), the other side is air. */
typedef struct {
    size_t cell;
    int8_t axis;
    int8_t dir;
} vp_bc_face;

typedef struct {
    double skin_mm[3];   /* the position projected onto the skin */
    double normal[3];    /* outward unit normal there */
    double t1[3], t2[3]; /* footprint axes (after --pad-angle) */
    double area_m2;      /* nominal footprint area (50x50 mm: 25 cm^2) */
    double contact_area_m2; /* the contact faces' area projected on the tangent plane (sum of
                               A_f |e_f . n|): the skin the pad really touches */
    size_t *pad;         /* pad cells */
    size_t n_pad;
    vp_bc_face *contact; /* skin faces under the footprint (skin cell side) */
    size_t n_contact;
    vp_bc_face *outer;   /* faces of the electrode surface: the pad's outer face, or the
                            contact faces when thickness is 0 */
    size_t n_outer;
} vp_pad;

/* Cells a pad of this thickness needs beyond the body (for vp_domain_build's margin). */
VP_API int vp_pad_margin(const vp_grid *g, double thickness_mm);

/* Builds pad number `index` (0-based, < 254) at position p_mm (RAS): projects p onto the skin
 * (the nearest conducting body cell with a face to the air), takes the outward normal there,
 * collects the skin faces under the footprint that are connected to that point, and grows pad
 * cells outward into the air up to the thickness, labelling them d->pad_id. Fails when p is
 * more than max(10 mm, 2 voxels) from the skin ("off the body") or when the pad would overlap or
 * touch an earlier pad. `what` names the electrode in errors. */
VP_API vp_status vp_pad_build(vp_domain *d, const float *sigma_of_id, int index, const char *what,
                       const double p_mm[3], const vp_pad_spec *spec, vp_pad *pad);
VP_API void vp_pad_free(vp_pad *pad);
/* The window of d's grid (cells lo .. hi, clipped to the grid) that vp_pad_build needs for a pad
 * at p_mm when the skin lies within reach_mm of p (at least the projection's reach): every cell
 * it reads then lies inside, so that the pad built on a domain of that window only (vp_domain's
 * win_n) is the one the whole domain gives. *reach_mm: the reach used. 0 when p is outside the
 * grid by more than the projection's reach (vp_pad_build then fails before it reads a cell). */
int vp_pad_window(const vp_grid *g, const vp_pad_spec *spec, const double p_mm[3], double *reach_mm, int lo[3],
                   int hi[3]);
/* The distance (mm) from p to the nearest conducting skin cell of d (of its window): 0 when
 * there is none. */
int vp_pad_skin_distance(const vp_domain *d, const float *sigma_of_id, const double p_mm[3], double *d_mm);

/* Area (m^2) of a face of the domain grid normal to axis. */
static inline double vp_face_area_m2(const vp_grid *g, int axis)
{
    int b = (axis + 1) % 3, c = (axis + 2) % 3;
    return g->spacing_mm[b] * g->spacing_mm[c] * 1e-6;
}

#ifdef __cplusplus
}
#endif
#endif
