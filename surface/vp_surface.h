/* Closed tissue surfaces and the mesh toolkit, on plain arrays in the study's notation
 * (core/vp_mesh.h: P #P x 3 nodes in mm, t #t x 3 faces, counter-clockwise seen from outside).
 *   extract.c          label grid -> every interface once (multi-material marching tetrahedra)
 *   mmesh.c            the multi-material surface: junctions, each tissue's closed surface
 *   mmesh_prune.c      label-level removal of small components (healing before extraction)
 *   mesh_topology.c    edges, fans, components, radix sort (shared by check, heal, smoothing)
 *   mesh_check.c       the manifold / orientation / quality report of `voxphantom check`
 *   mesh_report.c      that report as text and JSON
 *   mesh_intersect.c   triangle-triangle crossings over a uniform grid, ray parity, Hausdorff
 *   mesh_clearance.c   near contacts that rounding could turn into crossings (the decimator's)
 *   mesh_heal.c        healing of a triangle soup
 *   mesh_smooth.c      Laplace, Taubin and HC smoothing with the junction rule
 *   mesh_untangle.c    smoothed nodes put back until no face crosses
 *   mmesh_decimate.c   the decimator's entries (quadric edge collapse; its parts:
 *                      decimate_internal.h, decimate_*.c, cand_queue.c);
 *                      mesh_decimate.c its one-tissue case
 *   mesh_split.c       a multi-tissue mesh -> one mesh per tissue
 *   mesh_round.c       coordinates rounded to a file's decimals
 *   surface_make.c     the chain: prune, extract, flatten, smooth, decimate, each tissue, check
 *   surface_set.c      the tissues asked for, their surfaces named and checked against each other
 *   surface_write.c    a set of surfaces written into a folder, all or nothing
 * See docs/surface.md. */
#ifndef VP_SURFACE_H
#define VP_SURFACE_H

#include "vp_api.h"

#include <stdint.h>
#include <stdio.h>

#include "vp_geometry.h"
#include "vp_grid.h"
#include "vp_mesh.h"
#include "vp_mesh_io.h"
#include "vp_tissue.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- extraction ---------------------------------------------------------------------------- */

/* Surface of the voxels whose id is `id` in ids (a grid g volume, x fastest; outside the grid
 * counts as id 0): tissue id's part of vp_mmesh_extract (the same faces, computed over the
 * tissue's bounding box only). Output: out (initialised here), a closed, outward-oriented
 * 2-manifold with every voxel centre of the tissue inside and every other one outside. Two
 * tissues' surfaces share their nodes and faces where the tissues touch and never cross (see
 * docs/surface.md). A tissue with no voxels gives an empty mesh (nt = 0). out->tissue = id. */
VP_API vp_status vp_surface_extract(const uint16_t *ids, const vp_grid *g, uint16_t id, vp_mesh *out);

/* ---- checks -------------------------------------------------------------------------------- */

#define VP_QHIST_BINS 10

typedef struct {
    int32_t triangles, nodes;
    int64_t boundary_edges;       /* edges with one face (holes) */
    int64_t nonmanifold_edges;    /* edges with more than two faces */
    int64_t nonmanifold_vertices; /* vertices whose faces form more than one fan */
    int64_t duplicate_faces;      /* faces on the same three nodes as an earlier face */
    int64_t degenerate_faces;     /* repeated node or zero area */
    int64_t inconsistent_edges;   /* manifold edges whose two faces run the same way */
    int64_t self_intersections;   /* pairs of faces crossing each other */
    int64_t unused_nodes;
    int components;
    int inward_components;        /* closed components whose normals point inward (ray parity) */
    double signed_volume_mm3;     /* < 0 means inward normals overall */
    double area_mm2, mean_area_mm2;
    double q_min, q_mean;         /* q = 2 r_in / r_out, 1 for equilateral */
    int64_t q_hist[VP_QHIST_BINS];/* counts of q in [0,0.1), [0.1,0.2), ... [0.9,1] */
    long genus;                   /* sum over components of (2 - chi)/2, when closed and manifold */
} vp_mesh_report;

