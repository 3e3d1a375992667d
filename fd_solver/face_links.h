/* Edge links (fd_solver/face_links.c): a conductance between two cells of one tissue that
 * touch only through an edge, where a thin conductor runs on through the corner of the two
 * cells beside that edge (docs/solver.md, "Edge links"). Made from the volume's sub-voxel
 * geometry, once per domain; the system takes them with vp_fd_system_set_links. */
#ifndef VP_FACE_LINKS_H
#define VP_FACE_LINKS_H

#include <stddef.h>
#include <stdint.h>

#include "vp_electrode.h"
#include "vp_error.h"
#include "vp_geometry.h"

typedef struct vp_face_links {
    size_t n;
    size_t *a, *c;  /* the two cells (grid indices of the domain), a < c */
    float *w;       /* the link's conductance per conductivity (m): g = sigma[t] * w */
    uint16_t *t;    /* the tissue of both cells */
    uint16_t *tb;   /* 2 per link: the tissues of the two cells beside the edge */
} vp_face_links;

/* The links of domain dom (its cells' tissues as the solve has them) from geometry geo (values
 * still held), with the conductivities sigma_of_id (S/m per tissue id), which decide where a
 * tissue is the better conductor. */
vp_status vp_face_links_build(const vp_geometry *geo, const vp_domain *dom, const float *sigma_of_id, vp_face_links *out);
/* The conductances (S) of the links for conductivities sigma_of_id, into g (l->n entries). */
void vp_face_links_g(const vp_face_links *l, const float *sigma_of_id, float *g);
/* The faces round the edges of l's links that conduct (g[q] > 0; each link's four: its two
 * cells' faces to the two cells beside its edge), as vp_face_geom.linked wants them: sorted keys
 * (3 * lower cell + axis) << 1 | 1 where the link's tissue is the upper cell's; *keys malloc'd
 * (NULL when there are none). */
vp_status vp_face_links_faces(const vp_face_links *l, const float *g, const vp_domain *dom, uint64_t **keys, size_t *n);
void vp_face_links_free(vp_face_links *l);

#endif
