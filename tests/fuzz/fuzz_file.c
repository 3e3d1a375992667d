/* Fuzz inputs as memfd-backed files (see fuzz_file.h). */
#include "fuzz_file.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#define MAX_FILES 4

static struct {
    char name[64];
    char path[512];
    int fd;
} files[MAX_FILES];
static int n_files;
static char dir[256];

static void die(const char *what)
{
    perror(what);
    abort();
}

static void cleanup(void)
{
    for (int i = 0; i < n_files; i++) unlink(files[i].path);
    if (dir[0]) rmdir(dir);
}

const char *vp_fuzz_dir(void)
{
    if (!dir[0]) {
        const char *tmp = getenv("TMPDIR");
        snprintf(dir, sizeof dir, "%s/vp-fuzz-XXXXXX", tmp && tmp[0] ? tmp : "/tmp");
        if (!mkdtemp(dir)) die("vp_fuzz_dir: mkdtemp");
        atexit(cleanup);
    }
    return dir;
}

const char *vp_fuzz_file(const char *name, const uint8_t *data, size_t size)
{
    int i = 0;
    while (i < n_files && strcmp(files[i].name, name) != 0) i++;
    if (i == n_files) {
        if (n_files == MAX_FILES || strlen(name) >= sizeof files[i].name) die("vp_fuzz_file: too many names");
        snprintf(files[i].name, sizeof files[i].name, "%s", name);
        snprintf(files[i].path, sizeof files[i].path, "%s/%s", vp_fuzz_dir(), name);
        files[i].fd = memfd_create(name, 0);
        if (files[i].fd < 0) die("vp_fuzz_file: memfd_create");
        char target[64];
        snprintf(target, sizeof target, "/proc/self/fd/%d", files[i].fd);
        if (symlink(target, files[i].path) != 0) die("vp_fuzz_file: symlink");
        n_files++;
    }
    if (ftruncate(files[i].fd, 0) != 0) die("vp_fuzz_file: ftruncate");
    for (size_t done = 0; done < size;) {
        ssize_t w = pwrite(files[i].fd, data + done, size - done, (off_t)done);
        if (w <= 0) die("vp_fuzz_file: pwrite");
        done += (size_t)w;
    }
    return files[i].path;
}
