/* Parsing numbers and quantities with units from user text ("85,90,95", "2mA", "900MHz"),
 * shared by the command line and the library readers of montages and configs. */
#include "vp_units.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

vp_status vp_parse_double(const char *s, const char *what, double *out)
{
    char *end;
    double v = strtod(s, &end);
    if (end == s || *end != '\0' || !isfinite(v)) return vp_error_set(VP_ERR_ARG, "%s: '%s' is not a number", what, s);
    *out = v;
    return VP_OK;
}

vp_status vp_parse_doubles(const char *s, const char *what, double *out, int max, int *n)
{
    *n = 0;
    char buf[1024];
    snprintf(buf, sizeof buf, "%s", s);
    char *save = NULL;
    for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        if (*n >= max) return vp_error_set(VP_ERR_ARG, "%s: more than %d values in '%s'", what, max, s);
        vp_status st = vp_parse_double(tok, what, &out[*n]);
        if (st) return st;
        (*n)++;
    }
    if (*n == 0) return vp_error_set(VP_ERR_ARG, "%s: no values in '%s'", what, s);
    return VP_OK;
}

vp_status vp_parse_quantity(const char *s, const char *unit, const char *what, double *out)
{
    char *end;
    double v = strtod(s, &end);
    if (end == s || !isfinite(v)) return vp_error_set(VP_ERR_ARG, "%s: '%s' is not a number", what, s);
    double scale = 1.0;
    if (*end && strcmp(end, unit) != 0) {
        static const struct { char p; double f; } pre[] = {
            {'p', 1e-12}, {'n', 1e-9}, {'u', 1e-6}, {'m', 1e-3}, {'k', 1e3}, {'K', 1e3}, {'M', 1e6}, {'G', 1e9}};
        int ok = 0;
        for (size_t i = 0; i < sizeof pre / sizeof pre[0]; i++)
            if (end[0] == pre[i].p && (end[1] == '\0' || strcmp(end + 1, unit) == 0)) {
                /* A lone "m" after a number in Hz or A is milli, never mega. */
                scale = pre[i].f, ok = 1;
                break;
            }
        if (!ok) return vp_error_set(VP_ERR_ARG, "%s: '%s' has an unknown unit (expected %s)", what, s, unit);
    }
    *out = v * scale;
    return VP_OK;
}
