/* An output folder written all or nothing: the files go into a temporary folder, and only when
 * every one was written does vp_outdir_commit put them in place, so a failed command leaves no
 * partial output (the folder-sized sibling of vp_atomic.h, for commands that write many files:
 * `surface`, `cryosim`, `solve`).
 *
 *     vp_outdir d;
 *     vp_status s = vp_outdir_begin(&d, "out", VP_OUTDIR_NEW, NULL);
 *     char path[4400];
 *     if (!s) s = vp_outdir_path(&d, "a.stl", path, sizeof path);
 *     if (!s) s = write_something(path);            // any writer, any number of files
 *     if (!s) s = vp_outdir_commit(&d);
 *     if (s) vp_outdir_abort(&d);                    // removes what was written
 *
 * Where the temporary folder is: beside the target (".vp-tmp-PID-N-NAME" in its parent) when the
 * target does not exist yet or is to be replaced as a whole, and then the commit is one rename; inside
 * the target (".vp-tmp-PID-N") when the files join an existing folder, and then the commit renames
 * each entry into the folder. Either way the temporary folder is on the target's file system. */
#ifndef VP_OUTDIR_H
#define VP_OUTDIR_H

#include <stddef.h>

#include "vp_error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    VP_OUTDIR_NEW,    /* the target must not exist or be an empty folder (cryosim) */
    VP_OUTDIR_MERGE,  /* the target may be an existing folder: its other files stay, ours replace the
                         files of the same names (surface) */
    VP_OUTDIR_REPLACE /* the target may be an earlier output (a folder holding the marker file) or an
                         empty folder, which is replaced as a whole (solve) */
} vp_outdir_mode;

typedef struct {
    char target[4096]; /* the folder, as given (trailing slashes dropped) */
    char tmp[4096];    /* the temporary folder: write into it */
    char old[4096];    /* VP_OUTDIR_REPLACE of an existing folder: where it goes during the swap */
    vp_outdir_mode mode;
    int inside; /* tmp is inside the existing target: its entries move up at the commit */
} vp_outdir;

/* Checks that target may be written in this mode (marker: VP_OUTDIR_REPLACE's file that marks an
 * earlier output, else unused) and makes the temporary folder. On failure nothing is left. */
vp_status vp_outdir_begin(vp_outdir *d, const char *target, vp_outdir_mode mode, const char *marker);
/* The path of name in the temporary folder, into buf (an error when it does not fit). */
vp_status vp_outdir_path(const vp_outdir *d, const char *name, char *buf, size_t size);
/* Puts the files in place. On a failure it removes what it had put in place and the temporary
 * folder (an existing target keeps its other files; a replaced earlier output comes back). */
vp_status vp_outdir_commit(vp_outdir *d);
/* Removes the temporary folder and everything in it, and makes the thread's last error message name
 * files by their place in the target rather than in the temporary folder. Safe after a failed
 * begin or commit, and twice. */
void vp_outdir_abort(vp_outdir *d);

#ifdef __cplusplus
}
#endif
#endif
