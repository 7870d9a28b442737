/* The check harness of the C tests: one line per check ("ok  : ..." or "FAIL: ..."), a summary
 * line "N passed, M failed" (what tests/test_runtime.py and mk/flight.mk read) and the exit
 * status. Include in one translation unit per executable. */
#ifndef FBM_CHECK_H
#define FBM_CHECK_H

#include <stdio.h>

static int g_passed, g_failed;

static void check(int ok, const char *what)
{
    printf("%s: %s\n", ok ? "ok  " : "FAIL", what);
    if (ok) {
        g_passed++;
    } else {
        g_failed++;
    }
}

/* a == b without -Wfloat-equal's complaint (the tests mean exact equality). */
static inline int same(double a, double b) { return !(a < b) && !(a > b); }

/* Prints the summary; the exit status of the test program. */
static int check_summary(void)
{
    printf("%d passed, %d failed\n", g_passed, g_failed);
    return g_failed == 0 ? 0 : 1;
}

#endif /* FBM_CHECK_H */
