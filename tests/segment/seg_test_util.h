/* Shared step of the segmentation tests in C: running the voxphantom command (the annotated
 * slices of the acceptance tests are chosen in test_segment_phantom.py). */
#ifndef SEG_TEST_UTIL_H
#define SEG_TEST_UTIL_H

#include <stdio.h>
#include <stdlib.h>

/* Runs `$VP_BIN args` through the shell; returns its exit status. */
static inline int seg_run(const char *args)
{
    const char *bin = getenv("VP_BIN");
    char cmd[20000];
    snprintf(cmd, sizeof cmd, "%s %s", bin ? bin : "voxphantom", args);
    fprintf(stderr, "+ voxphantom %s\n", args);
    int r = system(cmd);
    return r == -1 ? -1 : (r >> 8) & 0xff;
}

#endif
