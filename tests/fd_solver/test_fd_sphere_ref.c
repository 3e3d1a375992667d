/* The analytic multi-shell sphere reference (sphere_ref.c) against closed forms and identities:
 * the homogeneous sphere's point-electrode potential in closed form (generating functions of the
 * Legendre series), a 3-shell sphere with equal conductivities equals it, continuity of phi,
 * sigma E_r and tangential E at interfaces under 100x contrast, the cap electrode against
 * numerical quadrature of point sources over the cap, E against finite differences of phi,
 * convergence of the series, and the RDM/MAG metrics. */
#include <math.h>
#include <stdlib.h>

#include "sphere_ref.h"
#include "vp_test.h"

/* homogeneous sphere, point source I at unit direction u: I/(4 pi sigma R) [2/D - 2 + ln(2/(1 - t mu + D))] */
static double closed_point(double R, double sg, const double u[3], double I, const double p[3])
{
    double r = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]), t = r / R;
    double mu = r > 0 ? (p[0] * u[0] + p[1] * u[1] + p[2] * u[2]) / r : 0;
    double D = sqrt(1 - 2 * t * mu + t * t);
    return I / (4 * M_PI * sg * R) * (2 / D - 2 + log(2 / (1 - t * mu + D)));
}

static void unit(double v[3])
{
    double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int d = 0; d < 3; d++) v[d] /= n;
}

