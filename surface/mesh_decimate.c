/* Decimation of one closed surface: the special case of the multi-material decimator
 * (mmesh_decimate.c) where every face has the tissue behind it and the outside in front. */
#include <stdlib.h>

#include "vp_surface.h"

vp_status vp_mesh_decimate(vp_mesh *m, int32_t target_nt, vp_decimate_report *rep)
{
    vp_mmesh mm;
    mm.m = *m;
    mm.side = malloc(2 * sizeof(uint16_t) * ((size_t)m->nt + 1));
    if (!mm.side) return vp_error_set(VP_ERR_MEM, "decimate: out of memory");
    for (int32_t f = 0; f < m->nt; f++) mm.side[2 * (size_t)f] = 1, mm.side[2 * (size_t)f + 1] = 0;
    int32_t target[2] = {0, target_nt < 4 ? 4 : target_nt};
    vp_status s = vp_mmesh_decimate(&mm, target, 1, NULL, rep);
    *m = mm.m; /* compacted in place, or new arrays when it went through slabs */
    free(mm.side);
    return s;
}
