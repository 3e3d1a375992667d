/* Several outputs committed together (see vp_outset.h). */
#define _POSIX_C_SOURCE 200809L
#include "vp_outset.h"

#include <stdlib.h>
#include <string.h>
#include <unistd.h>

void vp_outset_init(vp_outset *o) { memset(o, 0, sizeof *o); }

static void outset_free(vp_outset *o)
{
    for (int i = 0; i < o->n; i++) free(o->files[i]);
    free(o->files);
    memset(o, 0, sizeof *o);
}

vp_status vp_outset_add(vp_outset *o, const char *target, int open_fp, vp_atomic **out)
{
    if (o->n == o->cap) {
        int cap = o->cap ? 2 * o->cap : 16;
        vp_atomic **f = realloc(o->files, sizeof *f * (size_t)cap);
        if (!f) return vp_error_set(VP_ERR_MEM, "%s: out of memory", target);
        o->files = f, o->cap = cap;
    }
    vp_atomic *a = malloc(sizeof *a);
    if (!a) return vp_error_set(VP_ERR_MEM, "%s: out of memory", target);
    vp_status s = open_fp ? vp_atomic_fopen(a, target) : vp_atomic_begin(a, target);
    if (s) {
        vp_atomic_abort(a);
        free(a);
        return s;
    }
    o->files[o->n++] = a;
    *out = a;
    return VP_OK;
}

vp_status vp_outset_commit(vp_outset *o)
{
    for (int i = 0; i < o->n; i++) {
        vp_status s = vp_atomic_commit(o->files[i]);
        if (s) {
            for (int k = 0; k < i; k++) unlink(o->files[k]->target);
            for (int k = i + 1; k < o->n; k++) vp_atomic_abort(o->files[k]);
            outset_free(o);
            return s;
        }
    }
    outset_free(o);
    return VP_OK;
}

void vp_outset_abort(vp_outset *o)
{
    for (int i = 0; i < o->n; i++) vp_atomic_abort(o->files[i]);
    outset_free(o);
}
