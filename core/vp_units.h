/* Parsing numbers and quantities with units from user text. */
#ifndef VP_UNITS_H
#define VP_UNITS_H

#include "vp_api.h"

#include "vp_error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One finite number; `what` names it in errors ("--res: 'abc' is not a number"). */
VP_API vp_status vp_parse_double(const char *s, const char *what, double *out);
/* Comma-separated numbers "85,90,95" into out[0..max); *n receives the count. */
VP_API vp_status vp_parse_doubles(const char *s, const char *what, double *out, int max, int *n);
/* A value with an optional unit suffix: "2mA" -> 0.002 with base unit "A"; "900MHz" with "Hz";
 * plain numbers are taken in the base unit. Prefixes: p n u m k M G. */
VP_API vp_status vp_parse_quantity(const char *s, const char *unit, const char *what, double *out);

#ifdef __cplusplus
}
#endif
#endif
