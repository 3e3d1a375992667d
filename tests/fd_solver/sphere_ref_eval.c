/* The analytic sphere reference (sphere_ref.h) as a command, for the tests that judge a solve run
 * through the CLI (under mpirun, say) against it:
 *
 *   sphere_ref_eval RADII_MM SIGMA ELECTRODE... IN OUT
 *
 * RADII_MM and SIGMA: the shells innermost first, comma-separated (mm, S/m), centred at the
 * origin. ELECTRODE: x,y,z,cap_radius_mm,current_A (the cap's centre on the outer sphere, its
 * current positive into the body). IN: points as little-endian float64 x,y,z in mm; OUT receives
 * E (V/m) at each, float64 x,y,z. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sphere_ref.h"

static int parse_list(const char *s, double *out, int max)
{
    int n = 0;
    for (char *end; *s && n < max; s = *end == ',' ? end + 1 : end) {
        out[n++] = strtod(s, &end);
        if (end == s) return -1;
        if (*end != ',' && *end != '\0') return -1;
    }
    return *s ? -1 : n;
}

int main(int argc, char **argv)
{
    if (argc < 6) {
        fprintf(stderr, "usage: %s RADII_MM SIGMA x,y,z,cap_mm,current_A... IN.f64 OUT.f64\n", argv[0]);
        return 2;
    }
    double r[VP_SPHERE_MAX_SHELLS], sg[VP_SPHERE_MAX_SHELLS];
    const int n = parse_list(argv[1], r, VP_SPHERE_MAX_SHELLS);
    if (n < 1 || parse_list(argv[2], sg, VP_SPHERE_MAX_SHELLS) != n) {
        fprintf(stderr, "sphere_ref_eval: radii and conductivities: one of each per shell\n");
        return 2;
    }
    for (int i = 0; i < n; i++) r[i] *= 1e-3;
    const int ne = argc - 5;
    vp_sphere_electrode *e = calloc((size_t)ne, sizeof *e);
    for (int q = 0; q < ne; q++) {
        double v[5];
        if (!e || parse_list(argv[3 + q], v, 5) != 5) {
            fprintf(stderr, "sphere_ref_eval: electrode '%s': x,y,z,cap_radius_mm,current_A\n", argv[3 + q]);
            return 2;
        }
        memcpy(e[q].dir, v, sizeof e[q].dir); /* normalised by vp_sphere_eval */
        e[q].cap_radius = v[3] * 1e-3, e[q].current = v[4];
    }
    vp_sphere s;
    if (vp_sphere_init(&s, n, r, sg, 0)) {
        fprintf(stderr, "sphere_ref_eval: radii and conductivities must be positive, radii increasing\n");
        return 2;
    }
    FILE *in = fopen(argv[argc - 2], "rb"), *out = fopen(argv[argc - 1], "wb");
    if (!in || !out) {
        fprintf(stderr, "sphere_ref_eval: cannot open %s\n", in ? argv[argc - 1] : argv[argc - 2]);
        return 1;
    }
    double p[3], E[3], phi;
    size_t m = 0;
    while (fread(p, sizeof p, 1, in) == 1) {
        for (int a = 0; a < 3; a++) p[a] *= 1e-3;
        vp_sphere_eval(&s, e, ne, p, &phi, E);
        if (fwrite(E, sizeof E, 1, out) != 1) {
            fprintf(stderr, "sphere_ref_eval: cannot write %s\n", argv[argc - 1]);
            return 1;
        }
        m++;
    }
    fclose(in);
    if (fclose(out)) {
        fprintf(stderr, "sphere_ref_eval: cannot write %s\n", argv[argc - 1]);
        return 1;
    }
    fprintf(stderr, "sphere_ref_eval: %zu points\n", m);
    vp_sphere_free(&s);
    free(e);
    return 0;
}
