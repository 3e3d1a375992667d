/* Several outputs committed together (see vp_outset.h). */
#define _POSIX_C_SOURCE 200809L
#include "vp_outset.h"

#include <string.h>
#include <unistd.h>

void vp_outset_init(vp_outset *o) { memset(o, 0, sizeof *o); }

vp_status vp_outset_add(vp_outset *o, const char *target, int open_fp, vp_atomic **out)
{
    if (o->n == VP_OUTSET_MAX) return vp_error_set(VP_ERR_INTERNAL, "%s: too many output files", target);
    vp_atomic *a = &o->files[o->n];
    vp_status s = open_fp ? vp_atomic_fopen(a, target) : vp_atomic_begin(a, target);
    if (s) {
        vp_atomic_abort(a);
        return s;
    }
    o->n++;
    *out = a;
    return VP_OK;
}

vp_status vp_outset_commit(vp_outset *o)
{
    for (int i = 0; i < o->n; i++) {
        vp_status s = vp_atomic_commit(&o->files[i]);
        if (s) {
            for (int k = 0; k < i; k++) unlink(o->files[k].target);
            for (int k = i + 1; k < o->n; k++) vp_atomic_abort(&o->files[k]);
            o->n = 0;
            return s;
        }
    }
    o->n = 0;
    return VP_OK;
}

void vp_outset_abort(vp_outset *o)
{
    for (int i = 0; i < o->n; i++) vp_atomic_abort(&o->files[i]);
    o->n = 0;
}
