/* The scalp of a label volume as the positions code and the landmark detector see it: the 0.5
 * level of the trilinear body indicator (label != 0), rays cast to it, and scalp arcs (the scalp
 * curve in the plane of three points, sampled by rays from the chord's midpoint, with its length
 * over the scalp). Internal to fd_solver (positions1010.c, landmarks_detect.c). */
#ifndef VP_SCALP_ARC_H
#define VP_SCALP_ARC_H

#include "vp_labels.h"

#define VP_ARC_SAMPLES 721

typedef struct {
    double p[VP_ARC_SAMPLES][3]; /* scalp points from A (theta 0) to B (theta pi) */
    double s[VP_ARC_SAMPLES];    /* cumulative arc length (mm) */
    double o[3], u[3], w[3];     /* centre and in-plane frame */
} vp_scalp_arc;

static inline double vp_dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* Normalises a; 0 when it is (nearly) the zero vector. */
int vp_normalise3(double *a);

/* Whether the trilinear interpolation of the body indicator (label != 0) at a RAS point is at
 * least 0.5. */
int vp_body_inside(const vp_labels *v, const double x_mm[3]);

/* Distance along the unit ray o + t d to the outermost scalp crossing (0.5 level) that is reached
 * before the ray has been in air for 30 mm; -1 when the ray never enters the body. */
double vp_ray_to_scalp(const vp_labels *v, const double o[3], const double d[3]);

/* The scalp arc from A to B in the plane through A, B and via, on via's side of the chord. `what`
 * names the arc in errors. */
vp_status vp_scalp_arc_build(const vp_labels *v, const double A[3], const double B[3], const double via[3],
                             const char *what, vp_scalp_arc *arc);
/* Point at arc length s (mm) from A, and at fraction frac of the whole length. */
void vp_scalp_arc_at_length(const vp_scalp_arc *arc, double s, double out[3]);
void vp_scalp_arc_at(const vp_scalp_arc *arc, double frac, double out[3]);
/* Arc length from A to the sample in the direction of point q. */
double vp_scalp_arc_length_of(const vp_scalp_arc *arc, const double q[3]);
static inline double vp_scalp_arc_length(const vp_scalp_arc *arc) { return arc->s[VP_ARC_SAMPLES - 1]; }

#endif
