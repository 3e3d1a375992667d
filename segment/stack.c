/* Listing and ordering the slice files of a cryosection stack (directory, glob or list file),
 * with VHP file names (avfNNNN{a,b,c}) and gap detection. */
#include "vp_stack.h"

#include <ctype.h>
#include <limits.h>
#include <dirent.h>
#include <errno.h>
#include <glob.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

static int is_image_name(const char *name)
{
    static const char *ext[] = {".png", ".jpg", ".jpeg", ".tif", ".tiff", ".raw"};
    size_t n = strlen(name);
    for (size_t i = 0; i < sizeof ext / sizeof ext[0]; i++) {
        size_t m = strlen(ext[i]);
        if (n > m && strcasecmp(name + n - m, ext[i]) == 0) return 1;
    }
    return 0;
}

long vp_stack_name_index(const char *path, int *vhp)
{
    const char *base = strrchr(path, '/');
    base = base ? base + 1 : path;
    *vhp = 0;
    if (strncasecmp(base, "avf", 3) == 0 && isdigit((unsigned char)base[3])) {
        char *end;
        long num = strtol(base + 3, &end, 10);
        char letter = (char)tolower((unsigned char)*end);
        if (letter >= 'a' && letter <= 'c' && end[1] == '.' && num < LONG_MAX / 4) { /* 3 * num must not overflow */
            *vhp = 1;
            return 3 * num + (letter - 'a');
        }
    }
    const char *dot = strrchr(base, '.');
    const char *stop = dot ? dot : base + strlen(base);
    const char *p = stop;
    while (p > base && !isdigit((unsigned char)p[-1])) p--;
    if (p == base) return -1;
    const char *q = p;
    while (q > base && isdigit((unsigned char)q[-1])) q--;
    return strtol(q, NULL, 10);
}

static vp_status push(vp_stack *s, int *cap, const char *path)
{
    if (s->n == *cap) {
        int nc = *cap ? 2 * *cap : 64;
        vp_stack_file *f = realloc(s->files, (size_t)nc * sizeof *f);
        if (!f) return vp_error_set(VP_ERR_MEM, "stack: out of memory");
        s->files = f, *cap = nc;
    }
    char *p = strdup(path);
    if (!p) return vp_error_set(VP_ERR_MEM, "stack: out of memory");
    s->files[s->n].path = p;
    s->files[s->n].index = -1;
    s->n++;
    return VP_OK;
}

static int cmp_files(const void *a, const void *b)
{
    const vp_stack_file *x = a, *y = b;
    if (x->index != y->index) return x->index < y->index ? -1 : 1;
    return strcmp(x->path, y->path);
}

static vp_status list_dir(const char *dir, vp_stack *s, int *cap)
{
    DIR *d = opendir(dir);
    if (!d) return vp_error_set(VP_ERR_IO, "%s: cannot open folder: %s", dir, strerror(errno));
    struct dirent *e;
    vp_status st = VP_OK;
    char buf[4096];
    while (!st && (e = readdir(d)) != NULL) {
        if (e->d_name[0] == '.' || !is_image_name(e->d_name)) continue;
        snprintf(buf, sizeof buf, "%s/%s", dir, e->d_name);
        st = push(s, cap, buf);
    }
    closedir(d);
    return st;
}

static vp_status list_file(const char *spec, vp_stack *s, int *cap)
{
    FILE *fp = fopen(spec, "r");
    if (!fp) return vp_error_set(VP_ERR_IO, "%s: cannot open list file: %s", spec, strerror(errno));
    const char *slash = strrchr(spec, '/');
    int dirlen = slash ? (int)(slash - spec) : 0;
    char line[4096], buf[8192];
    vp_status st = VP_OK;
    while (!st && fgets(line, sizeof line, fp)) {
        char *h = strchr(line, '#');
        if (h) *h = '\0';
        char *p = line;
        while (isspace((unsigned char)*p)) p++;
        char *end = p + strlen(p);
        while (end > p && isspace((unsigned char)end[-1])) *--end = '\0';
        if (!*p) continue;
        if (p[0] == '/' || !dirlen) snprintf(buf, sizeof buf, "%s", p);
        else snprintf(buf, sizeof buf, "%.*s/%s", dirlen, spec, p);
        st = push(s, cap, buf);
    }
    fclose(fp);
    return st;
}

vp_status vp_stack_list(const char *spec, vp_stack *s)
{
    memset(s, 0, sizeof *s);
    int cap = 0;
    vp_status st = VP_OK;
    struct stat sb;
    if (strpbrk(spec, "*?[")) {
        glob_t g;
        int r = glob(spec, 0, NULL, &g);
        if (r != 0 && r != GLOB_NOMATCH) return vp_error_set(VP_ERR_IO, "%s: glob failed", spec);
        for (size_t i = 0; r == 0 && !st && i < g.gl_pathc; i++) st = push(s, &cap, g.gl_pathv[i]);
        if (r == 0) globfree(&g);
    } else if (stat(spec, &sb) != 0) {
        return vp_error_set(VP_ERR_IO, "%s: no such folder, pattern or list file", spec);
    } else if (S_ISDIR(sb.st_mode)) {
        st = list_dir(spec, s, &cap);
    } else if (is_image_name(spec)) {
        st = push(s, &cap, spec);
    } else {
        st = list_file(spec, s, &cap);
    }
    if (!st && s->n == 0) st = vp_error_set(VP_ERR_ARG, "%s: no images found", spec);
    if (st) {
        vp_stack_free(s);
        return st;
    }
    int numbered = 0, vhp_all = 1;
    for (int i = 0; i < s->n; i++) {
        int vhp;
        s->files[i].index = vp_stack_name_index(s->files[i].path, &vhp);
        numbered += s->files[i].index >= 0;
        vhp_all &= vhp;
    }
    if (numbered && numbered != s->n) {
        vp_stack_free(s);
        return vp_error_set(VP_ERR_ARG, "%s: some file names have a slice number and some do not", spec);
    }
    qsort(s->files, (size_t)s->n, sizeof *s->files, cmp_files);
    s->vhp_names = vhp_all;
    s->stride = 1;
    if (numbered) {
        long stride = 0;
        for (int i = 1; i < s->n; i++) {
            long d = s->files[i].index - s->files[i - 1].index;
            if (d == 0) {
                vp_error_set(VP_ERR_ARG, "%s: two files with slice number %ld: %s and %s", spec, s->files[i].index,
                             s->files[i - 1].path, s->files[i].path);
                vp_stack_free(s);
                return VP_ERR_ARG;
            }
            if (!stride || d < stride) stride = d;
        }
        s->stride = stride ? stride : 1;
    } else {
        for (int i = 0; i < s->n; i++) s->files[i].index = i;
    }
    return VP_OK;
}

void vp_stack_free(vp_stack *s)
{
    for (int i = 0; i < s->n; i++) free(s->files[i].path);
    free(s->files);
    memset(s, 0, sizeof *s);
}

int vp_stack_gaps(const vp_stack *s, long *after, long *missing, int max)
{
    int n = 0;
    for (int i = 1; i < s->n; i++) {
        long d = s->files[i].index - s->files[i - 1].index;
        if (d != s->stride) {
            if (n < max) after[n] = s->files[i - 1].index, missing[n] = d / s->stride - 1;
            n++;
        }
    }
    return n;
}
