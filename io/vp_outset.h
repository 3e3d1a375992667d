/* A set of output files written together: each goes to a temporary file (core/vp_atomic.h), and
 * all are renamed into place only when every one was written, so a command that writes a label
 * map plus its sidecars leaves either all of them or none. */
#ifndef VP_OUTSET_H
#define VP_OUTSET_H

#include "vp_atomic.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VP_OUTSET_MAX 16

typedef struct {
    vp_atomic files[VP_OUTSET_MAX];
    int n;
} vp_outset;

void vp_outset_init(vp_outset *o);
/* Adds target; with open_fp its temporary file is opened for writing (fp). *out points to the
 * entry: write to (*out)->tmp or (*out)->fp. */
vp_status vp_outset_add(vp_outset *o, const char *target, int open_fp, vp_atomic **out);
/* Renames every file into place; on a failure removes what it had put in place. */
vp_status vp_outset_commit(vp_outset *o);
/* Removes every temporary file. */
void vp_outset_abort(vp_outset *o);

#ifdef __cplusplus
}
#endif
#endif