int main(void)
{
    const double R = 0.095, I = 1e-3;
    vp_sphere_electrode e[2] = {{{0, 0, 1}, 0, I}, {{1, 0.3, 0.8}, 0, -I}};
    unit(e[1].dir);
    const double pts[5][3] = {{0, 0, 0.05}, {0.02, -0.03, 0.01}, {-0.06, 0.02, -0.04}, {0.0, 0.0, 0.0}, {0.07, 0.01, 0.05}};
    /* 1: homogeneous sphere vs closed form, as 1 shell and as 3 shells of equal sigma */
    vp_sphere s1, s3;
    double r1[1] = {R}, g1[1] = {0.33}, r3[3] = {0.085, 0.09, R}, g3[3] = {0.33, 0.33, 0.33};
    VP_CHECK(vp_sphere_init(&s1, 1, r1, g1, 0) == 0);
    VP_CHECK(vp_sphere_init(&s3, 3, r3, g3, 0) == 0);
    for (int k = 0; k < 5; k++) {
        double ref = closed_point(R, 0.33, e[0].dir, I, pts[k]) + closed_point(R, 0.33, e[1].dir, -I, pts[k]);
        double p1, p3, E1[3], E3[3];
        vp_sphere_eval(&s1, e, 2, pts[k], &p1, E1);
        vp_sphere_eval(&s3, e, 2, pts[k], &p3, E3);
        const double scale = I / (4 * M_PI * 0.33 * R); /* the origin's potential is 0 */
        VP_CHECK_NEAR(p1, ref, 1e-9 * (fabs(ref) + scale));
        VP_CHECK_NEAR(p3, ref, 1e-9 * (fabs(ref) + scale));
        /* E = -grad phi of the closed form, central differences */
        for (int d = 0; d < 3; d++) {
            double a[3] = {pts[k][0], pts[k][1], pts[k][2]}, b[3] = {pts[k][0], pts[k][1], pts[k][2]};
            const double hh = 1e-6;
            a[d] += hh, b[d] -= hh;
            double fd = -((closed_point(R, 0.33, e[0].dir, I, a) + closed_point(R, 0.33, e[1].dir, -I, a)) -
                          (closed_point(R, 0.33, e[0].dir, I, b) + closed_point(R, 0.33, e[1].dir, -I, b))) /
                        (2 * hh);
            VP_CHECK_NEAR(E1[d], fd, 1e-6 * (fabs(E1[0]) + fabs(E1[1]) + fabs(E1[2])));
            VP_CHECK_NEAR(E3[d], E1[d], 1e-9 * (fabs(E1[0]) + fabs(E1[1]) + fabs(E1[2])));
        }
    }
    /* the anode is at the higher potential */
    double pa, pc, near_a[3] = {0, 0, 0.09}, near_c[3] = {0.09 * e[1].dir[0], 0.09 * e[1].dir[1], 0.09 * e[1].dir[2]};
    vp_sphere_eval(&s1, e, 2, near_a, &pa, NULL);
    vp_sphere_eval(&s1, e, 2, near_c, &pc, NULL);
    VP_CHECK(pa > 0 && pc < 0);
    vp_sphere_free(&s1);
    vp_sphere_free(&s3);

    /* 2: 4 shells (brain, 3 mm CSF, skull, scalp) with cap electrodes off a common axis */
    vp_sphere s4;
    double r4[4] = {0.080, 0.083, 0.089, R}, g4[4] = {0.33, 1.79, 0.01, 0.43};
    VP_CHECK(vp_sphere_init(&s4, 4, r4, g4, 0) == 0);
    vp_sphere_electrode c[2] = {{{0.3, 0.2, 1}, 0.005, I}, {{-0.4, 0.9, -0.3}, 0.005, -I}};
    /* continuity at each interface, along a direction not special to the electrodes */
    double dir[3] = {0.5, 0.4, 0.77};
    unit(dir);
    for (int i = 0; i < 3; i++) {
        double rin = r4[i] * (1 - 1e-10), rout = r4[i] * (1 + 1e-10);
        double pin[3], pout[3], fin, fout, Ein[3], Eout[3];
        for (int d = 0; d < 3; d++) pin[d] = rin * dir[d], pout[d] = rout * dir[d];
        vp_sphere_eval(&s4, c, 2, pin, &fin, Ein);
        vp_sphere_eval(&s4, c, 2, pout, &fout, Eout);
        double ern = Ein[0] * dir[0] + Ein[1] * dir[1] + Ein[2] * dir[2];
        double erout = Eout[0] * dir[0] + Eout[1] * dir[1] + Eout[2] * dir[2];
        VP_CHECK_REL(fin, fout, 1e-7);
        VP_CHECK_REL(g4[i] * ern, g4[i + 1] * erout, 1e-6);
        for (int d = 0; d < 3; d++) /* tangential parts */
            VP_CHECK_NEAR(Ein[d] - ern * dir[d], Eout[d] - erout * dir[d], 1e-6 * sqrt(Ein[0] * Ein[0] + Ein[1] * Ein[1] + Ein[2] * Ein[2]));
        /* E_r really jumps by the conductivity ratio (the test above is not vacuous) */
        VP_CHECK(fabs(ern - erout) > 1e-3 * fabs(ern));
    }
    /* E = -grad phi in the multi-shell case (finite differences of the series) */
    {
        double p0[3] = {0.02, 0.03, 0.05}, E[3], f;
        vp_sphere_eval(&s4, c, 2, p0, &f, E);
        double En = sqrt(E[0] * E[0] + E[1] * E[1] + E[2] * E[2]);
        for (int d = 0; d < 3; d++) {
            double a[3] = {p0[0], p0[1], p0[2]}, b[3] = {p0[0], p0[1], p0[2]}, fa, fb;
            a[d] += 1e-6, b[d] -= 1e-6;
            vp_sphere_eval(&s4, c, 2, a, &fa, NULL);
            vp_sphere_eval(&s4, c, 2, b, &fb, NULL);
            VP_CHECK_NEAR(E[d], -(fa - fb) / 2e-6, 1e-5 * En);
        }
    }
    /* cap = point sources integrated over the cap (midpoint rule in (theta, azimuth)) */
    {
        double p0[3] = {0.01, 0.02, 0.06}, fcap, Ecap[3];
        vp_sphere_electrode one[1] = {{{0.3, 0.2, 1}, 0.01, I}}, sink[1] = {{{-0.4, 0.9, -0.3}, 0, -I}};
        unit(one[0].dir);
        vp_sphere_electrode both[2] = {one[0], sink[0]};
        vp_sphere_eval(&s4, both, 2, p0, &fcap, Ecap);
        double u[3] = {one[0].dir[0], one[0].dir[1], one[0].dir[2]};
        double t1[3] = {-u[1], u[0], 0};
        unit(t1);
        double t2[3] = {u[1] * t1[2] - u[2] * t1[1], u[2] * t1[0] - u[0] * t1[2], u[0] * t1[1] - u[1] * t1[0]};
        double alpha = asin(0.01 / R), area = 2 * M_PI * R * R * (1 - cos(alpha));
        const int nt = 60, na = 120;
        double acc = 0, wsum = 0;
        for (int it = 0; it < nt; it++)
            for (int ia = 0; ia < na; ia++) {
                double th = (it + 0.5) * alpha / nt, ph = (ia + 0.5) * 2 * M_PI / na;
                double dA = R * R * sin(th) * (alpha / nt) * (2 * M_PI / na);
                vp_sphere_electrode pt[2] = {{{0, 0, 0}, 0, I * dA / area}, sink[0]};
                for (int d = 0; d < 3; d++)
                    pt[0].dir[d] = cos(th) * u[d] + sin(th) * (cos(ph) * t1[d] + sin(ph) * t2[d]);
                pt[1].current = -I * dA / area;
                double f;
                vp_sphere_eval(&s4, pt, 2, p0, &f, NULL);
                acc += f;
                wsum += dA;
            }
        VP_CHECK_REL(wsum, area, 1e-3);
        VP_CHECK_REL(acc * area / wsum, fcap, 1e-4);
    }
    /* convergence: 300 terms already agree with 4000 in the brain; near the scalp they do not */
    {
        vp_sphere s300;
        VP_CHECK(vp_sphere_init(&s300, 4, r4, g4, 300) == 0);
        double pin[3] = {0.03, 0.02, 0.06}, f1, f2, pout[3] = {0.0, 0.0, 0.0945}, f3, f4;
        vp_sphere_electrode pp[2] = {{{0, 0, 1}, 0, I}, {{0, 1, 0}, 0, -I}};
        vp_sphere_eval(&s4, c, 2, pin, &f1, NULL);
        vp_sphere_eval(&s300, c, 2, pin, &f2, NULL);
        VP_CHECK_REL(f2, f1, 1e-12);
        vp_sphere_eval(&s4, pp, 2, pout, &f3, NULL);
        vp_sphere_eval(&s300, pp, 2, pout, &f4, NULL);
        VP_CHECK(fabs(f3 - f4) > 1e-6 * fabs(f3));
        vp_sphere_free(&s300);
    }
    vp_sphere_free(&s4);
    VP_CHECK(vp_sphere_init(&s4, 2, (double[]){0.09, 0.08}, g4, 0) == -1); /* radii not increasing */

    /* 3: metrics */
    double E[6] = {1, 0, 0, 0, 2, 0}, E2[6] = {2, 0, 0, 0, 4, 0}, Eo[6] = {0, 1, 0, -2, 0, 0};
    VP_CHECK_NEAR(vp_sphere_rdm(E, E2, 2), 0.0, 1e-12);
    VP_CHECK_NEAR(vp_sphere_mag(E2, E, 2), log(2.0), 1e-12);
    VP_CHECK_NEAR(vp_sphere_rdm(E, Eo, 2), sqrt(2.0), 1e-12);
    VP_TEST_END();
}
