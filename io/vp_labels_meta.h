/* The metadata of a label volume as JSON text, shared by every format that can carry text: the
 * NIfTI header extension, OpenVDB string metadata. One scheme (docs/formats.md, "Metadata"):
 *   tissues:   [{"id":1,"name":"skin","rgb":[r,g,b],"conductivity":0.43,"gabriel":"SkinWet","priority":5}]
 *              (conductivity null = unknown)
 *   regions:   [{"id":1,"name":"frontal lobe","rgb":[r,g,b]}]
 *   landmarks: [{"name":"nasion","xyz_mm":[x,y,z]}]   (RAS mm)
 *   the whole document: {"voxphantom":1,"grid":{"dims":[..],"spacing_mm":[..],"origin_mm":[..]},
 *                        "tissues":..,"regions":..,"landmarks":..,"provenance":"..",...} */
#ifndef VP_LABELS_META_H
#define VP_LABELS_META_H

#include "vp_labels.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VP_META_VERSION 1

/* JSON text of a table (malloc'd; NULL when out of memory). full=0 writes id, name, rgb only. */
char *vp_table_to_json(const vp_tissue_table *t, int full);
/* Parses a table; `what` names the file in errors. Replaces *t. */
vp_status vp_table_from_json(const char *text, const char *what, vp_tissue_table *t);
/* Landmarks of v as JSON text (malloc'd). */
char *vp_landmarks_to_json(const vp_labels *v);
/* Adds the landmarks in text to v. */
vp_status vp_landmarks_from_json(const char *text, const char *what, vp_labels *v);

/* The rules of a sub-voxel geometry (core/vp_geometry.h) as JSON text (malloc'd):
 *   {"band_mm": 4, "fields": ["body", ...],
 *    "rules": [{"tissue": 1, "when": [{"field": "body", "op": ">", "level_mm": -2}]}, ...],
 *    "shells": [{"tissue": 1, "inside": [2, 3, ...]}, ...]}
 * (tissue 0 = outside; the first rule whose conditions all hold wins; "shells", when present, the
 * thin shells the labels close, outermost first: core/vp_geometry.h, vp_geom_shell). The fields' values travel
 * separately (OpenVDB float grids "ls:NAME"). */
char *vp_geometry_rules_to_json(const vp_geometry *g);
/* Parses that text: *band_mm, the field names (names[i], VP_NAME_MAX each, at most
 * VP_GEOM_MAX_FIELDS) and the rules, which are added to g once its fields exist: call with
 * g == NULL to get the names, then again with g after adding the fields in that order. The
 * shells' ids are checked against the tissue table by vp_geometry_finish, which the reader
 * calls next (tests/io/test_io_vdb_shells.py: every broken shells value). */
vp_status vp_geometry_rules_from_json(const char *text, const char *what, double *band_mm,
                                      char names[][VP_NAME_MAX], int *n_names, vp_geometry *g);

/* The whole document for v (grid, tables, landmarks, provenance), plus extra top-level
 * string members extra_keys[i] = extra_vals[i] (n_extra may be 0). malloc'd text. */
char *vp_meta_to_json(const vp_labels *v, int n_extra, const char *const *extra_keys,
                      const char *const *extra_vals);

typedef struct {
    int ours;           /* the text was a voxphantom document */
    int has_grid;
    vp_grid grid;       /* exact double geometry when has_grid */
    int has_tissues;    /* the document had a "tissues" member */
    char role[32];      /* "" or the "role" member ("labels", "regions") */
    char regions_file[256]; /* "" or the "regions_file" member */
} vp_meta_info;

/* Parses a document: tables, landmarks and provenance go into v (whose arrays may be empty
 * already); geometry and other members into info. Text that is not a voxphantom document is no
 * error: info->ours stays 0 and v is untouched. */
vp_status vp_meta_from_json(const char *text, const char *what, vp_labels *v, vp_meta_info *info);

#ifdef __cplusplus
}
#endif
#endif
