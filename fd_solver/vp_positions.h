/* Named positions on a real head: the 10-10 system by proportional scalp arcs from the
 * landmarks, landmark files given by the user (JSON or CSV), landmarks found on the skin
 * (geometrically, or from published MNI coordinates for volumes in MNI space), nearest points
 * on the skin, and cap files of named positions fitted to the head. Lengths in RAS mm. See
 * docs/positions.md. */
#ifndef VP_POSITIONS_H
#define VP_POSITIONS_H

#include "vp_error.h"
#include "vp_labels.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- the 10-10 system (fd_solver/positions1010.c) ---- */

/* The 10-10 names this module knows, NULL-terminated, in the order of vp_1010_positions: the 77
 * positions of the unambiguously illustrated 10-10 system (Jurcak, Tsuzuki and Dan 2007) from Nz
 * to Iz, I1 and I2. The 10-20 names (vp_1020_names) are a subset; the old names T3 T4 T5 T6 and
 * O9 O10 (for I1 I2) are accepted as aliases by vp_1010_index but not listed. */
extern const char *const vp_1010_names[];
#define VP_1010_COUNT 77
/* Index of a (case-insensitive) 10-10 name or alias in vp_1010_names; -1 when it is none. */
int vp_1010_index(const char *name);
/* All 10-10 positions at once (xyz_mm[i] for vp_1010_names[i]), on the scalp of v (the 0.5 level of
 * the trilinear body indicator), from the landmarks nasion, inion, preauricular_left,
 * preauricular_right and vertex (when vertex is missing: the scalp point above the preauricular
 * midpoint, perpendicular to the fiducials). Fails when a landmark is missing. */
vp_status vp_1010_positions(const vp_labels *v, double (*xyz_mm)[3]);

/* ---- the skin (fd_solver/skin.c) ---- */

/* The outer surface of the body (label != 0) as the centres of its voxel faces to the outside
 * (label 0 or beyond the grid), for nearest-point queries. */
typedef struct {
    float (*face)[3]; /* face centres, RAS mm */
    size_t n;
    double lo[3], cell_mm; /* bucket grid over the faces */
    int nb[3];
    size_t *start;    /* bucket b holds face[order[start[b] .. start[b+1])] */
    size_t *order;
} vp_skin;

vp_status vp_skin_build(const vp_labels *v, vp_skin *s);
void vp_skin_free(vp_skin *s);
/* Distance (mm) from p to the nearest skin face centre, which goes to out (may be NULL). */
double vp_skin_nearest(const vp_skin *s, const double p[3], double out[3]);

/* ---- landmark files (fd_solver/landmarks_file.c) ---- */

/* Points farther than this from the skin are refused (a landmark in the wrong frame or units). */
#define VP_LANDMARK_MAX_OFF_SKIN_MM 20.0

/* The canonical name of a landmark name as users write it, or NULL when it is unknown:
 * nasion (NAS, Nz), inion (IN, Iz), preauricular_left (LPA), preauricular_right (RPA), vertex,
 * shoulder_left, shoulder_right, a 10-10 name (an electrode position measured on the head, e.g.
 * digitised, which then replaces the arcs' position), or a name starting with "custom" (ROAST's
 * convention for user-defined positions). Case-insensitive; the result is static text or name. */
const char *vp_landmark_canonical(const char *name);

/* Reads a landmark file: JSON ({"landmarks": [{"name": .., "xyz_mm": [x, y, z]}]}, a bare list of
 * such objects, or {"nasion": [x, y, z], ...}) or CSV (name,x,y,z rows, or SimNIBS cap rows
 * Type,x,y,z,name; '#' comments and a header row allowed), RAS mm. Unknown names, non-finite
 * coordinates, duplicates and malformed rows are errors naming the file (and line). *out is
 * malloc'd (free it), *n its count. */
vp_status vp_landmarks_read(const char *path, vp_landmark **out, int *n);
/* Fails naming `what` when a landmark lies more than VP_LANDMARK_MAX_OFF_SKIN_MM from the skin of v;
 * dist_mm (may be NULL) receives each landmark's distance. */
vp_status vp_landmarks_check_skin(const vp_skin *skin, const vp_landmark *l, int n, const char *what,
                                  double *dist_mm);

/* ---- landmarks found on the skin (fd_solver/landmarks_detect.c, landmarks_mni.c) ---- */

typedef enum {
    VP_DETECT_GEOMETRY = 0, /* from the skin profile and the head's own geometry (any RAS volume) */
    VP_DETECT_MNI = 1       /* published MNI coordinates projected onto the skin (MNI-space volumes) */
} vp_detect_method;

#define VP_DETECT_N 5 /* nasion, inion, preauricular_left, preauricular_right, vertex */
extern const char *const vp_detect_names[VP_DETECT_N];

typedef struct {
    vp_detect_method method;
    double xyz_mm[VP_DETECT_N][3]; /* on the skin, in vp_detect_names order */
    double plane[4];               /* geometry: midsagittal plane n . x = plane[3], n = plane[0..2] */
    double moved_mm[VP_DETECT_N];  /* mni: distance from the published point to the skin */
} vp_detect_result;

/* Finds the landmarks of a head label volume (RAS orientation, superior up); the method and its
 * measured accuracy are in docs/positions.md. Fails with a message naming what was not found. */
vp_status vp_landmarks_detect(const vp_labels *v, vp_detect_method m, vp_detect_result *r);

/* ---- caps: files of named positions (fd_solver/cap.c) ---- */

typedef struct {
    char (*name)[VP_NAME_MAX];
    double (*xyz)[3];
    int *fiducial;  /* 1 for SimNIBS "Fiducial" rows (Nz, Iz, LPA, RPA) */
    int n;
} vp_cap;

/* Reads a cap file: SimNIBS CSV (Type,x,y,z,name with Type Electrode, ReferenceElectrode or
 * Fiducial) or name,x,y,z rows, in the cap's own frame (mm). A relative path that does not exist
 * is looked up among the shipped caps (data/caps/...). */
vp_status vp_cap_read(const char *path, vp_cap *cap);
void vp_cap_free(vp_cap *cap);
/* Places the cap on v: an affine map from the cap's frame to v's, fitted by least squares to the
 * names both know (the cap's fiducials against v's landmarks, its 10-10 names against v's arcs),
 * else (a cap with the fiducials and names of its own, such as an EGI net) the map of the cap's
 * fiducial frame onto v's; each mapped position goes onto the scalp along the ray from the
 * landmarks' centre and is stored as a landmark of v under the cap's name (so that
 * vp_position_resolve finds it). When v has no landmarks the cap is taken in v's own frame and
 * each position goes to the nearest skin point, refused beyond VP_LANDMARK_MAX_OFF_SKIN_MM. A fit
 * with an rms residual over 15 mm is refused. Errors name `what`; rms_mm (may be NULL) receives
 * the fit residual (0 for the other maps). */
vp_status vp_cap_apply(vp_labels *v, const vp_cap *cap, const char *what, double *rms_mm);

#ifdef __cplusplus
}
#endif
#endif
