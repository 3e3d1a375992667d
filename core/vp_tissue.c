/* The tissue (and region) table: a small growable array of rows looked up by id or name. */
#include "vp_tissue.h"

#include <stdlib.h>
#include <string.h>
#include <strings.h>

void vp_tissue_table_init(vp_tissue_table *t) { t->rows = NULL, t->n = 0, t->cap = 0; }

void vp_tissue_table_free(vp_tissue_table *t)
{
    free(t->rows);
    vp_tissue_table_init(t);
}

vp_status vp_tissue_table_copy(vp_tissue_table *dst, const vp_tissue_table *src)
{
    vp_tissue_table_init(dst);
    if (src->n == 0) return VP_OK;
    dst->rows = malloc(sizeof(vp_tissue) * (size_t)src->n);
    if (!dst->rows) return vp_error_set(VP_ERR_MEM, "tissue table: out of memory");
    memcpy(dst->rows, src->rows, sizeof(vp_tissue) * (size_t)src->n);
    dst->n = dst->cap = src->n;
    return VP_OK;
}

vp_status vp_tissue_table_add(vp_tissue_table *t, const vp_tissue *row)
{
    if (row->id == 0) return vp_error_set(VP_ERR_ARG, "tissue '%s': id 0 is reserved for outside", row->name);
    if (vp_tissue_table_find_id(t, row->id))
        return vp_error_set(VP_ERR_ARG, "tissue table: duplicate id %u", (unsigned)row->id);
    if (row->name[0] && vp_tissue_table_find_name(t, row->name))
        return vp_error_set(VP_ERR_ARG, "tissue table: duplicate name '%s'", row->name);
    if (t->n == t->cap) {
        int cap = t->cap ? 2 * t->cap : 16;
        vp_tissue *r = realloc(t->rows, sizeof(vp_tissue) * (size_t)cap);
        if (!r) return vp_error_set(VP_ERR_MEM, "tissue table: out of memory");
        t->rows = r, t->cap = cap;
    }
    t->rows[t->n++] = *row;
    return VP_OK;
}

const vp_tissue *vp_tissue_table_find_id(const vp_tissue_table *t, uint16_t id)
{
    for (int i = 0; i < t->n; i++)
        if (t->rows[i].id == id) return &t->rows[i];
    return NULL;
}

vp_tissue *vp_tissue_table_find_id_mut(vp_tissue_table *t, uint16_t id)
{
    return (vp_tissue *)vp_tissue_table_find_id(t, id);
}

const vp_tissue *vp_tissue_table_find_name(const vp_tissue_table *t, const char *name)
{
    for (int i = 0; i < t->n; i++)
        if (strcasecmp(t->rows[i].name, name) == 0) return &t->rows[i];
    return NULL;
}

uint16_t vp_tissue_table_max_id(const vp_tissue_table *t)
{
    uint16_t m = 0;
    for (int i = 0; i < t->n; i++)
        if (t->rows[i].id > m) m = t->rows[i].id;
    return m;
}