/* Full check (self-intersections included). */
VP_API vp_status vp_mesh_check(const vp_mesh *m, vp_mesh_report *r);
/* Number of defects in a report (0 = a closed, outward, intersection-free 2-manifold). */
VP_API int64_t vp_mesh_report_defects(const vp_mesh_report *r);

/* The report as a JSON object (cJSON; the caller owns it), and as the text lines of `check`. */
struct cJSON;
struct cJSON *vp_mesh_report_json(const vp_mesh_report *r, const char *name);
VP_API void vp_mesh_report_print(FILE *fp, const vp_mesh_report *r, const char *name);

/* Triangle quality q = 2 r_in / r_out = (b+c-a)(c+a-b)(a+b-c)/(abc) (study Eq. 2.2). */
VP_API double vp_tri_quality(const double *a, const double *b, const double *c);
/* Signed enclosed volume (mm^3, divergence theorem) and area (mm^2). */
VP_API double vp_mesh_volume(const vp_mesh *m);
VP_API double vp_mesh_area(const vp_mesh *m);

/* Ray parity (study 2.3.8): 1 when point p is inside the closed mesh (odd number of crossings
 * of a ray with a fixed irrational direction; Moller-Trumbore). */
VP_API int vp_mesh_point_inside(const vp_mesh *m, const double p[3]);

/* Pairs of faces of m that cross each other (faces that share nodes, or only touch, or are
 * coplanar and coincident, do not count). Uniform grid index; OpenMP. */
VP_API vp_status vp_mesh_self_intersections(const vp_mesh *m, int64_t *pairs);
/* Pairs (face of a, face of b) that cross; coincident shared faces do not count. */
VP_API vp_status vp_mesh_intersections(const vp_mesh *a, const vp_mesh *b, int64_t *pairs);
/* All at once: counts[i * n + j] for i < j are the crossing pairs between meshes i and j,
 * counts[i * n + i] the self-intersections of mesh i (n*n entries; one grid for all). */
VP_API vp_status vp_mesh_crossings(const vp_mesh *const *meshes, int n, int64_t *counts);
/* Hausdorff distance (mm) between the node sets of a and b measured to the other's surface
 * (symmetric, nodes to nearest triangle). */
VP_API vp_status vp_mesh_hausdorff(const vp_mesh *a, const vp_mesh *b, double *dist_mm);

/* ---- healing ------------------------------------------------------------------------------- */

typedef struct {
    double merge_tol_mm;       /* nodes closer than this are merged (default 1e-6) */
    double min_component_frac; /* drop components with fewer faces than this fraction of the
                                  largest (default 0.01) */
    int fill_holes;            /* default 1 */
} vp_heal_opts;

typedef struct {
    int64_t merged_nodes, dropped_degenerate, dropped_duplicate, dropped_components_faces,
        split_vertices, nonmanifold_faces_removed, holes_filled, flipped_faces;
} vp_heal_report;

VP_API vp_heal_opts vp_heal_defaults(void);
/* Heals m in place: merge duplicate nodes, drop degenerate and duplicate faces, drop small
 * components (which removes fins hanging off non-manifold edges), remove faces left on
 * non-manifold edges, fill holes, split non-manifold vertices, orient each component
 * consistently and outward (ray parity). r may be NULL. */
VP_API vp_status vp_mesh_heal(vp_mesh *m, const vp_heal_opts *o, vp_heal_report *r);

/* ---- decimation ---------------------------------------------------------------------------- */

typedef struct {
    double q_min_before, q_min_after;
    int32_t nt_before, nt_after;
} vp_decimate_report;

/* How the decimator schedules its work (vp_mmesh_decimate, vp_mmesh_flatten). */
typedef struct {
    int batch;        /* candidates tested at once, in parallel, in the whole-mesh quadric passes (default
                         64, 1 to 1024): any size gives the same mesh, 1 tests each candidate just before
                         it is taken */
    int32_t slab_min; /* above this many faces the flat stage and the first quadric pass run on four
                         z-slabs at once (default 300000); it changes the collapses made, the number of
                         threads does not */
    double max_error_mm; /* refuse a collapse whose quadric error (area-weighted squared distance to the
                            planes of the faces it merges, per unit area) exceeds this squared, so a
                            tissue that cannot reach its target without moving an interface further stops
                            above it; 0 (default): no bound */
} vp_decimate_opts;

