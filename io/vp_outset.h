/* A set of output files written together: each goes to a temporary file (core/vp_atomic.h), and
 * all are renamed into place only when every one was written, so a command that writes a label
 * map plus its sidecars leaves either all of them or none. (A folder of files written all or nothing,
 * one rename: core/vp_outdir.h.) */
#ifndef VP_OUTSET_H
#define VP_OUTSET_H

#include "vp_atomic.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Any number of files; each entry has a block of its own, so the pointers vp_outset_add gives stay
 * valid while more are added. */
typedef struct {
    vp_atomic **files;
    int n, cap;
} vp_outset;

void vp_outset_init(vp_outset *o);
/* Adds target; with open_fp its temporary file is opened for writing (fp). *out points to the
 * entry: write to (*out)->tmp or (*out)->fp. Every set that was added to ends in vp_outset_commit or
 * vp_outset_abort, which free it. */
vp_status vp_outset_add(vp_outset *o, const char *target, int open_fp, vp_atomic **out);
/* Renames every file into place; on a failure removes what it had put in place. */
vp_status vp_outset_commit(vp_outset *o);
/* Removes every temporary file. */
void vp_outset_abort(vp_outset *o);

#ifdef __cplusplus
}
#endif
#endif
