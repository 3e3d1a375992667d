/* Triangle mesh in the study's notation: P (#P x 3 node coordinates, mm), t (#t x 3 zero-based
 * node indices, counter-clockwise seen from outside), and an optional per-face tissue id. A mesh
 * is plain data: functions in surface/ take and return these arrays. */
#ifndef VP_MESH_H
#define VP_MESH_H

#include "vp_api.h"

#include <stdint.h>

#include "vp_error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    double *P;        /* np x 3 */
    int32_t *t;       /* nt x 3 */
    uint16_t *tissue; /* nt tissue ids, or NULL */
    int32_t np, nt;
    char name[64];    /* e.g. the tissue name; "" when none */
} vp_mesh;

VP_API void vp_mesh_init(vp_mesh *m);
/* Allocates P and t (and tissue when with_tissue) for np nodes and nt faces. */
VP_API vp_status vp_mesh_alloc(vp_mesh *m, int32_t np, int32_t nt, int with_tissue);
VP_API void vp_mesh_free(vp_mesh *m);
VP_API vp_status vp_mesh_copy(vp_mesh *dst, const vp_mesh *src);

#ifdef __cplusplus
}
#endif
#endif
