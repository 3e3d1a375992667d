/* A leadfield on disk (HDF5, h5py-readable; layout in docs/sweep.md, "Leadfield file"): one
 * current-electrode solve per electrode against a reference, the electric field of each on the
 * brain voxels, the electrode voltages of each, and what is needed to evaluate any montage's
 * metrics by superposition without the label volume (the voxels' tissues and regions, the
 * conductivities, the pads' areas). Plain data: fd_solver/vp_leadfield.h computes and evaluates. */
#ifndef VP_LEADFIELD_IO_H
#define VP_LEADFIELD_IO_H

#include <stddef.h>
#include <stdint.h>

#include "vp_api.h"
#include "vp_error.h"
#include "vp_grid.h"
#include "vp_tissue.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VP_LEADFIELD_FORMAT "voxphantom leadfield"
#define VP_LEADFIELD_VERSION 1

typedef struct {
    int n_el;                   /* electrodes; the last one is the reference */
    char (*name)[VP_NAME_MAX];  /* as the montage files name their positions (C3, Fp2, ...) */
    double (*pos_mm)[3];        /* pad centre on the skin, RAS mm */
    double *area_m2;            /* footprint area of each pad (J_in = I_in / anodes' area) */
    double I0_A;                /* basis b: +I0 into electrode b, -I0 out of the reference */
    vp_grid grid;               /* the box the voxels index (origin = centre of its voxel 0) */
    size_t nv;                  /* stored voxels: the brain (and any region's voxels) */
    int32_t *ijk;               /* nv x 3, indices into grid */
    uint16_t *tissue;           /* nv tissue ids (of `tissues`) */
    uint16_t *region;           /* nv region ids (of `regions`), or NULL when the head has none */
    vp_tissue_table tissues;    /* id, name and conductivity (S/m) as solved */
    vp_tissue_table regions;    /* id and name */
    float *E;                   /* (n_el - 1) x nv x 3, V/m, basis by basis */
    double *V;                  /* (n_el - 1) x n_el electrode voltages (V, reference at 0) */
    int half;                   /* E is stored as IEEE half precision (read back as float) */
    /* region metrics of each basis (for users of the file; evaluation recomputes them) */
    int n_mrow;
    char (*mrow)[VP_NAME_MAX];
    double *metric;             /* (n_el - 1) x n_mrow x 4: Jz_avg, Jxy_avg (A/m^2), mean |E|, mean |J| */
    char source[1024];          /* the label volume it was computed on */
    char pad[128];              /* the pads, in words */
    int src_dims[3];            /* that volume's grid, for the "leadfield of another grid" check */
    double src_spacing_mm[3], src_origin_mm[3];
} vp_leadfield;

VP_API void vp_leadfield_init(vp_leadfield *lf);
VP_API void vp_leadfield_free(vp_leadfield *lf);
/* Writes lf to path (temporary file, then rename). */
VP_API vp_status vp_leadfield_write(const char *path, const vp_leadfield *lf);
/* Reads a file written by vp_leadfield_write; a file that is not one, of another version, whose
 * datasets disagree in size, or whose voxels' grid is not on the source volume's grid is an error
 * naming it. */
VP_API vp_status vp_leadfield_read(const char *path, vp_leadfield *lf);
/* The same, with E read only for the bases of the electrodes named in only[0 .. n_only-1]
 * (case-insensitive; the others' E stays 0): what one montage needs. only NULL: every basis. */
VP_API vp_status vp_leadfield_read_bases(const char *path, const char *const *only, int n_only, vp_leadfield *lf);

#ifdef __cplusplus
}
#endif
#endif
