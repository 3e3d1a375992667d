/* All-or-nothing output folders (vp_outdir.h). */
#include "vp_outdir.h"

#include <dirent.h>
#include <errno.h>
#include <ftw.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static atomic_int g_counter;

static int rm_one(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb, (void)flag, (void)ftw;
    return remove(path);
}

static void rm_tree(const char *path) { nftw(path, rm_one, 16, FTW_DEPTH | FTW_PHYS); }

/* The entries of folder dir but "." and "..": their number, and with names, a malloc'ed array of
 * malloc'ed names (*names). -1 when dir cannot be read. */
static int list_dir(const char *dir, char ***names)
{
    DIR *dp = opendir(dir);
    if (!dp) return -1;
    int n = 0, cap = 0, bad = 0;
    char **v = NULL;
    for (struct dirent *e; (e = readdir(dp));) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
        if (names && n == cap) {
            cap = cap ? 2 * cap : 64;
            char **nv = realloc(v, sizeof(char *) * (size_t)cap);
            if (!nv) {
                bad = 1;
                break;
            }
            v = nv;
        }
        if (names && !(v[n] = strdup(e->d_name))) {
            bad = 1;
            break;
        }
        n++;
    }
    closedir(dp);
    if (bad) {
        for (int i = 0; i < n; i++) free(v[i]);
        free(v);
        return -1;
    }
    if (names) *names = v;
    return n;
}

static void free_names(char **v, int n)
{
    for (int i = 0; i < n; i++) free(v[i]);
    free(v);
}

/* The folder that holds path (".", "/" or a prefix of path) into parent, its last part into base. */
static void split_path(const char *path, char *parent, size_t psize, const char **base)
{
    const char *slash = strrchr(path, '/');
    if (!slash) snprintf(parent, psize, "."), *base = path;
    else if (slash == path) snprintf(parent, psize, "/"), *base = path + 1;
    else snprintf(parent, psize, "%.*s", (int)(slash - path), path), *base = slash + 1;
}

vp_status vp_outdir_begin(vp_outdir *d, const char *target, vp_outdir_mode mode, const char *marker)
{
    memset(d, 0, sizeof *d);
    d->mode = mode;
    size_t n = target ? strlen(target) : 0;
    while (n > 1 && target[n - 1] == '/') n--;
    if (!n) return vp_error_set(VP_ERR_ARG, "output: empty folder name");
    if (n >= sizeof d->target - 128) return vp_error_set(VP_ERR_ARG, "%s: folder name too long", target);
    memcpy(d->target, target, n);
    d->target[n] = '\0';
    const char *t = d->target;
    struct stat st;
    int exists = stat(t, &st) == 0;
    if (!exists && errno != ENOENT) return vp_error_set(VP_ERR_IO, "%s: %s", t, strerror(errno));
    if (exists && !S_ISDIR(st.st_mode)) return vp_error_set(VP_ERR_IO, "%s: exists and is not a folder", t);
    if (exists && mode == VP_OUTDIR_NEW) {
        int k = list_dir(t, NULL);
        if (k < 0) return vp_error_set(VP_ERR_IO, "%s: cannot read the folder: %s", t, strerror(errno));
        if (k > 0) return vp_error_set(VP_ERR_IO, "%s: exists and is not an empty folder", t);
    }
    if (exists && mode == VP_OUTDIR_REPLACE) {
        char m[4300];
        snprintf(m, sizeof m, "%s/%s", t, marker ? marker : "");
        struct stat ms;
        if (!(marker && *marker && stat(m, &ms) == 0) && list_dir(t, NULL) != 0)
            return vp_error_set(VP_ERR_IO, "%s: exists and is not an earlier output (it holds no %s): remove it or choose another folder",
                                t, marker ? marker : "marker file");
    }
    int id = atomic_fetch_add(&g_counter, 1);
    long pid = (long)getpid();
    char parent[4096];
    const char *base;
    split_path(t, parent, sizeof parent, &base);
    d->inside = exists && mode != VP_OUTDIR_REPLACE;
    const char *home = d->inside ? t : parent; /* the folder that gets the temporary one */
    if (access(home, W_OK | X_OK) != 0)
        return vp_error_set(VP_ERR_IO, "%s: the folder %s %s", t, home, errno == ENOENT ? "does not exist" : "is not writable");
    /* (they fit: the target is at least 128 bytes shorter than the buffers) */
    int w = d->inside ? snprintf(d->tmp, sizeof d->tmp, "%s/.vp-tmp-%ld-%d", t, pid, id)
                      : snprintf(d->tmp, sizeof d->tmp, "%s/.vp-tmp-%ld-%d-%s", parent, pid, id, base);
    if (exists && mode == VP_OUTDIR_REPLACE && w < (int)sizeof d->tmp)
        w = snprintf(d->old, sizeof d->old, "%s/.vp-old-%ld-%d-%s", parent, pid, id, base);
    if (w >= (int)sizeof d->tmp) {
        d->tmp[0] = d->old[0] = '\0';
        return vp_error_set(VP_ERR_ARG, "%s: folder name too long", t);
    }
    if (mkdir(d->tmp, 0777) != 0) {
        vp_status s = vp_error_set(VP_ERR_IO, "%s: cannot create a folder in %s: %s", t, home, strerror(errno));
        d->tmp[0] = '\0';
        return s;
    }
    return VP_OK;
}

