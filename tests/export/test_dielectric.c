/* The Gabriel 1996 model against published values (IFAC/IT'IS tables of Gabriel's parameters at
 * 900 MHz), range checks, name matching, and smooth positive curves 10 Hz..100 GHz for every
 * tissue of the shipped table. */
#include <math.h>
#include <string.h>

#include "vp_dielectric.h"
#include "vp_error.h"
#include "vp_test.h"

/* Published value at f (from Gabriel's parameters, as tabulated by IFAC-CNR and IT'IS). */
static void check_published(const vp_dielectric_table *d, const char *name, double f, double eps_want,
                            double sig_want)
{
    const vp_dielectric_params *p = vp_dielectric_find(d, name);
    VP_CHECK(p != NULL);
    if (!p) return;
    double e = 0, s = 0;
    VP_CHECK_OK(vp_dielectric_eval(p, f, &e, &s));
    fprintf(stderr, "%s at %g Hz: eps_r %.4f sigma %.5f S/m\n", name, f, e, s);
    VP_CHECK_REL(e, eps_want, 0.005);
    VP_CHECK_REL(s, sig_want, 0.005);
}

int main(void)
{
    vp_dielectric_table d;
    VP_CHECK_OK(vp_dielectric_load(NULL, &d));
    VP_CHECK(d.n >= 60);

    check_published(&d, "muscle", 900e6, 55.0, 0.943);
    check_published(&d, "blood", 900e6, 61.4, 1.54);
    /* Further IFAC values at 900 MHz, same model: grey and white matter, fat, dry skin. */
    check_published(&d, "brain_grey_matter", 900e6, 52.725, 0.94227);
    check_published(&d, "BrainWhiteMatter", 900e6, 38.886, 0.59094);
    check_published(&d, "Fat", 900e6, 5.4596, 0.051043);
    check_published(&d, "skin_dry", 900e6, 41.405, 0.86674);

    /* Names: case, separators and aliases; unknown names are not found. */
    VP_CHECK(vp_dielectric_find(&d, "Brain Grey Matter") == vp_dielectric_find(&d, "grey_matter"));
    VP_CHECK(vp_dielectric_find(&d, "CSF") == vp_dielectric_find(&d, "CerebroSpinalFluid"));
    VP_CHECK(vp_dielectric_find(&d, "unobtainium") == NULL);
    VP_CHECK(vp_dielectric_find(&d, "") == NULL);

    /* Dry skin keeps the published ionic conductivity: sigma -> 0.0002 S/m at low frequency. */
    const vp_dielectric_params *skin = vp_dielectric_find(&d, "skin_dry");
    VP_CHECK(skin && skin->sig == 0.0002);

    /* Outside 10 Hz..100 GHz: a clear error. */
    double e, s;
    VP_CHECK(vp_dielectric_eval(skin, 5.0, &e, &s) == VP_ERR_ARG);
    VP_CHECK(strstr(vp_error_message(), "10 Hz to 100 GHz") != NULL);
    VP_CHECK(vp_dielectric_eval(skin, 200e9, &e, &s) == VP_ERR_ARG);
    VP_CHECK(vp_dielectric_eval(skin, NAN, &e, &s) == VP_ERR_ARG);
    VP_CHECK_OK(vp_dielectric_eval(skin, 10.0, &e, &s));
    VP_CHECK_OK(vp_dielectric_eval(skin, 100e9, &e, &s));

    /* Curves: positive and smooth between neighbouring log-spaced samples (80 per decade). Each
     * Cole-Cole term's real part falls with frequency no faster than a Debye term (as f^-2) and its
     * conductivity rises no faster than f^2, so the sum must obey: eps_r non-increasing with
     * |d ln eps_r / d ln f| <= 2, sigma non-decreasing with d ln sigma / d ln f <= 2. A jump
     * (wrong parameter, unit slip, branch error in cpow) breaks these bounds. */
    const int per_decade = 80, n = 10 * per_decade;
    for (int t = 0; t < d.n; t++) {
        const vp_dielectric_params *p = &d.rows[t];
        double e0 = 0, s0 = 0, f0 = 0;
        int bad = 0;
        int is_air = p->sig == 0 && p->del[0] == 0 && p->del[1] == 0 && p->del[2] == 0 && p->del[3] == 0;
        for (int i = 0; i <= n && !bad; i++) {
            double f = i == n ? VP_DIELECTRIC_FMAX_HZ : pow(10.0, 1.0 + (double)i / per_decade);
            VP_CHECK_OK(vp_dielectric_eval(p, f, &e, &s));
            if (!(e >= 1.0 && isfinite(e))) bad = 1, fprintf(stderr, "%s: eps_r %g at %g Hz\n", p->name, e, f);
            if (!(is_air ? s == 0 : s > 0) || !isfinite(s))
                bad = 1, fprintf(stderr, "%s: sigma %g at %g Hz\n", p->name, s, f);
            if (i > 0 && !bad) {
                double dl = 2.0 * log(f / f0) * (1 + 1e-6);
                if (e > e0 * (1 + 1e-12) || log(e0 / e) > dl)
                    bad = 1, fprintf(stderr, "%s: eps_r jumps %g -> %g at %g Hz\n", p->name, e0, e, f);
                if (!is_air && (s < s0 * (1 - 1e-12) || log(s / s0) > dl))
                    bad = 1, fprintf(stderr, "%s: sigma jumps %g -> %g at %g Hz\n", p->name, s0, s, f);
            }
            e0 = e, s0 = s, f0 = f;
        }
        VP_CHECK(!bad);
    }

    /* A tissue table row without or with an unknown mapping fails naming the tissue. */
    vp_tissue_table tt;
    vp_tissue_table_init(&tt);
    vp_tissue row = {.id = 1, .name = "muscle", .gabriel = "Muscle", .sigma = 0.2};
    VP_CHECK_OK(vp_tissue_table_add(&tt, &row));
    double sig1[2];
    VP_CHECK_OK(vp_dielectric_for_tissues(&d, &tt, 900e6, NULL, sig1));
    VP_CHECK_REL(sig1[0], 0.943, 0.005);
    vp_tissue row2 = {.id = 2, .name = "goo", .gabriel = "", .sigma = 0.2};
    VP_CHECK_OK(vp_tissue_table_add(&tt, &row2));
    VP_CHECK(vp_dielectric_for_tissues(&d, &tt, 900e6, NULL, sig1) == VP_ERR_ARG);
    VP_CHECK(strstr(vp_error_message(), "goo") != NULL);
    VP_CHECK(vp_dielectric_set_sigma(&tt, 1e3) == VP_ERR_ARG);
    VP_CHECK(tt.rows[0].sigma == 0.2); /* unchanged on failure */
    tt.n = 1;
    VP_CHECK_OK(vp_dielectric_set_sigma(&tt, 1e3));
    double s1k;
    VP_CHECK_OK(vp_dielectric_eval(vp_dielectric_find(&d, "muscle"), 1e3, NULL, &s1k));
    VP_CHECK_NEAR(tt.rows[0].sigma, s1k, 0);
    tt.n = 2;
    vp_tissue_table_free(&tt);
    vp_dielectric_free(&d);
    VP_TEST_END();
}
