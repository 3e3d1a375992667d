/* The tissue table: one row per tissue id, with its display colour, its low-frequency
 * conductivity (S/m), the Gabriel (1996) tissue it maps to for dielectric properties, and a
 * priority that settles overlaps (higher wins). Id 0 is always "outside" (air around the body)
 * and is not stored as a row. The same struct also serves the region table (atlas regions such
 * as lobes), where sigma, gabriel and priority are unused. */
#ifndef VP_TISSUE_H
#define VP_TISSUE_H

#include "vp_api.h"

#include <stdint.h>

#include "vp_error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VP_NAME_MAX 64

typedef struct {
    uint16_t id;
    char name[VP_NAME_MAX];
    uint8_t rgb[3];
    double sigma;                 /* S/m at DC/low frequency; 0 = non-conducting (e.g. sinus air) */
    char gabriel[VP_NAME_MAX];    /* key into the Gabriel 1996 table, "" when none */
    int priority;
} vp_tissue;

typedef struct {
    vp_tissue *rows;
    int n;
    int cap;
} vp_tissue_table;

VP_API void vp_tissue_table_init(vp_tissue_table *t);
VP_API void vp_tissue_table_free(vp_tissue_table *t);
VP_API vp_status vp_tissue_table_copy(vp_tissue_table *dst, const vp_tissue_table *src);
/* Appends a row; fails on a duplicate id or name, or id 0. */
VP_API vp_status vp_tissue_table_add(vp_tissue_table *t, const vp_tissue *row);
/* Row of an id or a (case-insensitive) name; NULL when absent. */
VP_API const vp_tissue *vp_tissue_table_find_id(const vp_tissue_table *t, uint16_t id);
VP_API const vp_tissue *vp_tissue_table_find_name(const vp_tissue_table *t, const char *name);
VP_API vp_tissue *vp_tissue_table_find_id_mut(vp_tissue_table *t, uint16_t id);
/* Largest id in the table (0 for an empty table). */
VP_API uint16_t vp_tissue_table_max_id(const vp_tissue_table *t);

#ifdef __cplusplus
}
#endif
#endif
