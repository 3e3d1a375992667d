/* Allocation, copying and checks of the label volume. */
#include "vp_labels.h"

#include <stdlib.h>
#include <string.h>

void vp_labels_init(vp_labels *v)
{
    memset(v, 0, sizeof *v);
    vp_tissue_table_init(&v->tissues);
    vp_tissue_table_init(&v->regions_table);
}

/* VP_LABELS_MAX_VOXELS, or the lower limit VP_MAX_VOXELS set in the environment. */
static size_t max_voxels(void)
{
    const char *e = getenv("VP_MAX_VOXELS");
    char *end;
    double x = e ? strtod(e, &end) : 0;
    if (e && end != e && *end == '\0' && x >= 1 && x < (double)VP_LABELS_MAX_VOXELS) return (size_t)x;
    return VP_LABELS_MAX_VOXELS;
}

/* The arrays of vp_labels_alloc, zeroed (calloc) or not (malloc: the caller writes every voxel). */
static vp_status labels_alloc(vp_labels *v, const vp_grid *g, int with_regions, int zero)
{
    if (!vp_grid_valid(g))
        return vp_error_set(VP_ERR_ARG, "label volume: invalid grid %d x %d x %d", g->nx, g->ny, g->nz);
    /* in double: three large dims overflow size_t (2^22 cubed wraps to a small count) */
    double total = (double)g->nx * (double)g->ny * (double)g->nz;
    size_t limit = max_voxels();
    if (total > (double)limit)
        return vp_error_set(VP_ERR_MEM, "label volume: %d x %d x %d = %.4g voxels is too large for memory (limit %zu)",
                            g->nx, g->ny, g->nz, total, limit);
    size_t n = vp_grid_count(g);
    v->grid = *g;
    v->labels = zero ? calloc(n, sizeof(uint16_t)) : malloc(n * sizeof(uint16_t));
    if (!v->labels) return vp_error_set(VP_ERR_MEM, "label volume: cannot allocate %zu voxels", n);
    if (with_regions) {
        v->regions = zero ? calloc(n, sizeof(uint16_t)) : malloc(n * sizeof(uint16_t));
        if (!v->regions) {
            free(v->labels), v->labels = NULL;
            return vp_error_set(VP_ERR_MEM, "label volume: cannot allocate %zu region voxels", n);
        }
    }
    return VP_OK;
}

vp_status vp_labels_alloc(vp_labels *v, const vp_grid *g, int with_regions)
{
    return labels_alloc(v, g, with_regions, 1);
}

vp_status vp_labels_alloc_unset(vp_labels *v, const vp_grid *g, int with_regions)
{
    return labels_alloc(v, g, with_regions, 0);
}

void vp_labels_free(vp_labels *v)
{
    free(v->labels);
    free(v->regions);
    free(v->landmarks);
    free(v->provenance);
    vp_tissue_table_free(&v->tissues);
    vp_tissue_table_free(&v->regions_table);
    vp_labels_set_geometry(v, NULL);
    vp_labels_init(v);
}

void vp_labels_free_voxels(vp_labels *v)
{
    free(v->labels), v->labels = NULL;
    free(v->regions), v->regions = NULL;
}

void vp_labels_set_geometry(vp_labels *v, vp_geometry *g)
{
    if (v->geometry && v->geometry != g) {
        vp_geometry_free(v->geometry);
        free(v->geometry);
    }
    v->geometry = g;
}

vp_status vp_labels_copy(vp_labels *dst, const vp_labels *src)
{
    vp_labels_init(dst);
    vp_status s = vp_labels_alloc(dst, &src->grid, src->regions != NULL);
    if (s) return s;
    size_t n = vp_grid_count(&src->grid);
    memcpy(dst->labels, src->labels, n * sizeof(uint16_t));
    if (src->regions) memcpy(dst->regions, src->regions, n * sizeof(uint16_t));
    if ((s = vp_tissue_table_copy(&dst->tissues, &src->tissues)) ||
        (s = vp_tissue_table_copy(&dst->regions_table, &src->regions_table)) ||
        (s = vp_labels_set_provenance(dst, src->provenance))) {
        vp_labels_free(dst);
        return s;
    }
    for (int i = 0; i < src->n_landmarks; i++)
        if ((s = vp_labels_set_landmark(dst, src->landmarks[i].name, src->landmarks[i].xyz_mm))) {
            vp_labels_free(dst);
            return s;
        }
    if (src->geometry) {
        vp_geometry *g = malloc(sizeof *g);
        s = g ? vp_geometry_copy(g, src->geometry) : vp_error_set(VP_ERR_MEM, "label volume: out of memory for the geometry");
        if (s) {
            free(g);
            vp_labels_free(dst);
            return s;
        }
        vp_labels_set_geometry(dst, g);
    }
    return VP_OK;
}

vp_status vp_labels_set_landmark(vp_labels *v, const char *name, const double xyz_mm[3])
{
    for (int i = 0; i < v->n_landmarks; i++)
        if (strcmp(v->landmarks[i].name, name) == 0) {
            memcpy(v->landmarks[i].xyz_mm, xyz_mm, sizeof(double) * 3);
            return VP_OK;
        }
    vp_landmark *l = realloc(v->landmarks, sizeof(vp_landmark) * (size_t)(v->n_landmarks + 1));
    if (!l) return vp_error_set(VP_ERR_MEM, "landmarks: out of memory");
    v->landmarks = l;
    vp_landmark *m = &l[v->n_landmarks++];
    memset(m, 0, sizeof *m);
    strncpy(m->name, name, VP_NAME_MAX - 1);
    memcpy(m->xyz_mm, xyz_mm, sizeof(double) * 3);
    return VP_OK;
}

const vp_landmark *vp_labels_find_landmark(const vp_labels *v, const char *name)
{
    for (int i = 0; i < v->n_landmarks; i++)
        if (strcmp(v->landmarks[i].name, name) == 0) return &v->landmarks[i];
    return NULL;
}

vp_status vp_labels_set_provenance(vp_labels *v, const char *text)
{
    free(v->provenance);
    v->provenance = NULL;
    if (!text) return VP_OK;
    v->provenance = strdup(text);
    return v->provenance ? VP_OK : vp_error_set(VP_ERR_MEM, "provenance: out of memory");
}

void vp_labels_histogram(const uint16_t *ids, size_t n, uint64_t *counts)
{
    memset(counts, 0, sizeof(uint64_t) * 65536);
    for (size_t i = 0; i < n; i++) counts[ids[i]]++;
}

vp_status vp_labels_check_ids(const vp_labels *v, const char *what)
{
    uint64_t *counts = malloc(sizeof(uint64_t) * 65536);
    if (!counts) return vp_error_set(VP_ERR_MEM, "%s: out of memory", what);
    vp_labels_histogram(v->labels, vp_grid_count(&v->grid), counts);
    vp_status s = VP_OK;
    for (unsigned id = 1; id < 65536; id++)
        if (counts[id] && !vp_tissue_table_find_id(&v->tissues, (uint16_t)id)) {
            s = vp_error_set(VP_ERR_FORMAT, "%s: label %u (%llu voxels) is not in the tissue table", what, id,
                             (unsigned long long)counts[id]);
            break;
        }
    free(counts);
    return s;
}
