/* Splitting a multi-tissue mesh (a NASTRAN file with one PID per tissue, an STL with several
 * solids) into one mesh per tissue id, so each can be checked and meshed on its own. */
#include <stdlib.h>
#include <string.h>

#include "vp_surface.h"

vp_status vp_mesh_split_tissues(const vp_mesh *m, vp_mesh **parts_out, int *n_out)
{
    uint8_t *present = calloc(65536, 1);
    if (!present) return vp_error_set(VP_ERR_MEM, "mesh: out of memory");
    int n = 0;
    for (int32_t f = 0; m->tissue && f < m->nt; f++)
        if (!present[m->tissue[f]]) present[m->tissue[f]] = 1, n++;
    if (n <= 1) {
        free(present);
        vp_mesh *p = malloc(sizeof *p);
        if (!p) return vp_error_set(VP_ERR_MEM, "mesh: out of memory");
        vp_status s = vp_mesh_copy(p, m);
        if (s) {
            free(p);
            return s;
        }
        *parts_out = p, *n_out = 1;
        return VP_OK;
    }
    vp_mesh *parts = calloc((size_t)n, sizeof(vp_mesh));
    int32_t *map = malloc(sizeof(int32_t) * (size_t)m->np);
    vp_status s = parts && map ? VP_OK : vp_error_set(VP_ERR_MEM, "mesh: out of memory");
    int k = 0;
    for (unsigned id = 0; !s && id < 65536; id++) {
        if (!present[id]) continue;
        int32_t nt = 0, np = 0;
        for (int32_t v = 0; v < m->np; v++) map[v] = -1;
        for (int32_t f = 0; f < m->nt; f++)
            if (m->tissue[f] == id) {
                nt++;
                for (int j = 0; j < 3; j++)
                    if (map[m->t[3 * f + j]] < 0) map[m->t[3 * f + j]] = np++;
            }
        vp_mesh *p = &parts[k++];
        if ((s = vp_mesh_alloc(p, np, nt, 1))) break;
        for (int32_t v = 0; v < m->np; v++)
            if (map[v] >= 0) memcpy(p->P + 3 * (size_t)map[v], m->P + 3 * (size_t)v, sizeof(double) * 3);
        int32_t w = 0;
        for (int32_t f = 0; f < m->nt; f++)
            if (m->tissue[f] == id) {
                for (int j = 0; j < 3; j++) p->t[3 * w + j] = map[m->t[3 * f + j]];
                p->tissue[w++] = (uint16_t)id;
            }
        snprintf(p->name, sizeof p->name, "%.50s:%u", m->name, id);
    }
    free(map), free(present);
    if (s) {
        for (int i = 0; parts && i < n; i++) vp_mesh_free(&parts[i]);
        free(parts);
        return s;
    }
    *parts_out = parts, *n_out = n;
    return VP_OK;
}
