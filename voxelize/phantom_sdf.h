/* Signed-distance-like primitives of the procedural phantoms (negative inside, mm): octant
 * ellipsoids, capsules with tapering radius, rounded boxes, and the polynomial smooth union.
 * Ellipsoid distance: first-order estimate k0 (k0 - 1) / k1 (I. Quilez, "ellipsoid SDF"), close
 * to the true distance near the surface, which is all the layered tissues need.
 * Smooth minimum: polynomial smin of Quilez ("smooth minimum", 2013). */
#ifndef VP_PHANTOM_SDF_H
#define VP_PHANTOM_SDF_H

#include <math.h>

/* Ellipsoid with its own semi-axis on each side of the centre (rp for +x,+y,+z, rn for -x,-y,-z):
 * C1-continuous, and gives eggs (narrower front than back) and flattened bases cheaply. */
typedef struct {
    double c[3], rp[3], rn[3];
} ph_oell;

/* Segment a-b swept by a sphere whose radius goes linearly from ra to rb. */
typedef struct {
    double a[3], b[3], ra, rb;
} ph_caps;

/* Box of half sizes h with edges rounded by radius r (r <= min h). */
typedef struct {
    double c[3], h[3], r;
} ph_rbox;

static inline double ph_sq(double v) { return v * v; }

static inline double ph_smoothstep(double x, double e0, double e1)
{
    double u = (x - e0) / (e1 - e0);
    u = u < 0 ? 0 : (u > 1 ? 1 : u);
    return u * u * (3 - 2 * u);
}

/* d smoothstep / dx */
static inline double ph_smoothstep_d(double x, double e0, double e1)
{
    double u = (x - e0) / (e1 - e0);
    if (u <= 0 || u >= 1) return 0;
    return 6 * u * (1 - u) / (e1 - e0);
}

static inline double ph_smin(double a, double b, double k)
{
    double h = k - fabs(a - b);
    if (h <= 0) return a < b ? a : b;
    h /= k;
    return (a < b ? a : b) - h * h * k * 0.25;
}

static inline double ph_max(double a, double b) { return a > b ? a : b; }
static inline double ph_min(double a, double b) { return a < b ? a : b; }

static inline double ph_oell_sd(const ph_oell *e, const double p[3])
{
    double k0 = 0, k1 = 0, rmin = 1e30;
    for (int i = 0; i < 3; i++) {
        double q = p[i] - e->c[i];
        double r = q >= 0 ? e->rp[i] : e->rn[i];
        double u = q / r;
        k0 += u * u;
        k1 += ph_sq(u / r);
        if (r < rmin) rmin = r;
    }
    if (k1 < 1e-24) return -rmin;
    k0 = sqrt(k0);
    return k0 * (k0 - 1) / sqrt(k1);
}

static inline double ph_caps_sd(const ph_caps *s, const double p[3])
{
    double ba[3], pa[3], bb = 0, pb = 0;
    for (int i = 0; i < 3; i++) {
        ba[i] = s->b[i] - s->a[i];
        pa[i] = p[i] - s->a[i];
        bb += ba[i] * ba[i];
        pb += pa[i] * ba[i];
    }
    double t = bb > 0 ? pb / bb : 0;
    t = t < 0 ? 0 : (t > 1 ? 1 : t);
    double d2 = 0;
    for (int i = 0; i < 3; i++) d2 += ph_sq(pa[i] - t * ba[i]);
    return sqrt(d2) - (s->ra + t * (s->rb - s->ra));
}

static inline double ph_rbox_sd(const ph_rbox *b, const double p[3])
{
    double out2 = 0, inmax = -1e30;
    for (int i = 0; i < 3; i++) {
        double q = fabs(p[i] - b->c[i]) - (b->h[i] - b->r);
        if (q > 0) out2 += q * q;
        if (q > inmax) inmax = q;
    }
    return sqrt(out2) + (inmax < 0 ? inmax : 0) - b->r;
}

/* Axis-aligned bounds of each primitive, for culling. */
static inline void ph_box_grow(double lo[3], double hi[3], const double a[3], double r)
{
    for (int i = 0; i < 3; i++) {
        if (a[i] - r < lo[i]) lo[i] = a[i] - r;
        if (a[i] + r > hi[i]) hi[i] = a[i] + r;
    }
}

static inline void ph_oell_box(const ph_oell *e, double lo[3], double hi[3])
{
    for (int i = 0; i < 3; i++) {
        lo[i] = ph_min(lo[i], e->c[i] - e->rn[i]);
        hi[i] = ph_max(hi[i], e->c[i] + e->rp[i]);
    }
}

static inline void ph_caps_box(const ph_caps *s, double lo[3], double hi[3])
{
    ph_box_grow(lo, hi, s->a, s->ra);
    ph_box_grow(lo, hi, s->b, s->rb);
}

static inline void ph_rbox_box(const ph_rbox *b, double lo[3], double hi[3])
{
    for (int i = 0; i < 3; i++) {
        lo[i] = ph_min(lo[i], b->c[i] - b->h[i]);
        hi[i] = ph_max(hi[i], b->c[i] + b->h[i]);
    }
}

#endif
