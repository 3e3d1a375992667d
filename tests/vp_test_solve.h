/* For the C solver tests that build their own cases: a configuration with current electrodes, a
 * bare square pad (no gel: thickness 0): name, position (a point "x,y,z" in mm or a name),
 * current (A), side (mm); and a potential of their own put in place of a solve. */
#ifndef VP_TEST_SOLVE_H
#define VP_TEST_SOLVE_H

#include <stdio.h>
#include <stdlib.h>

#include "vp_fd_system.h"
#include "vp_test.h"

#include "vp_solve.h"

static inline void vp_test_bare_pad(vp_electrode_spec *e, const char *name, const char *pos, double I, double side_mm)
{
    vp_electrode_spec_default(e);
    snprintf(e->name, sizeof e->name, "%s", name);
    snprintf(e->position, sizeof e->position, "%s", pos);
    e->current_A = I;
    e->pad.shape = VP_PAD_RECT;
    e->pad.size_mm[0] = e->pad.size_mm[1] = side_mm;
    e->pad.thickness_mm = 0;
}

/* The default configuration with current electrodes, the face scheme and room for n_el pads */
static inline void vp_test_current_config(vp_solve_config *cfg, vp_face_scheme faces, int n_el)
{
    vp_solve_config_default(cfg);
    cfg->bc = VP_BC_CURRENT;
    cfg->faces = faces;
    cfg->n_el = n_el;
    cfg->el = calloc((size_t)n_el, sizeof *cfg->el);
    VP_CHECK(cfg->el != NULL);
}

/* phi_at(ctx, i, j, k, x) at every conducting domain cell (i, j, k) of sol's assembled system
 * (x: its storage index) as sol's potential (vp_solve_set_potential) */
static inline void vp_test_put_potential(vp_solution *sol, double (*phi_at)(const void *ctx, int i, int j, int k, size_t x),
                                         const void *ctx)
{
    const vp_grid *dg = &sol->dom.grid;
    double *phi = calloc(vp_fd_system_size(sol->sys), sizeof *phi);
    VP_CHECK(phi != NULL);
    if (!phi) return;
    for (int k = 0; k < dg->nz; k++)
        for (int j = 0; j < dg->ny; j++)
            for (int i = 0; i < dg->nx; i++) {
                size_t x = vp_fd_system_index(sol->sys, vp_grid_index(dg, i, j, k));
                if (x) phi[x] = phi_at(ctx, i, j, k, x);
            }
    VP_CHECK_OK(vp_solve_set_potential(sol, phi));
    free(phi);
}

#endif
