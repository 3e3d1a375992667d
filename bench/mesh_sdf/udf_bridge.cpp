// OpenVDB's unsigned distance field of a mesh on our grid (udf_bridge.h).
#include "udf_bridge.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/MeshToVolume.h>

#include <cmath>
#include <ctime>
#include <vector>

static double cpu_now()
{
    timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

extern "C" int bench_udf_openvdb(const vp_mesh *m, const vp_grid *g, float band_voxels, float *out, double *cpu_s)
{
    try {
        openvdb::initialize();
        // index (i, j, k) at origin + (i, j, k) h: our voxel centres (isotropic grids only)
        openvdb::math::Transform::Ptr xf = openvdb::math::Transform::createLinearTransform(g->spacing_mm[0]);
        xf->postTranslate(openvdb::Vec3d(g->origin_mm[0], g->origin_mm[1], g->origin_mm[2]));
        std::vector<openvdb::Vec3s> P((size_t)m->np);
        std::vector<openvdb::Vec3I> T((size_t)m->nt);
        std::vector<openvdb::Vec4I> Q;
        for (int32_t v = 0; v < m->np; v++) P[(size_t)v] = openvdb::Vec3s(m->P[3 * v], m->P[3 * v + 1], m->P[3 * v + 2]);
        for (int32_t f = 0; f < m->nt; f++)
            T[(size_t)f] = openvdb::Vec3I(m->t[3 * f], m->t[3 * f + 1], m->t[3 * f + 2]);
        const double c0 = cpu_now();
        openvdb::FloatGrid::Ptr grid = openvdb::tools::meshToUnsignedDistanceField<openvdb::FloatGrid>(*xf, P, T, Q, band_voxels);
        *cpu_s = cpu_now() - c0;
        openvdb::FloatGrid::ConstAccessor acc = grid->getConstAccessor();
        for (int k = 0; k < g->nz; k++)
            for (int j = 0; j < g->ny; j++)
                for (int i = 0; i < g->nx; i++) {
                    const openvdb::Coord c(i, j, k);
                    out[vp_grid_index(g, i, j, k)] = acc.isValueOn(c) ? acc.getValue(c) : NAN;
                }
    } catch (...) {
        return -1;
    }
    return 0;
}
