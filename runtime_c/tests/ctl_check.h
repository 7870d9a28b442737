/* What the controller's C tests (test_ctl.c, test_faults.c) share: the check harness (check.h)
 * and what both need to judge a torque. Include after ctl.h, in one translation unit per
 * executable. */
#ifndef FBM_CTL_CHECK_H
#define FBM_CTL_CHECK_H

#include <math.h>

#include "check.h"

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