VP_API vp_decimate_opts vp_decimate_defaults(void);

/* Quadric edge collapse (Garland & Heckbert 1997) down to target_nt faces, in up to three passes
 * (4x, 2x, 1x the target). A collapse is refused when it would break the link condition
 * (non-manifold result), flip a face, make a face of quality below min(0.2, the worst quality
 * around the edge), or make a new face cross another face. r may be NULL. */
VP_API vp_status vp_mesh_decimate(vp_mesh *m, int32_t target_nt, vp_decimate_report *r);

/* ---- smoothing ----------------------------------------------------------------------------- */

typedef enum { VP_SMOOTH_LAPLACE = 0, VP_SMOOTH_TAUBIN, VP_SMOOTH_HC } vp_smooth_method;

/* iters iterations. Parameters: Laplace p1 = lambda (0.5); Taubin p1 = lambda (0.5),
 * p2 = mu (-0.53); HC (Vollmer, Mencl & Mueller 1999) p1 = alpha (0.1), p2 = beta (0.6).
 * Pass NAN for a default. */
VP_API vp_status vp_mesh_smooth(vp_mesh *m, vp_smooth_method method, int iters, double p1, double p2);
/* "hc:2", "taubin:10", "laplace:3" -> method and iterations. */
VP_API vp_status vp_smooth_parse(const char *spec, vp_smooth_method *method, int *iters);

/* Splits a mesh with per-face tissue ids into one mesh per id (ascending; nodes renumbered,
 * name "NAME:ID"). A mesh without ids, or with one id, gives one copy. */
VP_API vp_status vp_mesh_split_tissues(const vp_mesh *m, vp_mesh **parts, int *n);

/* Rounds node coordinates to `decimals` decimals (what a NASTRAN file keeps). */
VP_API void vp_mesh_round(vp_mesh *m, int decimals);

/* ---- multi-material surfaces ---------------------------------------------------------------- */

/* Every interface between two tissues (or a tissue and the outside, id 0) stored once, with the
 * tissue on each side, so that smoothing and decimation move a shared interface for both tissues
 * at once and tissue surfaces can never cross or open a gap (docs/surface.md).
 * Face f has side[2f] = the tissue behind it (its normal points away from it) and side[2f+1] =
 * the tissue in front (0 = outside every tissue). Tissue T's closed surface is its faces with
 * side[2f] == T as they are plus those with side[2f+1] == T reversed (vp_mmesh_tissue).
 * Junctions: an edge is a junction edge when its faces are not exactly two faces with the same
 * side pair; a node is regular (on no junction edge), a curve node (on exactly two junction
 * edges), or a corner (any other count). Smoothing moves a curve node only along its curve and
 * never a corner; decimation collapses a curve node only along its curve and never a corner. */
typedef struct {
    vp_mesh m;       /* P, t (m.tissue unused) */
    uint16_t *side;  /* 2 per face */
} vp_mmesh;

enum { VP_MM_REGULAR = 0, VP_MM_CURVE = 1, VP_MM_CORNER = 2 };

VP_API void vp_mmesh_init(vp_mmesh *mm);
VP_API void vp_mmesh_free(vp_mmesh *mm);
/* Every interface of the label grid (outside the grid counts as id 0), by multi-material
 * marching tetrahedra on the Kuhn split of every cube with the separating surface of Nielson &
 * Franke 1997: nodes at midpoints of tetrahedron edges between different ids, at centroids of
 * triangles with three ids and of tetrahedra with four. Each face has side[2f] < side[2f+1].
 * Every tissue's surface taken from it is a closed, outward 2-manifold (docs/surface.md). */
VP_API vp_status vp_mmesh_extract(const uint16_t *ids, const vp_grid *g, vp_mmesh *out);
/* Node kinds (VP_MM_*), one per node (np bytes, caller allocates). */
VP_API vp_status vp_mmesh_node_kinds(const vp_mmesh *mm, uint8_t *kind);
/* The closed surface of tissue id (out initialised here; faces oriented outward from the tissue,
 * unused nodes dropped, out->tissue = id, name left ""); an absent tissue gives nt = 0. */
