/* The surfaces `voxphantom surface` makes, as one call: the tissues asked for that have voxels,
 * each surface named after its tissue, all from one multi-material surface (vp_surfaces_make),
 * and the crossings between every two of them. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_log.h"
#include "vp_surface.h"

/* How many surfaces one set holds at the most. */
#define SET_MAX 1024

void vp_surface_set_init(vp_surface_set *s) { memset(s, 0, sizeof *s); }

void vp_surface_set_free(vp_surface_set *s)
{
    for (int i = 0; s->meshes && i < s->n; i++) vp_mesh_free(&s->meshes[i]);
    free(s->id), free(s->meshes), free(s->info), free(s->crossings);
    vp_surface_set_init(s);
}

/* The ids of only[0..n_only) (or, with only NULL, every id present) that have voxels, into s->id
 * (at most SET_MAX); an id asked for without voxels is warned about and skipped. */
static vp_status select_present(const uint16_t *ids, const vp_grid *g, const vp_tissue_table *tab,
                                const uint16_t *only, int n_only, vp_surface_set *s)
{
    uint8_t *present = calloc(65536, 1);
    s->id = malloc(sizeof(uint16_t) * SET_MAX);
    if (!present || !s->id) {
        free(present);
        return vp_error_set(VP_ERR_MEM, "surface: out of memory");
    }
    size_t nv = vp_grid_count(g);
    for (size_t i = 0; i < nv; i++) present[ids[i]] = 1;
    present[0] = 0;
    uint16_t *all = NULL;
    if (!only) {
        all = malloc(sizeof(uint16_t) * SET_MAX);
        if (!all) {
            free(present);
            return vp_error_set(VP_ERR_MEM, "surface: out of memory");
        }
        n_only = 0;
        for (unsigned id = 1; id < 65536 && n_only < SET_MAX; id++)
            if (present[id]) all[n_only++] = (uint16_t)id;
        only = all;
    }
    for (int i = 0; i < n_only && i < SET_MAX; i++) {
        if (!present[only[i]]) {
            const vp_tissue *t = vp_tissue_table_find_id(tab, only[i]);
            vp_log_warn("surface: %s has no voxels; skipped", t ? t->name : "?");
            continue;
        }
        s->id[s->n++] = only[i];
    }
    free(all);
    free(present);
    return VP_OK;
}

/* Crossing face pairs between every two surfaces into s->crossings (the diagonal 0: each surface's
 * self-intersections are in its report), each pair that crosses warned about; *sum: all of them. */
static vp_status count_crossings(vp_surface_set *s, int64_t *sum)
{
    const int n = s->n;
    const vp_mesh **mp = malloc(sizeof(vp_mesh *) * (size_t)n);
    if (!mp) return vp_error_set(VP_ERR_MEM, "surface: out of memory");
    for (int i = 0; i < n; i++) mp[i] = &s->meshes[i];
    vp_status st = vp_mesh_crossings(mp, n, s->crossings);
    free(mp);
    if (st) return st;
    int64_t *cross = s->crossings;
    *sum = 0;
    for (int i = 0; i < n; i++) cross[i * n + i] = 0;
    for (int p = 0; p < n * n; p++)
        if (cross[p]) {
            vp_log_warn("surface: %s and %s cross in %lld face pairs", s->meshes[p / n].name, s->meshes[p % n].name,
                        (long long)cross[p]);
            *sum += cross[p];
        }
    return VP_OK;
}

vp_status vp_surface_set_make(const uint16_t *ids, const vp_grid *g, const vp_tissue_table *tab, const uint16_t *only,
                              int n_only, const vp_surface_opts *o, vp_surface_set *s)
{
    vp_surface_set_init(s);
    vp_status st = select_present(ids, g, tab, only, n_only, s);
    if (!st && s->n == 0) st = vp_error_set(VP_ERR_ARG, "no tissue to mesh");
    const int n = s->n;
    if (!st) {
        s->meshes = calloc((size_t)n, sizeof(vp_mesh));
        s->info = calloc((size_t)n, sizeof(vp_surface_info));
        s->crossings = calloc((size_t)n * (size_t)n, sizeof(int64_t));
        if (!s->meshes || !s->info || !s->crossings) st = vp_error_set(VP_ERR_MEM, "surface: out of memory");
    }
    double t0 = vp_time_now();
    if (!st) st = vp_surfaces_make(ids, g, s->id, n, o, s->meshes, s->info);
    s->seconds = vp_time_now() - t0;
    for (int i = 0; !st && i < n; i++) {
        const vp_tissue *t = vp_tissue_table_find_id(tab, s->id[i]);
        if (t) snprintf(s->meshes[i].name, sizeof s->meshes[i].name, "%s", t->name);
        else snprintf(s->meshes[i].name, sizeof s->meshes[i].name, "id%u", s->id[i]);
    }
    int64_t crossings = 0;
    if (!st) st = count_crossings(s, &crossings);
    for (int i = 0; !st && i < n; i++) s->defects += vp_mesh_report_defects(&s->info[i].report);
    s->defects += crossings;
    if (st) vp_surface_set_free(s);
    return st;
}
