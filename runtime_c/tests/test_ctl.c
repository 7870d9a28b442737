/* Status codes and torques of the controller: calls out of order, bad tables, bad inputs,
 * recovery. Every torque is checked for its exact value: a computed one is the generated law's
 * own output at that state and time, clamped (expected_torque, ctl_check.h), a fault holds the
 * last good torque bit for bit, a call before init writes zeros. Prints one line per check and
 * "N passed, M failed"; exit status 0 when all pass. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ctl.h"
#include "ctl_check.h"

static const double NO_MOMENTUM[FBM_NMOM] = {0.0};

static void good_params(ctl_params_t *p)
{
    int i;
    ctl_params_default(p);
    for (i = 0; i < 6; ++i) {
        p->kp[i] = 100.0;
        p->kd[i] = 20.0;
    }
}

static int torque_zero(const double tau[FBM_NA])
{
    static const double zero[FBM_NA] = {0.0};
    return memcmp(tau, zero, sizeof zero) == 0;
}

static void test_order_of_calls(void)
{
    ctl_params_t p;
    double tau[FBM_NA], v[FBM_NV] = {0.0};
    int i;
    for (i = 0; i < FBM_NA; ++i) tau[i] = NAN;
    check(ctl_step(0.0, Q_REST, v, NULL, tau, NULL) == CTL_ERR_NOT_INITIALISED,
          "step before init gives CTL_ERR_NOT_INITIALISED");
    check(torque_zero(tau), "step before init writes a zero torque");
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

/* One step at (t, q, v) whose torque must be the law's own (or, when the law's output is not
 * finite, CTL_ERR_OUTPUT and the last good torque); good[] is updated to the torque held next. */
static int exact_step(const ctl_params_t *p, double t, const double q[FBM_NV], const double v[FBM_NV],
                      double good[FBM_NA])
{
    double tau[FBM_NA], want[FBM_NA];
    const ctl_status_t expected = expected_torque(p, CTL_MODE_VS, t, Q_REST, q, v, NULL, NO_MOMENTUM, 0.0, want);
    const ctl_status_t st = ctl_step(t, q, v, NULL, tau, NULL);
    if (expected == CTL_ERR_OUTPUT) {
        return st == CTL_ERR_OUTPUT && torque_equal(tau, good);
    }
    memcpy(good, tau, sizeof want);
    return st == expected && torque_equal(tau, want);
}

/* A range's bounds as its kinds say, written here from the kinds' meaning, not from the
 * generated tables: (0, 1] and [-1, unbounded). */
static void test_ranges(void)
{
    const ctl_range_t open_low = {FBM_BOUND_EXCL, 0.0, FBM_BOUND_INCL, 1.0, "in (0, 1]"};
    const ctl_range_t closed_low = {FBM_BOUND_INCL, -1.0, FBM_BOUND_NONE, 0.0, ">= -1"};
    check(!ctl_in_range(&open_low, 0.0) && ctl_in_range(&open_low, 1e-300) && ctl_in_range(&open_low, 1.0),
          "(0, 1]: 0 out, the smallest positive and 1 in");
    check(!ctl_in_range(&open_low, nextafter(1.0, 2.0)), "(0, 1]: the next double above 1 out");
    check(ctl_in_range(&closed_low, -1.0) && !ctl_in_range(&closed_low, nextafter(-1.0, -2.0)) &&
          ctl_in_range(&closed_low, 1e300), "[-1, unbounded): -1 in, below it out, 1e300 in");
    check(!ctl_in_range(&closed_low, NAN) && !ctl_in_range(&closed_low, INFINITY) &&
          !ctl_in_range(&closed_low, -INFINITY), "NaN and the infinities are out of every range");
    check(!ctl_in_range(NULL, 0.5), "a NULL range holds nothing");
}

static void test_bad_inputs_and_recovery(void)
{
    ctl_params_t p;
    double q[FBM_NV], v[FBM_NV], tau[FBM_NA], good[FBM_NA];
    const double bad[3] = {NAN, INFINITY, 1e300};
    char what[160];
    int i, b;
    double t = 0.0;
    good_params(&p);
    check(ctl_init(&p, Q_REST) == CTL_OK, "init");
    for (i = 0; i < FBM_NV; ++i) {
        q[i] = Q_REST[i];
        v[i] = 0.0;
    }
    q[FBM_NV - 1] += 0.05; /* off the reference: the law has work to do */
    v[FBM_NB] = 0.1;
    check(exact_step(&p, t, q, v, good), "a good first step: the law's own torque");
    for (b = 0; b < 3; ++b) {
        for (i = 0; i < 2 * FBM_NV; ++i) {
            double *x = i < FBM_NV ? &q[i] : &v[i - FBM_NV];
            const double keep = *x;
            const char *name = b == 0 ? "NaN" : (b == 1 ? "inf" : "1e300");
            /* A huge arm angle is finite and in range for the guards: only flexible coordinates
             * and rates have ranges. */
            const int expect_fault = b < 2 || i < FBM_NB || i >= FBM_NV;
            t += p.dt;
            *x = bad[b];
            if (expect_fault) {
                ctl_status_t st = ctl_step(t, q, v, NULL, tau, NULL);
                (void)snprintf(what, sizeof what, "%s in %s[%d]: CTL_ERR_INPUT, the last good torque held", name,
                               i < FBM_NV ? "q" : "v", i < FBM_NV ? i : i - FBM_NV);
                check(st == CTL_ERR_INPUT && torque_equal(tau, good), what);
            } else {
                (void)snprintf(what, sizeof what, "1e300 in arm angle q[%d]: the law's own torque there", i);
                check(exact_step(&p, t, q, v, good), what);
            }
            *x = keep;
            t += p.dt;
            (void)snprintf(what, sizeof what, "  the next good step: the law's own torque at t = %g", t);
            check(exact_step(&p, t, q, v, good), what);
        }
    }
    check(ctl_step(t, NULL, v, NULL, tau, NULL) == CTL_ERR_NULL && torque_equal(tau, good),
          "a NULL configuration gives CTL_ERR_NULL and the last good torque");
    check(ctl_step(t, q, v, NULL, NULL, NULL) == CTL_ERR_NULL, "a NULL torque output is refused");
    check(ctl_step(t - 1.0, q, v, NULL, tau, NULL) == CTL_ERR_INPUT && torque_equal(tau, good),
          "time going backwards is an input fault, the last good torque held");
    check(ctl_terminate() == CTL_OK, "terminate");
}

int main(void)
{
    test_order_of_calls();
    test_bad_tables();
    test_ranges();
    test_bad_inputs_and_recovery();
    return check_summary();
}
