/* Shared helpers for the cmocka tests: cmocka 1.1.5 has no double comparison, so assert_near
 * compares doubles with an absolute tolerance and prints both values and the difference. */
#ifndef PRESS_TEST_H
#define PRESS_TEST_H

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <cmocka.h>

static inline void press_assert_near(double a, double b, double tol, const char *ea, const char *eb,
                                     const char *file, int line)
{
    if (!(fabs(a - b) <= tol)) {
        print_error("%s = %.12g, %s = %.12g: difference %.3g exceeds %.3g\n", ea, a, eb, b,
                    fabs(a - b), tol);
        _fail(file, line);
    }
}

#define assert_near(a, b, tol) press_assert_near((a), (b), (tol), #a, #b, __FILE__, __LINE__)
/* Relative: |a - b| <= rel * |b|. */
#define assert_rel(a, b, rel) press_assert_near((a), (b), (rel)*fabs(b), #a, #b, __FILE__, __LINE__)

#endif
