/* OpenVDB's narrow-band unsigned distance of a mesh (tools::meshToUnsignedDistanceField), for
 * bench_mesh_sdf only: sampled at the voxel centres of g. */
#ifndef BENCH_UDF_BRIDGE_H
#define BENCH_UDF_BRIDGE_H

#include "vp_grid.h"
#include "vp_mesh.h"

#ifdef __cplusplus
extern "C" {
#endif

/* out[vp_grid_index(g, i, j, k)]: the distance (mm) at every voxel OpenVDB keeps active within
 * band_voxels, NaN elsewhere; *cpu_s: the CPU seconds of the conversion alone. 0 on success. */
int bench_udf_openvdb(const vp_mesh *m, const vp_grid *g, float band_voxels, float *out, double *cpu_s);

#ifdef __cplusplus
}
#endif
#endif
