/* Atomic output: every writer writes to a temporary file beside the target and renames it into
 * place only when everything succeeded, so a failed command never leaves partial output.
 * The temporary name keeps the target's extension (".vp-tmp-PID-N-name.nii.gz"), because some
 * libraries (libnifti, OpenVDB) choose compression from the file name. */
#ifndef VP_ATOMIC_H
#define VP_ATOMIC_H

#include "vp_api.h"

#include <stdio.h>

#include "vp_error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    char target[4096];
    char tmp[4096];
    FILE *fp; /* open for writing when made by vp_atomic_fopen, else NULL */
} vp_atomic;

/* Chooses a temporary path for target (nothing is created). */
VP_API vp_status vp_atomic_begin(vp_atomic *a, const char *target);
/* vp_atomic_begin + fopen(tmp, "wb"). */
VP_API vp_status vp_atomic_fopen(vp_atomic *a, const char *target);
/* Closes fp if open (checking for write errors) and renames tmp onto target. */
VP_API vp_status vp_atomic_commit(vp_atomic *a);
/* Closes fp if open and removes tmp. Safe to call after a failed begin or twice. */
VP_API void vp_atomic_abort(vp_atomic *a);

#ifdef __cplusplus
}
#endif
#endif
