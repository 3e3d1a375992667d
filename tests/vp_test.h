/* Minimal assertion helpers for the C tests: every check prints what it compared and the test
 * exits non-zero at the end when any check failed. VP_SKIP exits 77, which ctest reports as
 * skipped. */
#ifndef VP_TEST_H
#define VP_TEST_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static int vp_test_failures = 0;

#define VP_CHECK(cond)                                                                   \
    do {                                                                                 \
        if (!(cond)) {                                                                   \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond);     \
            vp_test_failures++;                                                          \
        }                                                                                \
    } while (0)

/* |a - b| <= tol */
#define VP_CHECK_NEAR(a, b, tol)                                                         \
    do {                                                                                 \
        double a_ = (a), b_ = (b), t_ = (tol);                                           \
        if (!(fabs(a_ - b_) <= t_)) {                                                    \
            fprintf(stderr, "%s:%d: %s = %.12g, expected %s = %.12g within %g\n", __FILE__, \
                    __LINE__, #a, a_, #b, b_, t_);                                        \
            vp_test_failures++;                                                          \
        }                                                                                \
    } while (0)

/* |a - b| <= rel * |b| */
#define VP_CHECK_REL(a, b, rel)                                                          \
    do {                                                                                 \
        double a_ = (a), b_ = (b), r_ = (rel);                                           \
        if (!(fabs(a_ - b_) <= r_ * fabs(b_))) {                                         \
            fprintf(stderr, "%s:%d: %s = %.12g, expected %s = %.12g within %g relative\n", \
                    __FILE__, __LINE__, #a, a_, #b, b_, r_);                              \
            vp_test_failures++;                                                          \
        }                                                                                \
    } while (0)

/* A vp_status call that must succeed. */
#define VP_CHECK_OK(call)                                                                \
    do {                                                                                 \
        int s_ = (int)(call);                                                            \
        if (s_ != 0) {                                                                   \
            fprintf(stderr, "%s:%d: %s failed: %s\n", __FILE__, __LINE__, #call,         \
                    vp_error_message());                                                  \
            vp_test_failures++;                                                          \
        }                                                                                \
    } while (0)

#define VP_SKIP(why)                                                                     \
    do {                                                                                 \
        fprintf(stderr, "SKIP: %s\n", why);                                              \
        exit(77);                                                                        \
    } while (0)

#define VP_TEST_END()                                                                    \
    do {                                                                                 \
        if (vp_test_failures) fprintf(stderr, "%d check(s) failed\n", vp_test_failures); \
        return vp_test_failures ? 1 : 0;                                                 \
    } while (0)

#endif
