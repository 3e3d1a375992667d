/* The head phantom's sub-voxel geometry: its fields and the rules of its classification. */
#ifndef VP_PHANTOM_HEAD_GEOMETRY_H
#define VP_PHANTOM_HEAD_GEOMETRY_H

#include "vp_labels.h"

/* Builds the geometry on v's grid (v: the head phantom's labels and tissue table) and attaches
 * it to v. */
vp_status ph_head_geometry(vp_labels *v);

#endif
