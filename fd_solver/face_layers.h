/* Layers between the centres (fd_solver/face_layers.c): a conductor thinner than a voxel that a
 * cut face's segment crosses between two centres of other tissues, so that no cell holds it
 * there, and its current along itself carried by the faces of the centre nearer it in resistance
 * (docs/solver.md, "Layers between the centres"). Made from the face compositions of a domain;
 * vp_face_geom.layers holds them, and the faces' conductances and responses take them. */
#ifndef VP_FACE_LAYERS_H
#define VP_FACE_LAYERS_H

#include <stddef.h>

#include "vp_error.h"
#include "vp_face_geom.h"

/* The candidates of every cut face between two conducting cells of different tissues of m's
 * domain (pads excluded), composed as m composes them, sorted by key; *out malloc'd (NULL when
 * there are none). */
vp_status vp_face_layers_build(const vp_face_geom *m, vp_face_layer **out, size_t *n);
/* The candidates of the face with key (a run of l), or an empty run: *first, return the count. */
size_t vp_face_layers_find(const vp_face_layer *l, size_t n, uint64_t key, const vp_face_layer **first);

#endif
