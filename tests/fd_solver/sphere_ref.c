/* Multi-shell sphere, point and cap electrodes: Legendre series after Rush & Driscoll (1968),
 * one (2N-1)-unknown system per degree with shell bases scaled to stay in [0,1] (no overflow at
 * high degree). See sphere_ref.h. */
#include "sphere_ref.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define NUNK (2 * VP_SPHERE_MAX_SHELLS)

/* Gaussian elimination with partial pivoting, m <= NUNK */
static int solve_dense(int m, double A[NUNK][NUNK], double *b)
{
    for (int c = 0; c < m; c++) {
        int p = c;
        for (int r = c + 1; r < m; r++)
            if (fabs(A[r][c]) > fabs(A[p][c])) p = r;
        if (A[p][c] == 0) return -1;
        if (p != c) {
            for (int k = 0; k < m; k++) {
                double t = A[c][k];
                A[c][k] = A[p][k];
                A[p][k] = t;
            }
            double t = b[c];
            b[c] = b[p];
            b[p] = t;
        }
        for (int r = c + 1; r < m; r++) {
            double f = A[r][c] / A[c][c];
            if (f == 0) continue;
            for (int k = c; k < m; k++) A[r][k] -= f * A[c][k];
            b[r] -= f * b[c];
        }
    }
    for (int c = m - 1; c >= 0; c--) {
        double v = b[c];
        for (int k = c + 1; k < m; k++) v -= A[c][k] * b[k];
        b[c] = v / A[c][c];
    }
    return 0;
}

int vp_sphere_init(vp_sphere *s, int n_shells, const double *radius, const double *sigma, int n_max)
{
    memset(s, 0, sizeof *s);
    if (n_shells < 1 || n_shells > VP_SPHERE_MAX_SHELLS) return -1;
    for (int i = 0; i < n_shells; i++) {
        if (!(radius[i] > 0) || !(sigma[i] > 0) || (i && !(radius[i] > radius[i - 1]))) return -1;
        s->radius[i] = radius[i];
        s->sigma[i] = sigma[i];
    }
    s->n_shells = n_shells;
    s->n_max = n_max > 0 ? n_max : 4000;
    const int N = n_shells;
    s->coef = calloc((size_t)(s->n_max + 1) * 2 * N, sizeof *s->coef);
    if (!s->coef) return -1;
    /* unknowns: a_0, then (a_i, b_i) for i >= 1: index ia(i) = 2i-1 (i>=1), ib(i) = 2i */
    const int m = 2 * N - 1;
    for (int n = 1; n <= s->n_max; n++) {
        double A[NUNK][NUNK] = {{0}}, rhs[NUNK] = {0};
        int row = 0;
#define IA(i) ((i) == 0 ? 0 : 2 * (i) - 1)
#define IB(i) (2 * (i))
        for (int i = 0; i + 1 < N; i++) { /* interface at radius[i] between shells i and i+1 */
            double q = i ? pow(s->radius[i - 1] / s->radius[i], n + 1) : 0; /* shell i's b basis there */
            double p = pow(s->radius[i] / s->radius[i + 1], n);              /* shell i+1's a basis there */
            /* phi: a_i + b_i q = a_{i+1} p + b_{i+1} */
            A[row][IA(i)] = 1;
            if (i) A[row][IB(i)] = q;
            A[row][IA(i + 1)] = -p;
            A[row][IB(i + 1)] = -1;
            row++;
            /* r sigma dphi/dr: sigma_i (n a_i - (n+1) b_i q) = sigma_{i+1} (n p a_{i+1} - (n+1) b_{i+1}) */
            A[row][IA(i)] = s->sigma[i] * n;
            if (i) A[row][IB(i)] = -s->sigma[i] * (n + 1) * q;
            A[row][IA(i + 1)] = -s->sigma[i + 1] * n * p;
            A[row][IB(i + 1)] = s->sigma[i + 1] * (n + 1);
            row++;
        }
        { /* outer surface: sigma dphi/dr = 1 (unit flux per harmonic) */
            int i = N - 1;
            double R = s->radius[i], q = i ? pow(s->radius[i - 1] / R, n + 1) : 0;
            A[row][IA(i)] = s->sigma[i] * n / R;
            if (i) A[row][IB(i)] = -s->sigma[i] * (n + 1) * q / R;
            rhs[row] = 1;
            row++;
        }
        if (solve_dense(m, A, rhs)) {
            vp_sphere_free(s);
            return -1;
        }
        double *c = s->coef + (size_t)n * 2 * N;
        for (int i = 0; i < N; i++) {
            c[2 * i] = rhs[IA(i)];
            c[2 * i + 1] = i ? rhs[IB(i)] : 0;
        }
#undef IA
#undef IB
    }
    return 0;
}

void vp_sphere_free(vp_sphere *s)
{
    free(s->coef);
    s->coef = NULL;
}

