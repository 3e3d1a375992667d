/* The plan of a segmentation: which output slice comes from which stack file (slice step, gaps,
 * keyframes), and the output grid: spacing, and the origin of the VHP-F system, an explicit one
 * or a reference volume's. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "seg_internal.h"
#include "vp_labels_io.h"

vp_status vp_seg_plan_make(const vp_seg_config *c, const vp_stack *s, vp_seg_plan *p, int *gaps_filled)
{
    memset(p, 0, sizeof *p);
    long after[4], missing[4];
    int ng = vp_stack_gaps(s, after, missing, 4);
    if (ng && !c->fill_gaps) {
        const char *where = s->files[0].path;
        for (int i = 0; i < s->n; i++)
            if (s->files[i].index == after[0]) where = s->files[i].path;
        return vp_error_set(VP_ERR_FORMAT,
                            "%s: %d gap(s) in the slice numbers (first: %ld slice(s) missing after %s); "
                            "--fill-gaps interpolates them",
                            c->images, ng, missing[0], where);
    }
    long step = s->stride * c->step, first = s->files[0].index, last = s->files[s->n - 1].index;
    p->n = (int)((last - first) / step) + 1;
    p->file = malloc((size_t)p->n * sizeof *p->file);
    p->seg = malloc((size_t)p->n);
    if (!p->file || !p->seg) return vp_error_set(VP_ERR_MEM, "segment: out of memory");
    int f = 0;
    *gaps_filled = 0;
    for (int m = 0; m < p->n; m++) {
        long want = first + m * step;
        while (f < s->n && s->files[f].index < want) f++;
        p->file[m] = (f < s->n && s->files[f].index == want) ? f : -1;
        *gaps_filled += p->file[m] < 0;
    }
    /* The last selected file closes the stack (it may fall off the step grid). */
    int K = c->keyframes > 0 ? c->keyframes : 1;
    for (int m = 0; m < p->n; m++) p->seg[m] = p->file[m] >= 0 && (m % K == 0 || m == p->n - 1);
    if (p->file[p->n - 1] < 0) return vp_error_set(VP_ERR_INTERNAL, "segment: plan ends on a missing slice");
    p->reverse = s->vhp_names;
    return VP_OK;
}

void vp_seg_plan_free(vp_seg_plan *p)
{
    free(p->file), free(p->seg);
    p->file = NULL, p->seg = NULL, p->n = 0;
}

vp_status vp_seg_plan_grid(const vp_seg_config *c, const vp_stack *s, const vp_seg_plan *p, const vp_seg_geom *g, vp_grid *grid)
{
    grid->nx = g->w, grid->ny = g->h, grid->nz = p->n;
    double step = (double)s->stride * c->step;
    grid->spacing_mm[0] = c->spacing_mm[0] * g->ds;
    grid->spacing_mm[1] = c->spacing_mm[1] * g->ds;
    grid->spacing_mm[2] = c->spacing_mm[2] * step;
    if (c->like[0]) {
        vp_labels ref;
        vp_status st = vp_labels_read(c->like, NULL, &ref);
        if (st) return st;
        vp_grid r = ref.grid;
        vp_labels_free(&ref);
        if (r.nx != grid->nx || r.ny != grid->ny || r.nz != grid->nz)
            return vp_error_set(VP_ERR_ARG, "%s: grid %d x %d x %d, but the stack gives %d x %d x %d", c->like, r.nx, r.ny,
                                r.nz, grid->nx, grid->ny, grid->nz);
        *grid = r;
        return VP_OK;
    }
    if (c->has_origin) {
        memcpy(grid->origin_mm, c->origin_mm, sizeof grid->origin_mm);
        return VP_OK;
    }
    /* VHP-F: x/y origin at the centre of the original frame, z at the reference slice. */
    grid->origin_mm[0] = (g->cx + (g->ds - 1) / 2.0 - (g->W - 1) / 2.0) * c->spacing_mm[0];
    grid->origin_mm[1] = (g->cy + (g->ds - 1) / 2.0 - (g->H - 1) / 2.0) * c->spacing_mm[1];
    long first = s->files[0].index, lastm = first + (long)(p->n - 1) * (long)step;
    if (s->vhp_names) {
        char name[80];
        snprintf(name, sizeof name, "%s.png", c->ref_slice);
        int vhp;
        long ref = vp_stack_name_index(name, &vhp);
        if (!vhp) return vp_error_set(VP_ERR_ARG, "reference slice '%s' is not a VHP name (avfNNNNa)", c->ref_slice);
        /* VHP numbers grow towards the feet; k = 0 is the most inferior slice. */
        grid->origin_mm[2] = (double)(ref - lastm) * c->spacing_mm[2];
    } else {
        grid->origin_mm[2] = 0;
    }
    return VP_OK;
}