VP_API vp_status vp_mmesh_tissue(const vp_mmesh *mm, uint16_t id, vp_mesh *out);
/* Smoothing of every interface at once with the junction rule above (parameters as
 * vp_mesh_smooth): a regular node moves towards all its neighbours, a curve node towards its two
 * neighbours on the curve, a corner stays. vp_mesh_smooth is the case of one tissue. */
VP_API vp_status vp_mmesh_smooth(vp_mmesh *mm, vp_smooth_method method, int iters, double p1, double p2);
/* Quadric edge collapse of every interface at once (the rules of vp_mesh_decimate, the junction
 * rule above, and no collapse that makes any tissue's surface non-manifold or makes any two faces
 * cross). target_nt[id] (for id in 0..max_id) is the number of faces tissue id's surface should
 * keep (<= 0: no limit for that tissue; a collapse proceeds only while every tissue whose surface
 * it removes faces from is above its target). o: NULL for the defaults. r may be NULL; it reports
 * the whole mesh. */
VP_API vp_status vp_mmesh_decimate(vp_mmesh *mm, const int32_t *target_nt, int max_id, const vp_decimate_opts *o,
                            vp_decimate_report *r);
/* Exact reduction of flat regions and straight creases (the first stage of vp_mmesh_decimate, on
 * its own): regular nodes whose faces lie in one plane, or in two planes meeting on a straight line
 * through the node, go into a neighbour in those planes when the re-triangulated faces stay positively
 * oriented and of quality >= min(0.2, the worst around), with the decimator's link conditions. Every
 * interface keeps its point set, so no crossing can appear; best called right after extraction,
 * before smoothing destroys flatness. o: NULL for the defaults. removed (may be NULL): faces removed. */
VP_API vp_status vp_mmesh_flatten(vp_mmesh *mm, const vp_decimate_opts *o, int64_t *removed);
/* Every node extraction put at the midpoint of an edge between two voxel centres of labels a != b
 * (lab: the labels the mesh was extracted from, on grid g) moved along the edge to where geo's
 * tissue pieces go from a to b (the middle of what lies between, where a thinner layer does),
 * clamped to [tmin, 1 - tmin] of the edge (to the clamp at b where the whole edge is a's tissue, at
 * a where it is b's); nodes whose edge the geometry neither takes from a to b nor has wholly a or b,
 * and the centroid nodes where three or more tissues meet, stay (mmesh_fit.c: why no face can then
 * cross another). moved (may be NULL): the nodes moved. */
VP_API vp_status vp_mmesh_fit_geometry(vp_mmesh *mm, const uint16_t *lab, const vp_grid *g, const vp_geometry *geo,
                                       double tmin, int64_t *moved);

/* ---- the chain ------------------------------------------------------------------------------ */

/* The conditioning chain: label-level healing (vp_surface_prune_labels), one multi-material
 * extraction, smoothing and decimation of the shared mesh, then each tissue's surface and check. */
typedef struct {
    int smooth_iters;            /* 0: no smoothing */
    vp_smooth_method smooth;     /* default HC */
    int32_t target_triangles;    /* > 0: decimate to this many faces */
    double reduction;            /* in (0,1): decimate to this fraction of the faces (when no target) */
    int heal;                    /* default 1: label-level removal of components under 1 % */
    const vp_geometry *geometry; /* the labels' sub-voxel geometry, or NULL: where set, the extracted
                                    nodes are fitted onto it (vp_mmesh_fit_geometry) */
} vp_surface_opts;

typedef struct {
    int32_t nt_extracted;
    double q_min_extracted, q_min_final;
    double volume_voxels_mm3;     /* the tissue's voxel volume */
    vp_mesh_report report;        /* of the final mesh */
    double seconds_extract, seconds_heal, seconds_smooth, seconds_decimate;
} vp_surface_info;

VP_API vp_surface_opts vp_surface_defaults(void);
/* The chain for the n tissues sel[] of ids (grid g) at once into out[0..n) (initialised here);
 * only the faces with a selected tissue on a side are kept, so where a selected tissue's
 * neighbours change the junction rule holds the curve. Targets (target_triangles, reduction) are
 * per tissue. info (n entries) may be NULL; the stage times in it are those of the whole chain,
 * nt_extracted / q_min_extracted the tissue's faces right after extraction. A program that runs it
 * on large grids calls vp_tune_allocator (core/vp_memory.h) first: its passes allocate and free
 * arrays of hundreds of MB, and reusing them saves seconds of page faults. */
