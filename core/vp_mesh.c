/* Allocation of the plain-array triangle mesh. */
#include "vp_mesh.h"

#include <stdlib.h>
#include <string.h>

#include "vp_memory.h"

void vp_mesh_init(vp_mesh *m) { memset(m, 0, sizeof *m); }

vp_status vp_mesh_alloc(vp_mesh *m, int32_t np, int32_t nt, int with_tissue)
{
    vp_mesh_init(m);
    if (np < 0 || nt < 0) return vp_error_set(VP_ERR_ARG, "mesh: negative size");
    m->P = vp_malloc_huge(sizeof(double) * 3 * (size_t)(np ? np : 1));
    m->t = vp_malloc_huge(sizeof(int32_t) * 3 * (size_t)(nt ? nt : 1));
    m->tissue = with_tissue ? vp_calloc_huge((size_t)(nt ? nt : 1), sizeof(uint16_t)) : NULL;
    if (!m->P || !m->t || (with_tissue && !m->tissue)) {
        vp_mesh_free(m);
        return vp_error_set(VP_ERR_MEM, "mesh: cannot allocate %d nodes and %d faces", np, nt);
    }
    m->np = np, m->nt = nt;
    return VP_OK;
}

void vp_mesh_free(vp_mesh *m)
{
    free(m->P);
    free(m->t);
    free(m->tissue);
    vp_mesh_init(m);
}

vp_status vp_mesh_copy(vp_mesh *dst, const vp_mesh *src)
{
    vp_status s = vp_mesh_alloc(dst, src->np, src->nt, src->tissue != NULL);
    if (s) return s;
    memcpy(dst->P, src->P, sizeof(double) * 3 * (size_t)src->np);
    memcpy(dst->t, src->t, sizeof(int32_t) * 3 * (size_t)src->nt);
    if (src->tissue) memcpy(dst->tissue, src->tissue, sizeof(uint16_t) * (size_t)src->nt);
    memcpy(dst->name, src->name, sizeof dst->name);
    return VP_OK;
}
