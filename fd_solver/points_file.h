/* Files of named points (landmark files, caps), read into a vp_cap: JSON or CSV, RAS mm; and the
 * MNI landmark method that reads the shipped cap. Internal to fd_solver; the accepted forms are
 * listed at vp_landmarks_read. */
#ifndef VP_POINTS_FILE_H
#define VP_POINTS_FILE_H

#include "vp_positions.h"

/* Reads path into cap (initialised here; names as written, unchecked but non-empty and unique
 * ignoring case among the fiducials and among the other points). line[i] is the source line of
 * point i (0 for JSON). */
vp_status vp_points_read(const char *path, vp_cap *cap, int **line);

/* The MNI method of vp_landmarks_detect (landmarks_mni.c). */
vp_status vp_landmarks_detect_mni(const vp_labels *v, vp_detect_result *r);

#endif
