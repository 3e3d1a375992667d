/* Shared NIfTI-1 plumbing (libniftiio) for label maps and float fields: a new image on a vp_grid
 * with qform and sform both set to the RAS mm affine (voxel centres, mm units), writing through a
 * temporary file name, reading with clear errors, and turning a file's affine into a RAS grid. */
#ifndef VP_NIFTI_COMMON_H
#define VP_NIFTI_COMMON_H

#include <nifti1_io.h>

#include "vp_error.h"
#include "vp_grid.h"

/* A zero-filled image of nx,ny,nz[,1,nu] voxels of datatype (DT_UINT16, DT_FLOAT32, ...);
 * nu = 1 for a 3-D image. NULL when out of memory. */
nifti_image *vp_nifti_new(const vp_grid *g, int datatype, int nu, const char *descrip);
/* The same without the voxel array (for writers that stream the data themselves). */
nifti_image *vp_nifti_new_header(const vp_grid *g, int datatype, int nu, const char *descrip);
/* The single-file (.nii) header of nim as bytes: the 348-byte NIfTI-1 header, vox_offset 352,
 * and the 4-byte extension flag (none). */
#define VP_NIFTI_HEADER_BYTES 352
void vp_nifti_header_bytes(const nifti_image *nim, unsigned char out[VP_NIFTI_HEADER_BYTES]);
/* Writes nim to file `tmp` (whose name ends like the target's: .nii or .nii.gz picks compression);
 * `target` names the file in errors. */
/* mode is libniftiio's fopen/gzopen mode: NULL or "wb" (gzip level 6 for .gz), "wb1" for
 * level 1, which float fields want: they barely compress better at 6 and take much longer. */
vp_status vp_nifti_save(nifti_image *nim, const char *tmp, const char *target, const char *mode);
/* Reads header and data of a NIfTI-1 or Analyze 7.5 file. */
vp_status vp_nifti_open(const char *path, nifti_image **out);

/* How a file's voxel axes map onto the RAS grid: file axis a runs along RAS axis axis[a], in the
 * positive direction when sign[a] > 0. */
typedef struct {
    int axis[3];
    int sign[3];
    int identity; /* axis = {0,1,2}, sign all +1 */
} vp_nifti_orient;

/* The RAS grid of an opened image: from the sform (code > 0), else the qform (code > 0), else
 * pixdim with the origin from the Analyze/SPM "originator" field when the file has one. Oblique
 * affines are rounded to the nearest axes with a warning. */
vp_status vp_nifti_grid(const nifti_image *nim, const char *path, vp_grid *g, vp_nifti_orient *o);
/* The file's own voxel-to-RAS affine (3 x 4, voxel centres, mm) that vp_nifti_grid starts from:
 * sform, else qform, else pixdim (Analyze: x = -i, SPM originator or image centre at 0 mm). */
void vp_nifti_affine(const nifti_image *nim, double m[3][4]);
/* The same from a file's header alone, with its voxel counts. */
vp_status vp_nifti_file_affine(const char *path, double m[3][4], int dims[3]);
/* The same from a voxel-to-RAS-mm affine m (3 x 4, voxel centres) of a volume of fd voxels. */
vp_status vp_affine_grid(const double m[3][4], const int fd[3], const char *path, vp_grid *g, vp_nifti_orient *o);
/* Index into the RAS grid g of file voxel (i,j,k). */
static inline size_t vp_nifti_ras_index(const vp_grid *g, const vp_nifti_orient *o, const int fdims[3], int i, int j,
                                        int k)
{
    int f[3] = {i, j, k}, r[3];
    for (int a = 0; a < 3; a++) r[o->axis[a]] = o->sign[a] > 0 ? f[a] : fdims[a] - 1 - f[a];
    return vp_grid_index(g, r[0], r[1], r[2]);
}

/* "x.nii.gz" -> base "x", ext ".nii.gz" (also .nii, .hdr, .img, .img.gz). Returns 0 when the
 * name has none of these. */
int vp_nifti_split_name(const char *path, char *base, size_t base_size, const char **ext);

#endif
