/* Leadfields: one current-electrode solve per electrode of a cap against a reference, with every
 * pad of the cap on the head in every solve, so that any montage on those electrodes is the exact
 * superposition of the basis solves (the unused pads are floating saline pads, as in a direct
 * solve of that montage with all pads present). The file is io/vp_leadfield_io.h's; the layout
 * and the method are in docs/sweep.md. */
#ifndef VP_LEADFIELD_H
#define VP_LEADFIELD_H

#include "vp_api.h"
#include "vp_leadfield_io.h"
#include "vp_solve.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    char (*pos)[128];        /* the electrodes' positions (10-10 names, landmarks or x,y,z mm) */
    int n;
    const char *reference;   /* one of pos, or another position (then added) */
    vp_pad_spec pad;         /* every electrode's pad */
    vp_solve_config base;    /* faces, solver options, pad conductivity */
    int half;                /* store E in half precision */
    int progress;            /* a progress line on the terminal */
} vp_leadfield_opts;

/* The leadfield of v (read from labels_path, for the record) into lf. */
VP_API vp_status vp_leadfield_compute(const vp_labels *v, const char *labels_path, const vp_leadfield_opts *o, vp_leadfield *lf);

/* The montage m (electrodes named by the leadfield's positions, currents summing to zero) by
 * superposition: sol gets the electrodes with their voltages, V0, impedance, power and J_in, and
 * the metrics of the brain tissues and regions (the same code as solve's, on the stored voxels);
 * per-tissue power and S need the whole body and are left NaN. magE (may be NULL) receives |E|
 * on lf->grid (0 outside the stored voxels, malloc'd). Free sol with vp_solution_free. */
VP_API vp_status vp_leadfield_eval(const vp_leadfield *lf, const vp_solve_config *m, vp_solution *sol, float **magE);

#ifdef __cplusplus
}
#endif
#endif
