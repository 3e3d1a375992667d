/* Montage and pad objects as JSON (cJSON), for the readers of montage files and sweep specs. */
#ifndef VP_MONTAGE_JSON_H
#define VP_MONTAGE_JSON_H

#include <cjson/cJSON.h>

#include "vp_solve.h"

/* The whole of a (small) JSON file as text (*out, malloc'd); what_kind names the kind in errors. */
vp_status vp_json_file_text(const char *path, const char *what_kind, char **out);
/* {"bc", "electrodes": [...]} as in a montage file (docs/solver.md); `what` names it in errors. */
vp_status vp_montage_from_json(const cJSON *root, const char *what, const vp_pad_spec *pad_default, vp_solve_config *c);
/* "shape", "size", "thickness", "angle" of an object onto *pad (absent keys keep its values). */
vp_status vp_pad_from_json(const cJSON *o, const char *what, vp_pad_spec *pad);

#endif
