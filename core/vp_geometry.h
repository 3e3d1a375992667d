/* Sub-voxel tissue geometry beside a label volume: a few named narrow-band fields (level sets,
 * mm, negative inside; core/vp_levelset.h) on the label grid, and an ordered list of rules that
 * says which tissue occupies a point from the signs of those fields against levels ("skin where
 * body > -2 mm", "csf where cavity < 0"): the first rule whose conditions all hold wins, no rule
 * means outside (id 0). This is constructive solid geometry over smooth fields, which is how
 * the built-in phantoms are defined (voxelize/phantom_*.c), how voxelized meshes are (one signed
 * distance per mesh, in priority order) and what the solver needs: along a segment between two
 * voxel centres each field is interpolated linearly, its level crossings are exact for planar
 * interfaces, and a layer thinner than a voxel lies between two crossings of two different
 * (thick, smooth) fields, so it is never lost (docs/solver.md, "Sub-voxel geometry").
 *
 * The label volume itself remains the tissue at each voxel centre for users and formats; the
 * geometry adds what lies between the centres. */
#ifndef VP_GEOMETRY_H
#define VP_GEOMETRY_H

#include "vp_api.h"

#include <stdint.h>

#include "vp_error.h"
#include "vp_grid.h"
#include "vp_levelset.h"
#include "vp_tissue.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VP_GEOM_MAX_FIELDS 64
#define VP_GEOM_MAX_COND 4
#define VP_GEOM_MAX_LEVELS 8  /* distinct levels one field is compared with */
#define VP_GEOM_MAX_PIECES 16 /* tissue pieces along one segment */
#define VP_GEOM_MAX_SHELLS 8
#define VP_GEOM_MAX_INSIDE 64 /* tissues one shell encloses */

typedef struct {
    uint8_t field;
    uint8_t above;   /* 1: holds where value > level; 0: where value < level (strict both ways) */
    float level_mm;
} vp_geom_cond;

typedef struct {
    uint16_t tissue; /* id of the label volume's tissue table; 0 = outside the body */
    uint8_t ncond;
    vp_geom_cond cond[VP_GEOM_MAX_COND];
} vp_geom_rule;

typedef struct {
    char name[VP_NAME_MAX];
    vp_levelset ls;
    int nlevel;      /* the levels the rules compare this field with (set by vp_geometry_finish) */
    float level[VP_GEOM_MAX_LEVELS];
} vp_geom_field;

/* A thin shell that the labels keep closed where the voxel centres miss it (vp_labels_close_shell,
 * voxelize/vp_topology.h): every voxel of an `inside` tissue that touches, through a face, a voxel
 * of neither the shell nor an inside tissue takes the shell's id. The geometry carries the list
 * (outermost first) so that labels made from it anew, on another grid, close the same shells. */
typedef struct {
    uint16_t tissue;
    uint16_t n_inside;
    uint16_t inside[VP_GEOM_MAX_INSIDE];
} vp_geom_shell;

typedef struct vp_geometry {
    int n[3];        /* voxels (the label grid) */
    double band_mm;  /* values are exact within this distance of every level of their field */
    int n_field;
    vp_geom_field *field;
    int n_rule;
    vp_geom_rule *rule;
    uint64_t *block_mask; /* per 8^3 block of the grid: bit f set when field f is allocated there */
    int nb[3];            /* blocks per axis of block_mask */
    int released;         /* vp_geometry_release_values: the fields' values are gone */
    int n_shell;          /* shells the labels close, outermost first (none: the labels are the rules') */
    vp_geom_shell shell[VP_GEOM_MAX_SHELLS];
} vp_geometry;

/* A tissue piece along a segment: tissue id and its length as a fraction of the segment. */
typedef struct {
    uint16_t tissue;
    float len;
} vp_geom_piece;

/* An empty geometry on an n-voxel grid whose field values are exact within band_mm of their
 * levels. */
VP_API vp_status vp_geometry_init(vp_geometry *g, const int n[3], double band_mm);
VP_API void vp_geometry_free(vp_geometry *g);
/* Frees the fields' values (the bulk of the geometry), keeping the grid, the rules, the field
 * names and the block masks, and sets g->released: for a holder done with every composition
 * (the solver once its face cache holds every face it will ask for), whose memory then goes
 * to later stages. Nothing may read a value afterwards; vp_geometry_free still frees the rest. */
VP_API void vp_geometry_release_values(vp_geometry *g);
VP_API vp_status vp_geometry_copy(vp_geometry *dst, const vp_geometry *src);
/* The geometry of the body scaled by s about any point (the grid's spacing times s): every
 * distance (values, levels, band) times s, so that the voxel fractions it gives stay the same. */
VP_API void vp_geometry_scale(vp_geometry *g, double s);

