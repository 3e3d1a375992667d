/* Temporary-file-and-rename output, shared by every writer. */
#define _POSIX_C_SOURCE 200809L
#include "vp_atomic.h"

#include <errno.h>
#include <stdatomic.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static atomic_int g_counter;

vp_status vp_atomic_begin(vp_atomic *a, const char *target)
{
    memset(a, 0, sizeof *a);
    if (!target || !*target) return vp_error_set(VP_ERR_ARG, "output: empty file name");
    size_t n = strlen(target);
    if (n >= sizeof a->target - 64) return vp_error_set(VP_ERR_ARG, "%s: file name too long", target);
    memcpy(a->target, target, n + 1);
    const char *slash = strrchr(target, '/');
    size_t dirlen = slash ? (size_t)(slash - target + 1) : 0;
    /* Checked here, for every writer, because libraries that create the file themselves (HDF5,
     * OpenVDB, OIIO) would only say "cannot create" without telling the user why. */
    char dir[sizeof a->target];
    snprintf(dir, sizeof dir, "%.*s", dirlen > 1 ? (int)dirlen - 1 : 1, dirlen ? target : "."); /* "/" or "." */
    struct stat st;
    if (stat(dir, &st) != 0)
        return vp_error_set(VP_ERR_IO, "%s: the output folder %s does not exist", target, dir);
    if (!S_ISDIR(st.st_mode)) return vp_error_set(VP_ERR_IO, "%s: %s is not a folder", target, dir);
    if (access(dir, W_OK | X_OK) != 0)
        return vp_error_set(VP_ERR_IO, "%s: the output folder %s is not writable", target, dir);
    snprintf(a->tmp, sizeof a->tmp, "%.*s.vp-tmp-%ld-%d-%s", (int)dirlen, target, (long)getpid(),
             atomic_fetch_add(&g_counter, 1), target + dirlen);
    return VP_OK;
}

vp_status vp_atomic_fopen(vp_atomic *a, const char *target)
{
    vp_status s = vp_atomic_begin(a, target);
    if (s) return s;
    a->fp = fopen(a->tmp, "wb");
    if (!a->fp) return vp_error_set(VP_ERR_IO, "%s: cannot create: %s", target, strerror(errno));
    return VP_OK;
}

vp_status vp_atomic_commit(vp_atomic *a)
{
    if (a->fp) {
        int bad = ferror(a->fp);
        bad |= fclose(a->fp) != 0;
        a->fp = NULL;
        if (bad) {
            int e = errno;
            unlink(a->tmp);
            return vp_error_set(VP_ERR_IO, "%s: write failed: %s", a->target, strerror(e));
        }
    }
    if (rename(a->tmp, a->target) != 0) {
        int e = errno;
        unlink(a->tmp);
        return vp_error_set(VP_ERR_IO, "%s: cannot rename temporary file into place: %s", a->target, strerror(e));
    }
    a->tmp[0] = '\0';
    return VP_OK;
}

void vp_atomic_abort(vp_atomic *a)
{
    if (a->fp) fclose(a->fp), a->fp = NULL;
    if (a->tmp[0]) unlink(a->tmp), a->tmp[0] = '\0';
}
