/* Label maps in NIfTI-1 (.nii, .nii.gz) and Analyze 7.5 (.hdr/.img[.gz], read only). Called by
 * vp_labels_read/vp_labels_write; the scheme (regions file, JSON extension, sidecars) is in
 * docs/formats.md. */
#ifndef VP_LABELS_NIFTI_H
#define VP_LABELS_NIFTI_H

#include "vp_labels.h"

/* Reads labels, geometry and, when the file carries a voxphantom JSON extension, the tables,
 * landmarks, provenance and the regions file beside it. *has_table = 1 when the file had a
 * tissue table. */
vp_status vp_nifti_read_labels(const char *path, vp_labels *out, int *has_table);
/* Writes PATH (uint16 labels), PATH's BASE.label.txt + BASE.ctbl, and with regions also
 * BASE_regions.EXT + its sidecars; all or nothing. */
vp_status vp_nifti_write_labels(const char *path, const vp_labels *v);

#endif
