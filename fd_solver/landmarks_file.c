/* Landmark files from the user: the names the phantoms use (and the aliases of the common tools:
 * FieldTrip/SimNIBS NAS/Nz, LPA, RPA, Iz), measured 10-10 electrode positions, ROAST-style
 * "custom..." names, checked against the volume's skin. */
#include "vp_positions.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "points_file.h"

static const char *const k_canonical[][2] = {
    {"nasion", "nasion"},
    {"nas", "nasion"},
    {"nz", "nasion"},
    {"inion", "inion"},
    {"in", "inion"},
    {"ini", "inion"},
    {"iz", "inion"},
    {"preauricular_left", "preauricular_left"},
    {"left_preauricular", "preauricular_left"},
    {"lpa", "preauricular_left"},
    {"preauricular_right", "preauricular_right"},
    {"right_preauricular", "preauricular_right"},
    {"rpa", "preauricular_right"},
    {"vertex", "vertex"},
    {"shoulder_left", "shoulder_left"},
    {"shoulder_right", "shoulder_right"},
};

const char *vp_landmark_canonical(const char *name)
{
    for (size_t i = 0; i < sizeof k_canonical / sizeof k_canonical[0]; i++)
        if (strcasecmp(name, k_canonical[i][0]) == 0) return k_canonical[i][1];
    int idx = vp_1010_index(name);
    if (idx >= 0) return vp_1010_names[idx];
    if (strncasecmp(name, "custom", 6) == 0) return name;
    return NULL;
}

vp_status vp_landmarks_read(const char *path, vp_landmark **out, int *n)
{
    *out = NULL, *n = 0;
    vp_cap pts;
    int *line;
    vp_status st = vp_points_read(path, &pts, &line);
    if (st) return st;
    vp_landmark *l = calloc((size_t)pts.n, sizeof *l);
    if (!l) st = vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    for (int i = 0; i < pts.n && !st; i++) {
        char where[32] = "";
        if (line[i]) snprintf(where, sizeof where, ":%d", line[i]);
        const char *c = vp_landmark_canonical(pts.name[i]);
        if (!c) {
            st = vp_error_set(VP_ERR_FORMAT,
                              "%s%s: unknown landmark '%s' (known: nasion, inion, preauricular_left, "
                              "preauricular_right, vertex, shoulder_left, shoulder_right, NAS/Nz, Iz, LPA, RPA, "
                              "10-10 names, or names starting with 'custom')",
                              path, where, pts.name[i]);
            break;
        }
        for (int j = 0; j < i && !st; j++)
            if (strcmp(l[j].name, c) == 0)
                st = vp_error_set(VP_ERR_FORMAT, "%s%s: '%s' and '%s' both name the landmark %s", path, where,
                                  pts.name[j], pts.name[i], c);
        snprintf(l[i].name, VP_NAME_MAX, "%s", c);
        memcpy(l[i].xyz_mm, pts.xyz[i], sizeof l[i].xyz_mm);
    }
    /* the names as the file wrote them are gone; keep the file order */
    if (!st) *out = l, *n = pts.n;
    else free(l);
    vp_cap_free(&pts);
    free(line);
    return st;
}

vp_status vp_landmarks_check_skin(const vp_skin *skin, const vp_landmark *l, int n, const char *what,
                                  double *dist_mm)
{
    for (int i = 0; i < n; i++) {
        double d = vp_skin_nearest(skin, l[i].xyz_mm, NULL);
        if (dist_mm) dist_mm[i] = d;
        if (d > VP_LANDMARK_MAX_OFF_SKIN_MM)
            return vp_error_set(VP_ERR_ARG,
                                "%s: landmark '%s' (%.1f, %.1f, %.1f) is %.1f mm from the skin (more than %g mm: "
                                "another frame or unit?)",
                                what, l[i].name, l[i].xyz_mm[0], l[i].xyz_mm[1], l[i].xyz_mm[2], d,
                                VP_LANDMARK_MAX_OFF_SKIN_MM);
    }
    return VP_OK;
}
