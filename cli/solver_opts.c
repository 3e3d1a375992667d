/* The pad, face and solver options shared by solve and leadfield (cli/vp_solver_opts.h). */
#include "vp_solver_opts.h"

#include <math.h>
#include <string.h>

vp_status vp_cli_solver_apply(const vp_opts *o, vp_pad_spec *pad, vp_solve_config *c)
{
    const char *v;
    if ((v = vp_opts_value(o, "faces"))) {
        if (strcmp(v, "harmonic") == 0) c->faces = VP_FACES_HARMONIC;
        else if (strcmp(v, "subvoxel") == 0) c->faces = VP_FACES_SUBVOXEL;
        else return vp_error_set(VP_ERR_ARG, "--faces: '%s' is neither harmonic nor subvoxel", v);
    }
    if ((v = vp_opts_value(o, "pad-shape"))) {
        if (strcmp(v, "rect") == 0) pad->shape = VP_PAD_RECT;
        else if (strcmp(v, "disc") == 0) pad->shape = VP_PAD_DISC;
        else return vp_error_set(VP_ERR_ARG, "--pad-shape: '%s' is neither rect nor disc", v);
    }
    vp_status st;
    if ((v = vp_opts_get(o, "pad-size")) && (st = vp_pad_size_parse(v, pad))) return st;
    if ((st = vp_opts_double(o, "pad-thickness", &pad->thickness_mm)) || (st = vp_opts_double(o, "pad-sigma", &c->pad_sigma)) ||
        (st = vp_opts_double(o, "tol", &c->solve.tol)) || (st = vp_opts_int(o, "max-iter", &c->solve.max_iter)))
        return st;
    if (!(pad->thickness_mm >= 0) || !isfinite(pad->thickness_mm))
        return vp_error_set(VP_ERR_ARG, "--pad-thickness must be >= 0 mm");
    if (vp_opts_has(o, "pad-sigma") && !(c->pad_sigma > 0 && isfinite(c->pad_sigma)))
        return vp_error_set(VP_ERR_ARG, "--pad-sigma must be a conductivity > 0 S/m");
    if (!(c->solve.tol > 0 && c->solve.tol < 1)) return vp_error_set(VP_ERR_ARG, "--tol must be in (0, 1)");
    if (c->solve.max_iter < 1) return vp_error_set(VP_ERR_ARG, "--max-iter must be >= 1");
    return VP_OK;
}
