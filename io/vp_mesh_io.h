/* Reading and writing triangle meshes (core/vp_mesh.h), format chosen by file extension:
 *   .stl  STL, binary (default) or ASCII; ASCII files hold one named solid per tissue
 *   .nas .bdf  NASTRAN bulk data: GRID and CTRIA3 cards, PID = tissue id; small (8), large (16)
 *         or free field; coordinates rounded to a chosen number of decimals (3 as in the study)
 *   .obj  Wavefront OBJ (one object per tissue)   .ply  PLY (ASCII write; ASCII/binary read)
 *   .off  OFF                                     .asc  FreeSurfer ASCII surface (read only)
 * Readers check what they read: truncated files, non-finite coordinates, indices out of range
 * and empty meshes are errors naming the file. STL triangle soups are welded on exact
 * coordinates. Writers are atomic (temporary file + rename). */
#ifndef VP_MESH_IO_H
#define VP_MESH_IO_H

#include "vp_api.h"

#include "vp_mesh.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    VP_MESH_FMT_UNKNOWN = 0,
    VP_MESH_FMT_STL,
    VP_MESH_FMT_NASTRAN,
    VP_MESH_FMT_OBJ,
    VP_MESH_FMT_PLY,
    VP_MESH_FMT_OFF,
    VP_MESH_FMT_ASC
} vp_mesh_format;

typedef enum { VP_NAS_SMALL = 0, VP_NAS_LARGE, VP_NAS_FREE } vp_nas_field;

typedef struct {
    int stl_ascii;          /* 0: binary STL (default), 1: ASCII */
    vp_nas_field nas_field; /* default small field */
    int nas_decimals;       /* decimals of GRID coordinates; default 3 */
} vp_mesh_write_opts;

/* The defaults: binary STL, small-field NASTRAN with 3 decimals. */
VP_API vp_mesh_write_opts vp_mesh_write_defaults(void);

VP_API vp_mesh_format vp_mesh_format_from_path(const char *path);
/* Format from a name such as "stl", "nas", "obj" (case-insensitive); UNKNOWN when none. */
VP_API vp_mesh_format vp_mesh_format_from_name(const char *name);
/* The usual file extension of a format (without the dot). */
VP_API const char *vp_mesh_format_ext(vp_mesh_format f);

/* Reads a mesh; per-face tissue ids are set from NASTRAN PIDs and from STL solids / OBJ objects
 * (1, 2, ... in file order) when the file has several. m->name takes the first solid/object name
 * or the file's base name. */
VP_API vp_status vp_mesh_read(const char *path, vp_mesh *m);

/* Writes one mesh (opts NULL = defaults). */
VP_API vp_status vp_mesh_write(const char *path, const vp_mesh *m, const vp_mesh_write_opts *opts);
/* Writes several meshes into one file: one STL solid / OBJ object / NASTRAN PID per mesh (the
 * PID is the mesh's first tissue id when it has them, else its position 1, 2, ...). */
VP_API vp_status vp_mesh_write_many(const char *path, const vp_mesh *meshes, int n, const vp_mesh_write_opts *opts);

/* Validates a mesh read from `what`: finite coordinates, indices in range, at least one face. */
VP_API vp_status vp_mesh_validate(const vp_mesh *m, const char *what);
/* Merges nodes with bitwise-equal coordinates (STL soups) and drops unused nodes. */
VP_API vp_status vp_mesh_weld_exact(vp_mesh *m);

#ifdef __cplusplus
}
#endif
#endif
