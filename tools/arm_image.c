/* A minimal Cortex-M image around the controller, linked only to measure what ctl_init,
 * ctl_step and ctl_terminate bring in (code and data, with the generated laws and the
 * libm functions they call) with arm-none-eabi-size. Built twice by mk/flight.mk: with
 * -DFBM_ARM_BASELINE (no controller: the C library's start-up alone) and without; the
 * difference is the controller's share. Not run (no board), never part of the runtime. */
#include <stddef.h>

#include "ctl.h"

/* Written so that the compiler keeps the calls and their results. */
volatile double g_fbm_arm_sink;

int main(void)
{
#ifndef FBM_ARM_BASELINE
    static const double Q_REST[FBM_NV] = FBM_Q_REST;
    ctl_params_t params;
    ctl_telemetry_t tel;
    double v[FBM_NV] = {0.0};
    double tau[FBM_NA];
    int i;
    ctl_params_default(&params);
    if (ctl_init(&params, Q_REST) != CTL_OK) {
        return 1;
    }
    for (i = 0; i < 10; ++i) {
        if (ctl_step((double)i * params.dt, Q_REST, v, NULL, tau, &tel) >= CTL_ERR_FIRST) {
            return 2;
        }
        g_fbm_arm_sink = tau[0];
    }
    return ctl_terminate() == CTL_OK ? 0 : 3;
#else
    g_fbm_arm_sink = 0.0;
    return 0;
#endif
}
