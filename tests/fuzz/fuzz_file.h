/* Fuzz inputs as files: path-based readers (and libraries that choose the format from the file
 * name, such as libniftiio) read the bytes from memory. Each name is a symlink in a private
 * folder to /proc/self/fd/N of a memfd, so a new input is one ftruncate + pwrite, no disk. */
#ifndef VP_FUZZ_FILE_H
#define VP_FUZZ_FILE_H

#include <stddef.h>
#include <stdint.h>

/* Sets `name` (a bare file name such as "in.nii") to hold data[0..size) and returns its path.
 * Up to 4 names per process; exits on a system error (the harness is broken, not the input). */
const char *vp_fuzz_file(const char *name, const uint8_t *data, size_t size);

/* The private folder of the names (so a target can name a file beside another). */
const char *vp_fuzz_dir(void);

#endif