void vp_sphere_eval(const vp_sphere *s, const vp_sphere_electrode *e, int n_e, const double p[3], double *phi,
                    double E[3])
{
    const int N = s->n_shells;
    const double R = s->radius[N - 1];
    double r = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    int sh = 0;
    while (sh < N - 1 && r > s->radius[sh]) sh++;
    double rr = r > 1e-12 * R ? r : 1e-12 * R; /* at the centre only n = 1 contributes; any direction */
    double rhat[3] = {p[0] / rr, p[1] / rr, p[2] / rr};
    if (r <= 1e-12 * R) rhat[0] = 0, rhat[1] = 0, rhat[2] = 1;
    double ph = 0, Er = 0, Et[3] = {0, 0, 0};
    for (int q = 0; q < n_e; q++) {
        double u[3] = {e[q].dir[0], e[q].dir[1], e[q].dir[2]};
        double un = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        for (int d = 0; d < 3; d++) u[d] /= un;
        double mu = rhat[0] * u[0] + rhat[1] * u[1] + rhat[2] * u[2];
        if (mu > 1) mu = 1;
        if (mu < -1) mu = -1;
        /* source weight per degree: point (2n+1)/(4 pi R^2); cap (P_{n-1}(x) - P_{n+1}(x)) / (4 pi R^2 (1-x)) */
        double x = 1, cx = 0;
        int cap = e[q].cap_radius > 0;
        if (cap) {
            double sa = e[q].cap_radius / R;
            if (sa > 1) sa = 1;
            x = sqrt(1 - sa * sa);
            cx = 1 - x;
        }
        double Pm = 1, P = mu, dPm = 0, dP = 1;  /* P_{n-1}, P_n and derivatives at n = 1 */
        double Xm = 1, X = x, Xp = 0;            /* P_{n-1}(x), P_n(x), P_{n+1}(x) */
        Xp = (3 * x * X - 1 * Xm) / 2;
        double ra = rr / s->radius[sh], rb = sh ? s->radius[sh - 1] / rr : 0; /* per-degree ratios */
        double pa = ra, pb = rb * rb;            /* (r/r_i)^n, (r_{i-1}/r)^(n+1) at n = 1 */
        double sp = 0, sr = 0, st = 0, mag = 0;
        int small = 0;
        for (int n = 1; n <= s->n_max; n++) {
            double w = cap ? (Xm - Xp) / (4 * M_PI * R * R * cx) : (2 * n + 1) / (4 * M_PI * R * R);
            const double *c = s->coef + (size_t)n * 2 * N + 2 * sh;
            double f = c[0] * pa + c[1] * pb;
            double df = (c[0] * n * pa - c[1] * (n + 1) * pb) / rr;
            double tp = w * f * P, tr = w * df * P, tt = w * f * dP / rr;
            sp += tp;
            sr += tr;
            st += tt;
            double tm = fabs(w * f) + fabs(w * df) * R;
            if (tm > mag) mag = tm;
            small = tm < 1e-13 * mag ? small + 1 : 0;
            if (small >= 3) break;
            /* advance n -> n+1 */
            double Pn1 = ((2 * n + 1) * mu * P - n * Pm) / (n + 1);
            double dPn1 = dPm + (2 * n + 1) * P;
            Pm = P, P = Pn1, dPm = dP, dP = dPn1;
            if (cap) {
                double Xp2 = ((2 * (n + 1) + 1) * x * Xp - (n + 1) * X) / (n + 2);
                Xm = X, X = Xp, Xp = Xp2;
            }
            pa *= ra;
            pb *= rb;
        }
        ph += e[q].current * sp;
        /* grad of f(r) P_n(mu): f' P r_hat + f P'(mu) (u - mu r_hat) / r */
        Er += e[q].current * (sr - st * mu);
        for (int d = 0; d < 3; d++) Et[d] += e[q].current * st * u[d];
    }
    if (phi) *phi = ph;
    if (E)
        for (int d = 0; d < 3; d++) E[d] = -(Er * rhat[d] + Et[d]);
}

double vp_sphere_rdm(const double *E, const double *Eref, size_t n)
{
    double a = 0, b = 0;
    for (size_t i = 0; i < 3 * n; i++) a += E[i] * E[i], b += Eref[i] * Eref[i];
    a = sqrt(a), b = sqrt(b);
    double d = 0;
    for (size_t i = 0; i < 3 * n; i++) {
        double t = E[i] / a - Eref[i] / b;
        d += t * t;
    }
    return sqrt(d);
}

double vp_sphere_mag(const double *E, const double *Eref, size_t n)
{
    double a = 0, b = 0;
    for (size_t i = 0; i < 3 * n; i++) a += E[i] * E[i], b += Eref[i] * Eref[i];
    return fabs(log(sqrt(a) / sqrt(b)));
}
