/* One pass of vp_labels_close_shell (vp_topology.h) over part of a volume held as a slab of
 * z slices, for the phantoms that are made and written slab by slab: a pass reads only a voxel's
 * six face neighbours, so the passes of several shells, applied one after the other to a slab
 * with a halo of one slice per pass, give the whole volume's result on the slab's inner slices. */
#ifndef VP_CLOSE_SHELL_SLAB_H
#define VP_CLOSE_SHELL_SLAB_H

#include <stddef.h>
#include <stdint.h>

#include "vp_grid.h"

/* lab: slices b0 .. of grid g (x fastest), at least through slice m1 (or the grid's last);
 * relabels as `shell` every voxel of slices m0 .. m1 - 1 (m0 > b0 unless m0 = 0) whose
 * tissue is inside and that touches through a face a voxel of neither shell nor an inside
 * tissue (outside the grid counts as outside). mark: scratch of (m1 - m0) slices. Returns the
 * number of voxels relabelled. */
size_t vp_close_shell_slab(const vp_grid *g, uint16_t *lab, int b0, int m0, int m1, uint16_t shell, const uint8_t *inside,
                           uint8_t *mark);

#endif
