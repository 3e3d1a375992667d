/* Shared steps of the segmentation acceptance tests: the head phantom, running the voxphantom
 * command, choosing annotated slices and reading scores. */
#ifndef SEG_TEST_UTIL_H
#define SEG_TEST_UTIL_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_labels_io.h"
#include "vp_phantom.h"
#include "vp_segment.h"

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

/* The 3 slices of truth an annotator would choose: those that together show the most tissues
 * of at least 1 mL with at least 100 pixels, then the most of each up to 400 pixels (exhaustive
 * over all triples; ties: the first). */
static inline void seg_pick_slices(const vp_labels *t, int *out)
{
    enum { NT = 64, CAP = 400 };
    const vp_grid *g = &t->grid;
    size_t ns = (size_t)g->nx * g->ny;
    int *cnt = calloc((size_t)g->nz * NT, sizeof *cnt);
    for (int k = 0; k < g->nz; k++)
        for (size_t i = 0; i < ns; i++) {
            uint16_t v = t->labels[ns * k + i];
            if (v && v < NT) cnt[k * NT + v]++;
        }
    double ml = vp_grid_voxel_mm3(g) / 1000.0;
    int big[NT], nbig = 0; /* the tissues of at least 1 mL */
    for (int v = 1; v < NT; v++) {
        long tot = 0;
        for (int k = 0; k < g->nz; k++) tot += cnt[k * NT + v];
        if (tot * ml >= 1.0) big[nbig++] = v;
    }
    long best = -1;
    out[0] = 0, out[1] = 1, out[2] = 2;
    for (int a = 0; a < g->nz; a++)
        for (int b = a + 1; b < g->nz; b++)
            for (int c = b + 1; c < g->nz; c++) {
                long score = 0;
                for (int i = 0; i < nbig; i++) {
                    int v = big[i], n = cnt[a * NT + v] + cnt[b * NT + v] + cnt[c * NT + v];
                    score += (n >= 100 ? 1000000L : 0) + (n < CAP ? n : CAP);
                }
                if (score > best) best = score, out[0] = a, out[1] = b, out[2] = c;
            }
    free(cnt);
}

/* The slices an annotator would choose when 3 cannot show every tissue of at least 1 mL (the
 * whole head-neck-shoulders phantom): the 3 of seg_pick_slices, then, one at a time, the slice
 * that brings the most of those tissues still under 100 annotated pixels up to 100 (ties: the
 * most pixels of them), until none is left or `max` slices are chosen. Returns the count. */
static inline int seg_pick_slices_cover(const vp_labels *t, int *out, int max)
{
    enum { NT = 64 };
    const vp_grid *g = &t->grid;
    size_t ns = (size_t)g->nx * g->ny;
    seg_pick_slices(t, out);
    long *cnt = calloc((size_t)g->nz * NT, sizeof *cnt), have[NT] = {0}, tot[NT] = {0};
    for (int k = 0; k < g->nz; k++)
        for (size_t i = 0; i < ns; i++) {
            uint16_t v = t->labels[ns * k + i];
            if (v && v < NT) cnt[k * NT + v]++, tot[v]++;
        }
    double ml = vp_grid_voxel_mm3(g) / 1000.0;
    int n = 3;
    for (int i = 0; i < 3; i++)
        for (int v = 0; v < NT; v++) have[v] += cnt[out[i] * NT + v];
    while (n < max) {
        long best = 0;
        int pick = -1;
        for (int k = 0; k < g->nz; k++) {
            long score = 0;
            for (int v = 1; v < NT; v++)
                if (tot[v] * ml >= 1.0 && have[v] < 100)
                    score += (have[v] + cnt[k * NT + v] >= 100 ? 1000000L : 0) + cnt[k * NT + v];
            if (score > best) best = score, pick = k;
        }
        if (pick < 0) break;
        out[n++] = pick;
        for (int v = 0; v < NT; v++) have[v] += cnt[pick * NT + v];
    }
    free(cnt);
    return n;
}

static inline const vp_seg_score *seg_find(const vp_seg_score *s, int n, const char *name)
{
    for (int i = 0; i < n; i++)
        if (strcmp(s[i].name, name) == 0) return &s[i];
    return NULL;
}

#endif
