/* Writing float fields sampled at voxel centres (potential V, field V/m, current density A/m^2,
 * conductivity S/m: SI units) on a label volume's grid:
 *   .nii/.nii.gz  NIfTI-1 float32; a vector field is a 5-D image nx,ny,nz,1,3 (intent VECTOR),
 *                 components x,y,z (RAS) along the 5th dimension, as nibabel and ITK expect;
 *   .vdb          OpenVDB FloatGrid / Vec3SGrid per field (readable by Debian's pyopenvdb),
 *                 NaN voxels inactive (outside the body), transform as the label .vdb files.
 * Geometry conventions as for label maps (docs/formats.md): index (i,j,k) is the voxel centre
 * origin_mm + (i,j,k)*spacing_mm, lengths in mm in the file transform. Atomic writes. */
#ifndef VP_FIELDS_IO_H
#define VP_FIELDS_IO_H

#include "vp_error.h"
#include "vp_grid.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One field for vp_vdb_write_fields. */
typedef struct {
    const char *name;  /* grid name, e.g. "phi", "E", "J", "sigma" */
    int ncomp;         /* 1 (scalar, FloatGrid) or 3 (vector, Vec3SGrid) */
    const float *data; /* vp_grid_count(grid) * ncomp values, x fastest, components interleaved */
    const char *units; /* "V", "V/m", "A/m^2", "S/m" (stored as grid metadata "units") */
} vp_field;

/* Scalar field as float32 NIfTI; description goes into the header's descrip (80 chars) and
 * intent_name. NaN is written as NaN. */
vp_status vp_nifti_write_scalar(const char *path, const vp_grid *grid, const float *data, const char *description);
/* Vector field xyz (3 components interleaved per voxel) as a float32 NIfTI vector image. */
vp_status vp_nifti_write_vector(const char *path, const vp_grid *grid, const float *xyz, const char *description);
/* A float32 NIfTI field written slab by slab (io/fields_stream.c): no writer holds the whole
 * field. .nii: each component's slab at its offset; .nii.gz: one gzip member per slab and
 * component at zlib `level` (1 is the fast default the solve uses), which every gzip reader takes
 * as one stream. ncomp 1 (scalar) or 3 (vector image nx,ny,nz,1,3, intent VECTOR). Atomic. */
typedef struct vp_nifti_stream vp_nifti_stream;
vp_status vp_nifti_stream_open(vp_nifti_stream **s, const char *path, const vp_grid *grid, int ncomp,
                               const char *description, int level);
/* The next nk z slices: nx*ny*nk voxels, ncomp floats each (components interleaved, x fastest). */
vp_status vp_nifti_stream_slab(vp_nifti_stream *s, const float *data, int nk);
/* Checks that every slice came, finishes the file and renames it into place; frees s. */
vp_status vp_nifti_stream_close(vp_nifti_stream *s);
void vp_nifti_stream_abort(vp_nifti_stream *s);

/* The same for a .vdb of several fields (names, components, units as vp_field; data NULL):
 * slabs of all fields together, NaN voxels inactive, so the file holds the body only. */
typedef struct vp_vdb_fields_writer vp_vdb_fields_writer;
vp_status vp_vdb_fields_open(vp_vdb_fields_writer **w, const char *path, const vp_grid *grid, const vp_field *fields,
                             int n);
/* slab k0 .. k0 + nk - 1 of field f (nx*ny*nk*ncomp floats); any order */
vp_status vp_vdb_fields_slab(vp_vdb_fields_writer *w, int f, int k0, int nk, const float *data);
vp_status vp_vdb_fields_close(vp_vdb_fields_writer *w);
void vp_vdb_fields_abort(vp_vdb_fields_writer *w);

/* Several fields in one .vdb file; NaN voxels (any component NaN) are left inactive. */
vp_status vp_vdb_write_fields(const char *path, const vp_grid *grid, const vp_field *fields, int n);

#ifdef __cplusplus
}
#endif
#endif
