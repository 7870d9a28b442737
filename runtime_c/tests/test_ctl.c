/* Status codes of the controller: calls out of order, bad tables, bad inputs, recovery.
 * Prints one line per check and "N passed, M failed"; exit status 0 when all pass. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ctl.h"
#include "ctl_check.h"

static void good_params(ctl_params_t *p)
{
    int i;
    ctl_params_default(p);
    for (i = 0; i < 6; ++i) {
        p->kp[i] = 100.0;
        p->kd[i] = 20.0;
    }
}

static void test_order_of_calls(void)
{
    ctl_params_t p;
    double tau[FBM_NA], v[FBM_NV] = {0.0};
    int i;
    for (i = 0; i < FBM_NA; ++i) tau[i] = NAN;
    check(ctl_step(0.0, Q_REST, v, NULL, tau, NULL) == CTL_ERR_NOT_INITIALISED,
          "step before init gives CTL_ERR_NOT_INITIALISED");
    check(torque_safe(tau), "step before init writes a finite torque");
    check(ctl_terminate() == CTL_ERR_NOT_INITIALISED, "terminate before init is refused");
    good_params(&p);
    check(ctl_init(&p, Q_REST) == CTL_OK, "init with a good table");
    check(ctl_init(&p, Q_REST) == CTL_ERR_ALREADY_INITIALISED, "double init is refused");
    check(ctl_terminate() == CTL_OK, "terminate");
    check(ctl_terminate() == CTL_ERR_NOT_INITIALISED, "double terminate is refused");
}

static void test_bad_tables(void)
{
    ctl_params_t p;
    const char *what = NULL;
    good_params(&p);
    p.dt = 0.0;
    check(ctl_init(&p, Q_REST) == CTL_ERR_PARAMS, "dt = 0 is refused at init");
    check(ctl_params_check(&p, &what) == CTL_ERR_PARAMS && what != NULL && strstr(what, "dt") != NULL,
          "the check names dt");
    good_params(&p);
    p.kp[2] = -1.0;
    check(ctl_init(&p, Q_REST) == CTL_ERR_PARAMS, "a negative gain is refused");
    good_params(&p);
    p.kd[0] = NAN;
    check(ctl_init(&p, Q_REST) == CTL_ERR_PARAMS, "a NaN gain is refused");
    good_params(&p);
    p.t_out = p.t_in;
    check(ctl_init(&p, Q_REST) == CTL_ERR_PARAMS, "t_out <= t_in is refused");
    check(ctl_init(NULL, Q_REST) == CTL_ERR_NULL, "a NULL table is refused");
    check(ctl_init(&p, NULL) == CTL_ERR_NULL, "a NULL configuration is refused");
}

static void test_bad_inputs_and_recovery(void)
{
    ctl_params_t p;
    double q[FBM_NV], v[FBM_NV], tau[FBM_NA];
    const double bad[3] = {NAN, INFINITY, 1e300};
    char what[128];
    ctl_status_t st;
    int i, b;
    double t = 0.0;
    good_params(&p);
    check(ctl_init(&p, Q_REST) == CTL_OK, "init");
    for (i = 0; i < FBM_NV; ++i) {
        q[i] = Q_REST[i];
        v[i] = 0.0;
    }
    st = ctl_step(t, q, v, NULL, tau, NULL);
    check(st == CTL_OK || st == CTL_SATURATED, "a good first step");
    for (b = 0; b < 3; ++b) {
        for (i = 0; i < 2 * FBM_NV; ++i) {
            double *x = i < FBM_NV ? &q[i] : &v[i - FBM_NV];
            const double keep = *x;
            /* A huge arm angle is finite and in range for the guards: only flexible coordinates
             * and rates have ranges. */
            const int expect_fault = b < 2 || i < FBM_NB || i >= FBM_NV;
            t += p.dt;
            *x = bad[b];
            st = ctl_step(t, q, v, NULL, tau, NULL);
            *x = keep;
            if (expect_fault) {
                sprintf(what, "%s in %s[%d] gives CTL_ERR_INPUT and a safe torque",
                        b == 0 ? "NaN" : (b == 1 ? "inf" : "1e300"), i < FBM_NV ? "q" : "v",
                        i < FBM_NV ? i : i - FBM_NV);
                check(st == CTL_ERR_INPUT && torque_safe(tau), what);
            } else {
                sprintf(what, "1e300 in arm angle q[%d] gives a finite, limited torque", i);
                check(torque_safe(tau), what);
            }
            t += p.dt;
            st = ctl_step(t, q, v, NULL, tau, NULL);
            check((st == CTL_OK || st == CTL_SATURATED) && torque_safe(tau), "recovers on the next good step");
        }
    }
    check(ctl_step(t, NULL, v, NULL, tau, NULL) == CTL_ERR_NULL && torque_safe(tau),
          "a NULL configuration gives CTL_ERR_NULL and a safe torque");
    check(ctl_step(t, q, v, NULL, NULL, NULL) == CTL_ERR_NULL, "a NULL torque output is refused");
    check(ctl_step(t - 1.0, q, v, NULL, tau, NULL) == CTL_ERR_INPUT && torque_safe(tau),
          "time going backwards is an input fault");
    check(ctl_terminate() == CTL_OK, "terminate");
}

int main(void)
{
    test_order_of_calls();
    test_bad_tables();
    test_bad_inputs_and_recovery();
    return check_summary();
}
