/* The results of a solution as JSON (cJSON), shared by solve's results.json and the sweep's
 * case records. */
#ifndef VP_SOLVE_JSON_H
#define VP_SOLVE_JSON_H

#include <cjson/cJSON.h>

#include "vp_solve.h"

/* Adds V0_V, impedance_ohm, power_W, J_in_A_per_m2, tissues (every metric and S), S_sum, regions
 * and grey_matter (percentiles, focality) to root. */
void vp_solution_results_json(const vp_solution *sol, cJSON *root);

#endif
