/* Landmarks of a volume in MNI space from published MNI coordinates: the fiducials Nz, Iz, LPA and
 * RPA and the vertex Cz of the shipped cap data/caps/EEG10-10.csv (FieldTrip's standard_1020.elc,
 * Oostenveld and Praamstra 2001), each projected onto the nearest point of the volume's skin. */
#include <math.h>
#include <string.h>
#include <strings.h>

#include "points_file.h"

vp_status vp_landmarks_detect_mni(const vp_labels *v, vp_detect_result *r)
{
    static const char *const cap_names[VP_DETECT_N] = {"Nz", "Iz", "LPA", "RPA", "Cz"};
    vp_cap cap;
    vp_status st = vp_cap_read("caps/EEG10-10.csv", &cap);
    if (st) return st;
    const double *src[VP_DETECT_N] = {NULL};
    for (int k = 0; k < VP_DETECT_N; k++)
        for (int i = 0; i < cap.n; i++)
            /* the fiducial row of a name that is also an electrode (Nz, Iz) */
            if (strcasecmp(cap.name[i], cap_names[k]) == 0 && (!src[k] || cap.fiducial[i])) src[k] = cap.xyz[i];
    vp_skin skin;
    for (int k = 0; k < VP_DETECT_N && !st; k++)
        if (!src[k]) st = vp_error_set(VP_ERR_FORMAT, "caps/EEG10-10.csv: no position '%s'", cap_names[k]);
    if (!st) st = vp_skin_build(v, &skin);
    if (st) {
        vp_cap_free(&cap);
        return st;
    }
    for (int k = 0; k < VP_DETECT_N && !st; k++) {
        r->moved_mm[k] = vp_skin_nearest(&skin, src[k], r->xyz_mm[k]);
        if (r->moved_mm[k] > VP_LANDMARK_MAX_OFF_SKIN_MM)
            st = vp_error_set(VP_ERR_ARG,
                              "the published MNI %s (%.1f, %.1f, %.1f) lies %.1f mm from this volume's skin: the volume "
                              "is not in MNI space (use --method geometry)",
                              cap_names[k], src[k][0], src[k][1], src[k][2], r->moved_mm[k]);
    }
    vp_skin_free(&skin);
    vp_cap_free(&cap);
    return st;
}