VP_API vp_status vp_surfaces_make(const uint16_t *ids, const vp_grid *g, const uint16_t *sel, int n, const vp_surface_opts *o,
                           vp_mesh *out, vp_surface_info *info);
/* Label-level healing before extraction: every component of a tissue (14-neighbourhood of the
 * Kuhn split, as the extraction connects voxels) smaller than min_frac of that tissue's largest
 * component is given to the id that borders it most; id 0 is left alone. moved may be NULL. */
VP_API vp_status vp_surface_prune_labels(uint16_t *ids, const vp_grid *g, double min_frac, int64_t *moved_voxels);
/* Label-level sealing before extraction (label_seal.c): every edge or corner contact between two
 * voxels of one id gets a face-connected path inside its square or cube (voxels in between given
 * to that id, from bulkier ids), so each tissue's surface has the topology of its voxels taken as
 * closed cubes (what `info --topology` reports). moved may be NULL. */
VP_API vp_status vp_surface_seal_labels(uint16_t *ids, const vp_grid *g, int64_t *moved_voxels);
/* The chain for one tissue (vp_surfaces_make with n = 1); info may be NULL. */
VP_API vp_status vp_surface_make(const uint16_t *ids, const vp_grid *g, uint16_t id, const vp_surface_opts *o, vp_mesh *out,
                          vp_surface_info *info);

/* ---- a set of surfaces ------------------------------------------------------------------------ */

/* What `voxphantom surface` makes before it writes: one surface per tissue (or region) asked for
 * that has voxels, checked on its own and against every other. */
typedef struct {
    int n;
    uint16_t *id;          /* n: the tissue (or region) id of each surface */
    vp_mesh *meshes;       /* n: named after the table's tissue, or "idN" for an id it lacks */
    vp_surface_info *info; /* n */
    int64_t *crossings;    /* n x n: [i n + j] the face pairs where surfaces i and j cross; the diagonal
                              is 0 (each surface's self-intersections are in its info.report) */
    int64_t defects;       /* every report's defects plus every crossing */
    double seconds;        /* of the chain (vp_surfaces_make) */
} vp_surface_set;

VP_API void vp_surface_set_init(vp_surface_set *s);
VP_API void vp_surface_set_free(vp_surface_set *s);
/* The set for the ids only[0..n_only) of ids (grid g; only NULL: every id present but 0, at most
 * 1024 surfaces), their names from tab: an id without voxels is warned about and skipped, none left
 * is an error ("no tissue to mesh"); the chain (vp_surfaces_make) for all of them at once, then the
 * crossings between every two (each pair that crosses warned about). s is initialised here and
 * left empty on an error. */
VP_API vp_status vp_surface_set_make(const uint16_t *ids, const vp_grid *g, const vp_tissue_table *tab, const uint16_t *only,
                                     int n_only, const vp_surface_opts *o, vp_surface_set *s);

/* ---- writing -------------------------------------------------------------------------------- */

typedef struct {
    vp_mesh_format formats[8]; /* the formats written (default STL) */
    int n_formats;
    vp_mesh_write_opts write;  /* STL ASCII or binary, NASTRAN field format and decimals */
    int combined;              /* also all surfaces in one file per format (tissues.EXT) */
} vp_surfaces_write_opts;

VP_API vp_surfaces_write_opts vp_surfaces_write_defaults(void);
/* Writes the n surfaces ms[] into folder dir, all of them or none (core/vp_outdir.h: dir is made
 * when missing; an existing one keeps its other files and has those of the same names replaced):
 * NAME.EXT for each surface (its name) and format, and with combined tissues.EXT holding them all.
 * A NASTRAN file is written from a copy rounded to its decimals and checked again; a copy the
 * rounding broke is healed (nodes merged within half a unit of the last decimal) and rounded again.
 * nas_defects (may be NULL): the defects the checks of the surfaces' own NASTRAN files still find. */
VP_API vp_status vp_surfaces_write(const vp_mesh *ms, int n, const char *dir, const vp_surfaces_write_opts *o,
                            int64_t *nas_defects);

#ifdef __cplusplus
}
#endif
#endif
