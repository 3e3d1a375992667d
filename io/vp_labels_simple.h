/* Label maps for visualisation tools, mainly written: MetaImage .mha (ITK, Slicer, VTK) and VTK
 * XML ImageData .vti (ParaView); both are also read. Axis and origin conventions in docs/formats.md. */
#ifndef VP_LABELS_SIMPLE_H
#define VP_LABELS_SIMPLE_H

#include "vp_labels.h"

/* MetaImage in ITK's LPS world: the x and y axes are reversed so that TransformMatrix is the
 * identity; MET_USHORT, zlib-compressed, with ITK-SNAP/Slicer label files beside. */
vp_status vp_mha_write_labels(const char *path, const vp_labels *v);
/* Reads a 3-D integer MetaImage (.mha, or .mhd with its data file) into out (allocated here;
 * labels only, LPS converted to RAS). */
vp_status vp_mha_read_labels(const char *path, vp_labels *out);
/* VTK XML ImageData in RAS mm: PointData array "labels" (UInt16) at voxel centres, raw
 * appended binary; also "regions" when present. */
vp_status vp_vti_write_labels(const char *path, const vp_labels *v);
/* Reads a VTK XML ImageData file (one piece; array "labels", else the active scalars, else the
 * first array, in PointData or CellData; "regions" too when present) into out (allocated here). */
vp_status vp_vti_read_labels(const char *path, vp_labels *out);

#endif
