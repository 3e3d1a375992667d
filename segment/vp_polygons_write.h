/* Writing polygon files (the format of segment/vp_polygons.h), so that traced contours
 * (`voxphantom annotate`) come back in the form `segment` reads. */
#ifndef VP_POLYGONS_WRITE_H
#define VP_POLYGONS_WRITE_H

#include "vp_api.h"

#include "vp_error.h"
#include "vp_polygons.h"
#include "vp_tissue.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Writes ps as {"units": "px", "image_size": [w, h], "polygons": [...]} atomically (nothing is
 * left at path on failure). Tissue ids become names from t (id 0: "outside"); an id missing from
 * t or a ring of fewer than 3 points is an error. Coordinates are written exactly (shortest
 * round-trip form), so reading the file back gives the same numbers. */
VP_API vp_status vp_polyset_write(const char *path, const vp_polyset *ps, const vp_tissue_table *t, int w, int h);

#ifdef __cplusplus
}
#endif
#endif
