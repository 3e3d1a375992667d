/* The options by which solve and leadfield set the pads, the face scheme and the solver's limits:
 * --pad-shape, --pad-size, --pad-thickness, --pad-sigma, --faces, --tol and --max-iter. Each
 * command keeps these rows in its own option table (their help and defaults differ: leadfield's
 * pads are 12 mm discs) and calls vp_cli_solver_apply once the defaults are in place. */
#ifndef VP_SOLVER_OPTS_H
#define VP_SOLVER_OPTS_H

#include "vp_cli.h"
#include "vp_solve.h"

/* The one row that reads the same in every command. */
#define VP_PAD_SIGMA_OPT_DEF {"pad-sigma", 0, "S", "pad conductivity in S/m (default: the table's saline, else 2)"}

/* The options in o (given, else the table's defaults) into *pad, c->pad_sigma, c->faces,
 * c->solve.tol and c->solve.max_iter, each checked; on a bad value the error names the option
 * ("--tol must be in (0, 1)") for the caller's usage error. */
vp_status vp_cli_solver_apply(const vp_opts *o, vp_pad_spec *pad, vp_solve_config *c);

#endif
