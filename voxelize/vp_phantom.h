/* Built-in phantoms: concentric spheres (the analytic test case of every head-model solver) and a
 * procedural adult head-neck-shoulders phantom with the tissues of the study's tDCS model (Fig.
 * 5.1, Table 5.1), its cortex divided into lobes and motor/somatosensory strips (Fig. 5.2).
 *
 * Both are built on the same kind of grid: isotropic voxels of res_mm whose centres lie at
 * (k + 1/2) * res_mm on every axis, so the grid is symmetric about the planes x = 0, y = 0, z = 0
 * (no voxel centre lies on them) and left and right halves are mirror images voxel for voxel.
 * Coordinates are RAS+ mm; a voxel takes the tissue of the continuous anatomy at its centre, so
 * the same anatomy appears at every resolution. See docs/phantoms.md. */
#ifndef VP_PHANTOM_H
#define VP_PHANTOM_H

#include "vp_api.h"

#include "vp_labels.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VP_PHANTOM_MAX_SHELLS 64

/* Concentric spheres centred at the origin.
 * Inputs:
 *   radii_mm  n outer radii of the shells, innermost first, strictly increasing, > 0
 *   sigma     n conductivities in S/m (>= 0), one per shell
 *   names     n tissue names, or NULL for the defaults (3 shells: brain, skull, scalp; 4: brain,
 *             csf, skull, scalp; otherwise shell1..shellN)
 *   res_mm    voxel size in mm (> 0)
 * Output: out (initialised here) with tissue ids 1..n (shell i has id i + 1, innermost 1), and
 * the landmarks nasion (0,+R,0), inion (0,-R,0), preauricular_left (-R,0,0),
 * preauricular_right (+R,0,0), vertex (0,0,+R) on the outer sphere of radius R, so that 10-20
 * electrode positions work on spheres too. */
VP_API vp_status vp_phantom_sphere(const double *radii_mm, const double *sigma, const char *const *names, int n,
                            double res_mm, vp_labels *out);

/* The procedural head-neck-shoulders phantom at voxel size res_mm, tissues from the shipped
 * data/tissues_table51.tsv, regions frontal, parietal, occipital, temporal, motor and
 * somatosensory on the grey matter, landmarks nasion, inion, preauricular_left,
 * preauricular_right, vertex, shoulder_left and shoulder_right on the skin. Origin midway
 * between the preauricular points. `out` is initialised here. */
VP_API vp_status vp_phantom_head(double res_mm, vp_labels *out);

/* Receives a volume slice by slice, k = 0 .. nz - 1 in order: the labels and regions of the
 * slice's nx * ny voxels (x fastest), valid during the call only. Non-zero stops the making. */
typedef vp_status (*vp_slice_sink)(void *ctx, int k, const uint16_t *labels, const uint16_t *regions);

/* The same head phantom made slab by slab and never held whole, for resolutions whose dense
 * volume does not fit in memory (0.25 mm: 3.6e9 voxels): meta (initialised here) receives the
 * grid, tables, geometry (narrow-band level sets), landmarks and provenance but no labels
 * (meta->labels and ->regions stay NULL); sink receives every slice in order. Memory: the
 * geometry and about 128 MB of slab buffers. vp_phantom_head is this with a sink that fills the
 * dense volume, so the two give the same labels voxel for voxel. */
VP_API vp_status vp_phantom_head_stream(double res_mm, vp_labels *meta, vp_slice_sink sink, void *ctx);

/* Region ids of the head phantom's regions layer. */
enum {
    VP_REGION_FRONTAL = 1,
    VP_REGION_PARIETAL,
    VP_REGION_OCCIPITAL,
    VP_REGION_TEMPORAL,
    VP_REGION_MOTOR,
    VP_REGION_SOMATOSENSORY
};

#ifdef __cplusplus
}
#endif
#endif
