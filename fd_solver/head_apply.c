/* vp_head_apply: the user's landmarks, positions and regions onto a label volume. */
#include "vp_head.h"

#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "vp_log.h"

static vp_status apply_landmarks(vp_labels *v, const char *spec)
{
    vp_status st = VP_OK;
    if (strcasecmp(spec, "auto") == 0 || strcasecmp(spec, "mni") == 0) {
        vp_detect_result r;
        vp_detect_method m = strcasecmp(spec, "mni") == 0 ? VP_DETECT_MNI : VP_DETECT_GEOMETRY;
        if ((st = vp_landmarks_detect(v, m, &r))) return st;
        for (int k = 0; k < VP_DETECT_N && !st; k++) {
            vp_log_debug("landmark %s found (%s) at %.1f, %.1f, %.1f mm", vp_detect_names[k],
                        m == VP_DETECT_MNI ? "mni" : "geometry", r.xyz_mm[k][0], r.xyz_mm[k][1], r.xyz_mm[k][2]);
            st = vp_labels_set_landmark(v, vp_detect_names[k], r.xyz_mm[k]);
        }
        return st;
    }
    vp_landmark *l;
    int n;
    if ((st = vp_landmarks_read(spec, &l, &n))) return st;
    vp_skin skin;
    if (!(st = vp_skin_build(v, &skin))) {
        st = vp_landmarks_check_skin(&skin, l, n, spec, NULL);
        vp_skin_free(&skin);
    }
    for (int i = 0; i < n && !st; i++) st = vp_labels_set_landmark(v, l[i].name, l[i].xyz_mm);
    free(l);
    return st;
}

vp_status vp_head_apply(vp_labels *v, const char *labels_path, const vp_head_opts *o)
{
    vp_status st = VP_OK;
    if (o->region_table && !o->regions)
        return vp_error_set(VP_ERR_ARG, "--region-table %s: give the region map too (--regions)", o->region_table);
    if (o->landmarks) st = apply_landmarks(v, o->landmarks);
    if (!st && o->positions) {
        vp_cap cap;
        if (!(st = vp_cap_read(o->positions, &cap))) {
            st = vp_cap_apply(v, &cap, o->positions, NULL);
            vp_cap_free(&cap);
        }
    }
    if (!st && o->regions) st = vp_regions_apply(v, labels_path, o->regions, o->region_table);
    return st;
}
