/* Analytic reference for current injection on N concentric spheres (Rush & Driscoll 1968;
 * multi-shell form as in Ferree, Eriksen & Tucker 2000): Legendre series with, per degree n, one
 * small linear system for the shell coefficients a_i (r/r_i)^n + b_i (r_(i-1)/r)^(n+1), from
 * continuity of phi and sigma dphi/dr at the interfaces and the injected normal current at the
 * outer surface. Electrodes are points or uniform-current spherical caps anywhere on the outer
 * sphere (no common axis needed); a cap's series is the point-source series integrated over the
 * cap exactly, term by term: int_cap P_n = 2 pi (P_(n-1)(x) - P_(n+1)(x)) / (2n+1), x = cos alpha.
 * Also the comparison metrics of SimNIBS: RDM and MAG.
 *
 * Units SI (m, S/m, A, V, V/m); the sphere is centred at the origin.
 *
 *   vp_sphere s;
 *   double r[3] = {0.085, 0.090, 0.095}, sg[3] = {1, 0.01, 1};
 *   vp_sphere_init(&s, 3, r, sg, 0);
 *   vp_sphere_electrode e[2] = {{{0, 0, 1}, 0.005, 1e-3}, {{0, 0, -1}, 0.005, -1e-3}};
 *   double phi, E[3], p[3] = {0.01, 0.02, 0.03};
 *   vp_sphere_eval(&s, e, 2, p, &phi, E);
 *   vp_sphere_free(&s);
 */
#ifndef VP_SPHERE_REF_H
#define VP_SPHERE_REF_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define VP_SPHERE_MAX_SHELLS 8

typedef struct {
    int n_shells;
    double radius[VP_SPHERE_MAX_SHELLS]; /* outer radius of shell i (m), increasing */
    double sigma[VP_SPHERE_MAX_SHELLS];  /* conductivity of shell i (S/m), between radius[i-1] and radius[i] */
    int n_max;                           /* highest degree kept */
    double *coef;                        /* per degree n (1..n_max), per shell: a_i, b_i for unit outer flux */
} vp_sphere;

typedef struct {
    double dir[3];      /* direction of the electrode centre from the sphere centre (normalised inside) */
    double cap_radius;  /* m: a uniform-current cap of surface points within this distance of the axis
                           through dir (angular radius asin(cap_radius / R)); 0: a point electrode */
    double current;     /* A, positive = into the body; the currents of all electrodes must sum to 0 */
} vp_sphere_electrode;

/* n_max 0: 4000 (enough for points down to ~0.1 mm below the surface). Returns 0, or -1 when
 * radii/conductivities are not positive and increasing or out of memory. */
int vp_sphere_init(vp_sphere *s, int n_shells, const double *radius, const double *sigma, int n_max);
void vp_sphere_free(vp_sphere *s);

/* Potential (V) and field E = -grad phi (V/m) at point p (m, |p| < outer radius) for the given
 * electrodes; E may be NULL. The series is summed until its terms fall below 1e-13 relative. */
void vp_sphere_eval(const vp_sphere *s, const vp_sphere_electrode *e, int n_e, const double p[3], double *phi,
                    double E[3]);

/* SimNIBS comparison metrics over n field vectors (n x 3, x fastest per vector):
 * RDM = || E/||E|| - Eref/||Eref|| ||, MAG = | ln(||E|| / ||Eref||) |, ||.|| the L2 norm over
 * all n vectors. */
double vp_sphere_rdm(const double *E, const double *Eref, size_t n);
double vp_sphere_mag(const double *E, const double *Eref, size_t n);

#ifdef __cplusplus
}
#endif
#endif
