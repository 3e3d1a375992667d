/* Finds shipped data files: environment override, installed copy, then the source tree. */
#include "vp_data.h"

#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

vp_status vp_data_path(const char *name, char *out, size_t out_size)
{
    const char *dirs[3] = {getenv("VP_DATA_DIR"), VP_DATA_DIR_INSTALL, VP_DATA_DIR_BUILD};
    for (int i = 0; i < 3; i++) {
        const char *dir = dirs[i];
        if (dir == NULL || dir[0] == '\0') continue;
        int n = snprintf(out, out_size, "%s/%s", dir, name);
        if (n > 0 && (size_t)n < out_size && access(out, R_OK) == 0) return VP_OK;
    }
    return vp_error_set(VP_ERR_IO, "%s: shipped data file not found (looked in $VP_DATA_DIR, %s, %s)", name,
                        VP_DATA_DIR_INSTALL, VP_DATA_DIR_BUILD);
}
