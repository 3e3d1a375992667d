/* Image stacks: the ordered list of slice files of a cryosection series, from a directory, a
 * glob pattern or a list file, ordered by the number in the file names (VHP names avfNNNNx: the
 * number, then the letter a/b/c, one 1/3 mm step each), with gap detection. */
#ifndef VP_STACK_H
#define VP_STACK_H

#include "vp_api.h"

#include "vp_error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    char *path;
    long index; /* position in the numbered sequence (VHP: 3 * NNNN + letter); -1 when unnumbered */
} vp_stack_file;

typedef struct {
    vp_stack_file *files;
    int n;
    int vhp_names; /* every file is avfNNNN[abc]: VHP numbers grow from head to feet */
    long stride;   /* the regular index step of the sequence (1 when unnumbered) */
} vp_stack;

/* Lists a stack. spec is a directory (its .png .jpg .jpeg .tif .tiff .raw files), a glob pattern
 * (contains * ? or [) or a text file with one image path per line (relative to the list file's
 * folder; '#' starts a comment). Files are ordered by their sequence number (lexically when
 * unnumbered). An empty stack, a mix of numbered and unnumbered names or a duplicate number is
 * an error naming spec. */
VP_API vp_status vp_stack_list(const char *spec, vp_stack *s);
VP_API void vp_stack_free(vp_stack *s);

/* Sequence index of a file name: VHP "avf1432a" -> 3 * 1432 + 0; otherwise the last run of
 * digits in the base name; -1 when none. *vhp is set to 1 for VHP names. */
VP_API long vp_stack_name_index(const char *path, int *vhp);

/* Gaps: positions where consecutive indices differ by more than the stride. Writes up to max
 * (index after which a gap starts, number of missing slices) pairs; returns the gap count. */
VP_API int vp_stack_gaps(const vp_stack *s, long *after, long *missing, int max);

#ifdef __cplusplus
}
#endif
#endif