vp_status vp_outdir_path(const vp_outdir *d, const char *name, char *buf, size_t size)
{
    if ((size_t)snprintf(buf, size, "%s/%s", d->tmp, name) >= size)
        return vp_error_set(VP_ERR_ARG, "%s/%s: path too long", d->target, name);
    return VP_OK;
}

/* The commit into an existing folder: each entry renamed into it, those put in place removed again
 * when one fails. */
static vp_status commit_inside(vp_outdir *d)
{
    char **names = NULL;
    int n = list_dir(d->tmp, &names);
    if (n < 0) return vp_error_set(VP_ERR_IO, "%s: cannot read the folder: %s", d->tmp, strerror(errno));
    vp_status s = VP_OK;
    char from[8200], to[8200];
    int i = 0;
    for (; i < n && !s; i++) {
        snprintf(from, sizeof from, "%s/%s", d->tmp, names[i]);
        snprintf(to, sizeof to, "%s/%s", d->target, names[i]);
        if (rename(from, to) != 0) s = vp_error_set(VP_ERR_IO, "%s: cannot move into place: %s", to, strerror(errno));
    }
    for (int k = 0; s && k < i - 1; k++) { /* (entry i - 1 is the one that failed) */
        snprintf(to, sizeof to, "%s/%s", d->target, names[k]);
        rm_tree(to);
    }
    free_names(names, n);
    if (!s) rmdir(d->tmp);
    return s;
}

vp_status vp_outdir_commit(vp_outdir *d)
{
    if (!d->tmp[0]) return vp_error_set(VP_ERR_INTERNAL, "%s: output folder not begun", d->target);
    vp_status s = VP_OK;
    if (d->inside) s = commit_inside(d);
    else if (d->old[0]) { /* an earlier output: moved aside, and back when the swap fails */
        if (rename(d->target, d->old) != 0) s = vp_error_set(VP_ERR_IO, "%s: cannot replace: %s", d->target, strerror(errno));
        else if (rename(d->tmp, d->target) != 0) {
            s = vp_error_set(VP_ERR_IO, "%s: cannot move into place: %s", d->target, strerror(errno));
            rename(d->old, d->target);
        } else
            rm_tree(d->old);
    } else if (rename(d->tmp, d->target) != 0)
        s = vp_error_set(VP_ERR_IO, "%s: cannot move into place: %s", d->target, strerror(errno));
    if (s) vp_outdir_abort(d);
    d->tmp[0] = '\0';
    return s;
}

void vp_outdir_abort(vp_outdir *d)
{
    if (!d->tmp[0]) return;
    /* the message of a writer names its file in the temporary folder: name it in the target */
    const char *msg = vp_error_message(), *at = strstr(msg, d->tmp);
    if (at) {
        char buf[1024];
        int w = snprintf(buf, sizeof buf, "%.*s%s%s", (int)(at - msg), msg, d->target, at + strlen(d->tmp));
        vp_error_set(VP_ERR_IO, "%s%s", buf, w >= (int)sizeof buf ? "..." : "");
    }
    rm_tree(d->tmp);
    d->tmp[0] = '\0';
}
