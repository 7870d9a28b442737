/* The check harness shared by the controller's C tests (test_ctl.c, test_faults.c): one line
 * per check, a summary line "N passed, M failed", the exit status; and what both need to judge
 * a torque. Include after ctl.h, in one translation unit per executable. */
#ifndef FBM_CTL_CHECK_H
#define FBM_CTL_CHECK_H

#include <math.h>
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

/* Prints the summary; the exit status of the test program. */
static int check_summary(void)
{
    printf("%d passed, %d failed\n", g_passed, g_failed);
    return g_failed == 0 ? 0 : 1;
}

static const double Q_REST[FBM_NV] = FBM_Q_REST;
static const double LIMIT[FBM_NA] = FBM_TORQUE_LIMIT;

/* Finite and within the limits. */
static int torque_safe(const double tau[FBM_NA])
{
    int i;
    for (i = 0; i < FBM_NA; ++i) {
        if (!isfinite(tau[i]) || fabs(tau[i]) > LIMIT[i]) {
            return 0;
        }
    }
    return 1;
}

#endif /* FBM_CTL_CHECK_H */
