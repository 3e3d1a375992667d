/* Reading and writing label volumes in every supported format, chosen by file extension:
 *   .vdb                OpenVDB (read/write; Int32Grids "labels" and "regions" + metadata)
 *   .nii .nii.gz        NIfTI-1 (read/write, libnifti; metadata in a JSON header extension, the
 *                       regions layer in BASE_regions.EXT) + ITK-SNAP and Slicer label files beside
 *   .hdr .img .img.gz   Analyze 7.5 (read)
 *   .mha                MetaImage (write; LPS, see docs/formats.md)
 *   .vti                VTK XML ImageData (write)
 * The tissue table a volume gets when read: `tissues_tsv` when given, else the one stored in
 * the file (.vdb, NIfTI written by voxphantom), else the TSV sidecar beside the file
 * (BASE.tissues.tsv), else every id found gets a generic row ("label_N", conductivity nan).
 * See docs/formats.md. */
#ifndef VP_LABELS_IO_H
#define VP_LABELS_IO_H

#include "vp_api.h"

#include <stdio.h>

#include "vp_labels.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    VP_FMT_UNKNOWN = 0,
    VP_FMT_VDB,
    VP_FMT_NIFTI,   /* .nii or .nii.gz */
    VP_FMT_ANALYZE, /* .hdr/.img(.gz) */
    VP_FMT_MHA,
    VP_FMT_VTI
} vp_format;

/* Format from a file name's extension. */
VP_API vp_format vp_format_from_path(const char *path);

/* Reads any supported label format. tissues_tsv may be NULL. The result is checked: a label id
 * absent from the tissue table is an error naming the file. */
VP_API vp_status vp_labels_read(const char *path, const char *tissues_tsv, vp_labels *out);
/* The cells lo .. hi (inclusive) of a .vdb label volume (ours: with dims metadata) as a volume of
 * their own (origin at cell lo), with the tables of vp_labels_read (tissues_tsv as there): OpenVDB
 * reads only the leaves that meet the box. With a sub-voxel geometry lo must be a multiple of 8
 * on every axis. Other formats are refused. */
VP_API vp_status vp_labels_read_box(const char *path, const char *tissues_tsv, const int lo[3], const int hi[3],
                                    vp_labels *out);
/* The voxel-to-RAS affine (3 x 4, voxel centres, mm) of the file's own voxel axes, before the
 * reader reorders them onto the RAS grid, and its voxel counts: NIfTI and Analyze from the header;
 * for the other formats, v's grid (v: the volume read from path). Frames defined on a file's voxel
 * indices (FreeSurfer's surface RAS) need it. */
VP_API vp_status vp_labels_file_affine(const char *path, const vp_labels *v, double m[3][4], int dims[3]);
/* Writes by extension, atomically (temporary file + rename); unknown extension is an error. */
VP_API vp_status vp_labels_write(const char *path, const vp_labels *v);

/* Tissue tables as TSV with header "id name r g b conductivity gabriel priority". */
VP_API vp_status vp_tissue_table_read_tsv(const char *path, vp_tissue_table *t);
VP_API vp_status vp_tissue_table_write_tsv(const char *path, const vp_tissue_table *t);
/* The same text to an open stream (no checks; names must not contain tabs). */
VP_API void vp_tissue_table_print_tsv(FILE *fp, const vp_tissue_table *t);
/* A shipped table by file name in data/ (e.g. "tissues_table51.tsv"). */
VP_API vp_status vp_tissue_table_read_shipped(const char *name, vp_tissue_table *t);

#ifdef __cplusplus
}
#endif
#endif
