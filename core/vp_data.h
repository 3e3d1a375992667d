/* Locating the data files shipped with voxphantom (tissue tables in data/). */
#ifndef VP_DATA_H
#define VP_DATA_H

#include "vp_api.h"

#include <stddef.h>

#include "vp_error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Full path of shipped file `name` (e.g. "tissues_table51.tsv"): $VP_DATA_DIR, then the
 * installed data directory, then the source tree's data/. Fails when none has it. */
VP_API vp_status vp_data_path(const char *name, char *out, size_t out_size);

#ifdef __cplusplus
}
#endif
#endif
