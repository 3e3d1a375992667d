/* Digital topology of a label volume, and the repair that keeps a tissue's shell closed.
 * A tissue is the union of its voxels as closed unit cubes: its components are 26-connected, its
 * cavities (the pockets of other tissue or air it encloses) 6-connected, the pair that makes the
 * Euler characteristic of the cubical complex chi = components - tunnels + cavities (Kong and
 * Rosenfeld 1989). tunnels is the genus of the tissue's boundary summed over its surfaces: a
 * closed spherical shell has 1 component, 1 cavity and genus 0; a shell with one hole is a
 * disc-like sheet, 0 cavities. */
#ifndef VP_TOPOLOGY_H
#define VP_TOPOLOGY_H

#include <stddef.h>
#include <stdint.h>

#include "vp_labels.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    uint16_t id;
    size_t voxels;
    long components, cavities, tunnels; /* Betti numbers b0, b2, b1 */
    long euler;                         /* chi = b0 - b1 + b2 */
} vp_tissue_topology;

/* Topology of every tissue of v's table that has voxels (out: n rows, malloc'd, table order). */
vp_status vp_labels_topology(const vp_labels *v, vp_tissue_topology **out, int *n);

/* Closes the shell of tissue `shell`: every voxel of a tissue in `inside` (inside[id] != 0 for
 * ids enclosed by the shell) that touches, through a face, a voxel of neither the shell nor an
 * inside tissue becomes shell. Afterwards no inside voxel touches the outside through a face, so
 * the shell is a 6-closed layer at least one voxel thick. *changed counts the voxels relabelled. */
vp_status vp_labels_close_shell(vp_labels *v, uint16_t shell, const uint8_t *inside, size_t *changed);

/* The same for a list of shells given by name, outermost first, on any label volume: the tissues
 * inside each shell are found from the volume itself (those whose voxels mostly lie out of reach
 * of the box's border when the shell, grown by one voxel to bridge its holes, blocks the way).
 * Unknown names are an error. */
vp_status vp_labels_close_shells(vp_labels *v, const char *const *names, int n, size_t *changed);

#ifdef __cplusplus
}
#endif
#endif