/* Adds a field whose non-constant part lies in the voxel box [lo, hi] (constant `outside`, a
 * value above every level, beyond it); *index receives its number. */
VP_API vp_status vp_geometry_add_field(vp_geometry *g, const char *name, const int lo[3], const int hi[3], float outside,
                                int *index);
VP_API int vp_geometry_find_field(const vp_geometry *g, const char *name);
/* Appends a rule (conditions on fields already added). */
VP_API vp_status vp_geometry_add_rule(vp_geometry *g, uint16_t tissue, int ncond, const vp_geom_cond *cond);
/* Appends a shell (tissue `tissue` enclosing the n_inside tissues of `inside`) to the list the
 * labels close, after the shells already there (outermost first). */
VP_API vp_status vp_geometry_add_shell(vp_geometry *g, uint16_t tissue, int n_inside, const uint16_t *inside);
/* After the fields are filled: collects each field's levels and the block masks; checks that
 * every rule's tissue is in `tissues` (or 0), and every shell's tissue and inside ids. */
VP_API vp_status vp_geometry_finish(vp_geometry *g, const vp_tissue_table *tissues);

/* Tissue id at a point whose field values are v[0..n_field-1]. */
VP_API uint16_t vp_geometry_tissue(const vp_geometry *g, const float *v);
/* Field values at voxel (i,j,k) into v (n_field entries). */
VP_API void vp_geometry_values(const vp_geometry *g, int i, int j, int k, float *v);
/* Values at a continuous voxel position (trilinear between the 8 surrounding voxels). */
VP_API void vp_geometry_values_at(const vp_geometry *g, const double ijk[3], float *v);
/* Tissue pieces along the segment from values va to values vb (each field linear in between):
 * the level crossings, sorted, with the tissue of each interval; adjacent intervals of one
 * tissue are merged. Returns the number of pieces (>= 1). */
VP_API int vp_geometry_compose(const vp_geometry *g, const float *va, const float *vb, vp_geom_piece *out);
/* The same where only the fields of `fields` can cross a level (the others' values agree at va
 * and vb): their level crossings alone are looked for. */
VP_API int vp_geometry_compose_fields(const vp_geometry *g, uint64_t fields, const float *va, const float *vb,
                                      vp_geom_piece *out);
/* 1 when any field of `mask` crosses one of its levels between va and vb. */
VP_API int vp_geometry_crosses(const vp_geometry *g, uint64_t mask, const float *va, const float *vb);
/* Bit mask of the fields allocated in the block of voxel (i,j,k) (0 beyond the grid). */
/* Whether condition c holds at value v of its field: strict on both sides, as the phantoms' own
 * definitions are (a point exactly on a level is neither above nor below it; NaN is neither). */
static inline int vp_geom_cond_at(const vp_geom_cond *c, float v)
{
    return c->above ? v > c->level_mm : v < c->level_mm;
}
static inline uint64_t vp_geometry_mask(const vp_geometry *g, int i, int j, int k)
{
    int bi = i >> VP_LS_LOG2, bj = j >> VP_LS_LOG2, bk = k >> VP_LS_LOG2;
    if ((unsigned)bi >= (unsigned)g->nb[0] || (unsigned)bj >= (unsigned)g->nb[1] || (unsigned)bk >= (unsigned)g->nb[2])
        return 0;
    return g->block_mask[(size_t)bi + (size_t)g->nb[0] * ((size_t)bj + (size_t)g->nb[1] * (size_t)bk)];
}
/* Bytes held by the fields and tables. */
VP_API size_t vp_geometry_bytes(const vp_geometry *g);

/* Labels of slice k (nx * ny ids, x fastest): the rules' tissue at every voxel centre, one
 * evaluation per block where no field varies. */
VP_API void vp_geometry_labels_slice(const vp_geometry *g, int k, uint16_t *lab);

/* The geometry on another grid of the same space (core/vp_geometry_resample.c): every field
 * interpolated trilinearly at the new voxel centres (gi: the grid g lives on, go: the new one),
 * the same names, rules, outside values and shells. A new block is allocated where its
 * interpolation reads an allocated block of g (or constants on both sides of a level) and kept
 * unless its values lie beyond band_mm on one side of every level and the voxels around it on
 * that side too; constant elsewhere (the value at its voxel (4,4,4)), as a native band holds it.
 * band_mm is what the interpolation keeps exact: the smallest distance from a level that
 * a value reading a constant of g can be proved to keep, at most g's band. Refused (VP_ERR_MEM, no
 * allocation) when the new blocks would take more than max_bytes (0: no limit). *out is malloc'd;
 * free it with vp_geometry_free and free. */
VP_API vp_status vp_geometry_resample(const vp_geometry *g, const vp_grid *gi, const vp_grid *go, double max_bytes,
                                      vp_geometry **out);

#ifdef __cplusplus
}
#endif
#endif
