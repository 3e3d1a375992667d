/* Vectors of three doubles (positions in mm, edge vectors, normals): the operations the geometric
 * code shares, static inline for the mesh tests' inner loops. r must not alias an input of
 * vp_v3_cross or vp_v3_normal. */
#ifndef VP_VEC3_H
#define VP_VEC3_H

static inline void vp_v3_sub(const double *a, const double *b, double *r)
{
    r[0] = a[0] - b[0], r[1] = a[1] - b[1], r[2] = a[2] - b[2];
}

static inline void vp_v3_cross(const double *a, const double *b, double *r)
{
    r[0] = a[1] * b[2] - a[2] * b[1], r[1] = a[2] * b[0] - a[0] * b[2], r[2] = a[0] * b[1] - a[1] * b[0];
}

static inline double vp_v3_dot(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* (b - a) x (c - a): the normal of triangle (a, b, c), counter-clockwise seen from where it
 * points, of length twice the triangle's area. */
static inline void vp_v3_normal(const double *a, const double *b, const double *c, double *n)
{
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    n[0] = u[1] * v[2] - u[2] * v[1], n[1] = u[2] * v[0] - u[0] * v[2], n[2] = u[0] * v[1] - u[1] * v[0];
}

#endif
