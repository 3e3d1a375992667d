/* Rounding node coordinates to the decimals a fixed-format file keeps (NASTRAN with 3
 * decimals in the study), so the written mesh can be checked again as it will be read. */
#include <math.h>

#include "vp_surface.h"

void vp_mesh_round(vp_mesh *m, int decimals)
{
    double f = pow(10.0, decimals);
    for (size_t i = 0; i < 3 * (size_t)m->np; i++) {
        double v = round(m->P[i] * f) / f;
        m->P[i] = v == 0 ? 0.0 : v;
    }
}
