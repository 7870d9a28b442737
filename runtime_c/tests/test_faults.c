/* Fault injection into the controller (ctl.h): non-finite and huge inputs, NULL pointers,
 * calls out of order, the dynamic and the kinematic singularity, commands beyond the torque
 * limits, too small work memory, sensors dropped or frozen, and recovery when the fault
 * clears. Built for every model by mk/flight.mk under ASan and UBSan; prints one line per
 * check and "N passed, M failed"; exit status 0 when all pass.
 *
 * Built twice: normally, and with -DGENFN_W_SIZE=1 -DFAULTS_SMALL_WORK, where only the
 * work-memory checks run. FAULT_Q_KIN_SINGULAR (a configuration where J_e loses rank) comes
 * from the header written by tools/kinematic_singularity.py; this file checks the rank loss
 * itself. ctl.c is one static instance: every case starts with ctl_init and ends with
 * ctl_terminate. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ctl.h"
#include "ctl_check.h"
#include "genfn.h"
#include "plant.h"
#include "traj.h"

#ifndef FAULTS_SMALL_WORK
#include "fault_configs.h"
#endif

/* Exactly +0 in every element. */
static int torque_zero(const double tau[FBM_NA])
{
    static const double zero[FBM_NA] = {0.0};
    return memcmp(tau, zero, sizeof zero) == 0;
}

static int computed(ctl_status_t st) { return st == CTL_OK || st == CTL_SATURATED; }

static void good_params(ctl_params_t *p)
{
    int i;
    ctl_params_default(p);
    p->duration = 100.0; /* slow: a few hundred steps stay near the start of the path */
    p->inside_mode = CTL_MODE_VS;
    for (i = 0; i < 6; ++i) {
        p->kp[i] = 100.0;
        p->kd[i] = 20.0;
    }
    for (i = 0; i < FBM_NB; ++i) {
        p->kvs[i] = 10.0; /* the base mode damped (zeta about 0.2) so that it dies out in the 3 s loops */
    }
    for (i = 0; i < FBM_NMOM; ++i) {
        p->kmc[i] = 1.0;
    }
}

static void set_rest(double q[FBM_NV], double v[FBM_NV])
{
    int i;
    for (i = 0; i < FBM_NV; ++i) {
        q[i] = Q_REST[i];
        v[i] = 0.0;
    }
}

/* ---------------------------------------------------------------------------------------- */
/* Too small work memory (the builds with -DGENFN_W_SIZE=1 or -DGENFN_ARG_SIZE=1).          */

#ifdef FAULTS_SMALL_WORK

/* Whether fn's own _work() sizes fit the arrays of this build. */
static int fits(const genfn_t *fn)
{
    casadi_int a = 0, r = 0, iw = 0, w = 0;
    return fn->work(&a, &r, &iw, &w) == 0 && a <= GENFN_ARG_SIZE && r <= GENFN_RES_SIZE &&
           iw <= GENFN_IW_SIZE && w <= GENFN_W_SIZE;
}

static void test_small_work(void)
{
    static const genfn_t USED[4] = {GENFN(ctrl_vs), GENFN(ctrl_vs_off), GENFN(ctrl_mc), GENFN(tip)};
    static const genfn_t FD = GENFN(fd);
    ctl_params_t p;
    double tau[FBM_NA], q[FBM_NV], v[FBM_NV];
    ctl_status_t st;
    int i, ctl_fits = 1;
    good_params(&p);
    set_rest(q, v);
    printf("this build: arg %d, res %d, iw %d, w %d (the model header: %d, %d, %d, %d)\n",
           (int)GENFN_ARG_SIZE, (int)GENFN_RES_SIZE, (int)GENFN_IW_SIZE, (int)GENFN_W_SIZE,
           (int)FBM_SZ_ARG, (int)FBM_SZ_RES, (int)FBM_SZ_IW, (int)FBM_SZ_W);
    for (i = 0; i < 4; ++i) {
        ctl_fits = ctl_fits && fits(&USED[i]);
    }
#ifdef FAULTS_EXPECT_REFUSED
    check(!ctl_fits, "the controller's functions need more work memory than this build reserves");
#endif
    for (i = 0; i < FBM_NA; ++i) {
        tau[i] = NAN;
    }
    if (!ctl_fits) {
        check(ctl_init(&p, Q_REST) == CTL_ERR_WORK, "ctl_init with too small work memory: CTL_ERR_WORK");
        st = ctl_step(0.0, q, v, NULL, tau, NULL);
        check(st == CTL_ERR_NOT_INITIALISED && !computed(st) && torque_zero(tau) && torque_safe(tau),
              "after the refused init, ctl_step: CTL_ERR_NOT_INITIALISED and zero torque");
        check(ctl_terminate() == CTL_ERR_NOT_INITIALISED, "after the refused init, nothing to terminate");
    } else {
        /* CasADi's SX functions keep their work in local variables: their _work() asks for no
         * w at all, whatever the header's FBM_SZ_W (the size of the virtual machine's work). */
        check(ctl_init(&p, Q_REST) == CTL_OK, "the functions' own _work() fits this build: ctl_init accepts it");
        st = ctl_step(0.0, q, v, NULL, tau, NULL);
        check(computed(st) && torque_safe(tau), "and computes");
        check(ctl_terminate() == CTL_OK, "terminate");
    }
    check(plant_init() == (fits(&FD) ? PLANT_OK : PLANT_ERR_WORK),
          "plant_init: PLANT_ERR_WORK exactly when fd does not fit");
}

#else /* the full set */

/* The controller at rest, one good step done at t = 0; tau is that step's torque. */
static int begin(const ctl_params_t *p, double tau[FBM_NA])
{
    double q[FBM_NV], v[FBM_NV];
    set_rest(q, v);
    if (ctl_init(p, Q_REST) != CTL_OK) {
        return 0;
    }
    return computed(ctl_step(0.0, q, v, NULL, tau, NULL));
}

static void end(void) { check(ctl_terminate() == CTL_OK, "terminate after the case"); }


/* ---------------------------------------------------------------------------------------- */
/* Calls out of order and NULL pointers.                                                     */

static void test_call_order(void)
{
    ctl_params_t p;
    ctl_telemetry_t tel;
    double tau[FBM_NA], q[FBM_NV], v[FBM_NV];
    int i;
    good_params(&p);
    set_rest(q, v);
    for (i = 0; i < FBM_NA; ++i) {
        tau[i] = NAN;
    }
    check(ctl_step(0.0, q, v, NULL, tau, NULL) == CTL_ERR_NOT_INITIALISED && torque_zero(tau),
          "step before init: CTL_ERR_NOT_INITIALISED, zero torque");
    check(ctl_terminate() == CTL_ERR_NOT_INITIALISED, "terminate before init: CTL_ERR_NOT_INITIALISED");
    check(ctl_init(&p, Q_REST) == CTL_OK, "init");
    check(ctl_init(&p, Q_REST) == CTL_ERR_ALREADY_INITIALISED, "double init: CTL_ERR_ALREADY_INITIALISED");
    check(computed(ctl_step(0.0, q, v, NULL, tau, NULL)) && torque_safe(tau),
          "the first instance still runs after a refused double init");
    check(ctl_terminate() == CTL_OK, "terminate");
    check(ctl_terminate() == CTL_ERR_NOT_INITIALISED, "double terminate: CTL_ERR_NOT_INITIALISED");
    check(ctl_step(0.0, q, v, NULL, tau, NULL) == CTL_ERR_NOT_INITIALISED && torque_zero(tau),
          "step after terminate: CTL_ERR_NOT_INITIALISED, zero torque");
    /* A new run reports nothing of the previous one, even when its first step is faulty. */
    check(ctl_init(&p, Q_REST) == CTL_OK, "init again after terminate");
    q[FBM_NB] = NAN;
    check(ctl_step(0.0, q, v, NULL, tau, &tel) == CTL_ERR_INPUT && torque_zero(tau),
          "a faulty first step: CTL_ERR_INPUT and zero torque (no good torque to hold yet)");
    check(isnan(tel.det_a) && same(tel.qddot_r[0], 0.0) && tel.health.steps == 1ul &&
              tel.health.input_faults == 1ul,
          "its telemetry has no law output and counts one step, one input fault");
    end();
}

static void test_null_pointers(void)
{
    ctl_params_t p;
    ctl_telemetry_t tel;
    double tau[FBM_NA], good[FBM_NA], q[FBM_NV], v[FBM_NV], q0_bad[FBM_NV];
    const char *what = NULL;
    traj_t traj;
    const double p0[3] = {0.0, 0.0, 0.0}, R0[9] = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
    double s = -1.0, sd = -1.0, sdd = -1.0;
    int i;
    good_params(&p);
    set_rest(q, v);
    check(ctl_init(NULL, Q_REST) == CTL_ERR_NULL, "ctl_init(NULL, q0): CTL_ERR_NULL");
    check(ctl_init(&p, NULL) == CTL_ERR_NULL, "ctl_init(params, NULL): CTL_ERR_NULL");
    for (i = 0; i < FBM_NV; ++i) {
        q0_bad[i] = Q_REST[i];
    }
    q0_bad[FBM_NV - 1] = INFINITY;
    check(ctl_init(&p, q0_bad) == CTL_ERR_PARAMS, "ctl_init with a non-finite q0: CTL_ERR_PARAMS");
    check(ctl_step(0.0, q, v, NULL, NULL, NULL) == CTL_ERR_NULL, "step with tau = NULL before init: CTL_ERR_NULL");
    check(ctl_params_check(NULL, &what) == CTL_ERR_PARAMS && what != NULL, "ctl_params_check(NULL): refused, with a reason");
    check(ctl_params_check(&p, NULL) == CTL_OK, "ctl_params_check without a reason pointer");
    ctl_params_default(NULL); /* must not crash */
    check(strcmp(ctl_status_name((ctl_status_t)99), "unknown status") == 0, "ctl_status_name of an unknown value");
    check(begin(&p, good), "init and a good step");
    check(ctl_step(p.dt, NULL, v, NULL, tau, NULL) == CTL_ERR_NULL && torque_equal(tau, good),
          "q = NULL: CTL_ERR_NULL, the last good torque held");
    check(ctl_step(2.0 * p.dt, q, NULL, NULL, tau, NULL) == CTL_ERR_NULL && torque_equal(tau, good),
          "v = NULL: CTL_ERR_NULL, the last good torque held");
    check(ctl_step(3.0 * p.dt, q, v, NULL, NULL, &tel) == CTL_ERR_NULL, "tau = NULL: CTL_ERR_NULL");
    check(computed(ctl_step(4.0 * p.dt, q, v, NULL, tau, NULL)) && torque_safe(tau),
          "vdot_b_meas = NULL and telemetry = NULL: computed (zeros assumed)");
    end();
    /* The library functions below the controller. */
    check(plant_fd(NULL, v, tau, v) == PLANT_ERR_NULL, "plant_fd with NULL: PLANT_ERR_NULL");
    check(plant_rk4(q, v, tau, 1e-3, NULL, NULL) == PLANT_ERR_NULL, "plant_rk4 with NULL limits: PLANT_ERR_NULL");
    traj_init(NULL, p0, R0, p0, 1.0, 1.0);
    traj_init(&traj, NULL, R0, p0, 1.0, 1.0);
    traj_replan(NULL, 0.0, 0.0, 0.0, 0.0, 1.0);
    traj_time_law(NULL, 0.0, &s, &sd, &sdd);
    traj_reference(NULL, 0.0, 0.0, 0.0, NULL);
    check(same(s, -1.0) && same(traj_project(NULL, p0), 0.0), "the trajectory functions ignore NULL");
}

/* ---------------------------------------------------------------------------------------- */
/* Non-finite and huge inputs, element by element.                                           */

enum { IN_T = 0, IN_Q = 1, IN_V = 2, IN_VDOT_B = 3 };
static const char *const IN_NAME[4] = {"t", "q", "v", "vdot_b_meas"};

/* One step with element `index` of input `which` set to x; then a good step. An accepted value
 * must give the law's own torque there (or, where the law has no finite output, CTL_ERR_OUTPUT
 * and the last good torque); the good step after it, the law's own torque. */
static void inject(int which, int index, double x, int expect_fault)
{
    static const double no_momentum[FBM_NMOM] = {0.0};
    ctl_params_t p;
    ctl_telemetry_t tel;
    double tau[FBM_NA], good[FBM_NA], want[FBM_NA], q[FBM_NV], v[FBM_NV], vdot_b[FBM_NB] = {0.0};
    double t = 1e-3;
    char what[200];
    ctl_status_t st, expected;
    good_params(&p);
    set_rest(q, v);
    if (!begin(&p, good)) {
        check(0, "init and a good step");
        return;
    }
    switch (which) {
    case IN_T: t = x; break;
    case IN_Q: q[index] = x; break;
    case IN_V: v[index] = x; break;
    default: vdot_b[index] = x; break;
    }
    st = ctl_step(t, q, v, vdot_b, tau, &tel);
    if (expect_fault) {
        (void)snprintf(what, sizeof what, "%s[%d] = %g: CTL_ERR_INPUT, input-fault flag, last good torque held",
                       IN_NAME[which], index, x);
        check(st == CTL_ERR_INPUT && (tel.health.flags & CTL_HEALTH_INPUT_FAULT) != 0u &&
                  (tel.health.flags & CTL_HEALTH_HOLDING) != 0u && tel.health.input_faults == 1ul &&
                  torque_equal(tau, good),
              what);
    } else {
        expected = expected_torque(&p, CTL_MODE_VS, t, Q_REST, q, v, vdot_b, no_momentum, 0.0, want);
        (void)snprintf(what, sizeof what, "%s[%d] = %g: accepted (no range for it): %s, the law's own torque there",
                       IN_NAME[which], index, x, ctl_status_name(st));
        check(st == expected && torque_equal(tau, expected == CTL_ERR_OUTPUT ? good : want), what);
    }
    set_rest(q, v);
    vdot_b[index < FBM_NB ? index : 0] = 0.0;
    st = ctl_step(2e-3, q, v, vdot_b, tau, &tel);
    expected = expected_torque(&p, CTL_MODE_VS, 2e-3, Q_REST, q, v, vdot_b, no_momentum, 0.0, want);
    (void)snprintf(what, sizeof what, "%s[%d] = %g: recovers on the next good step (%s), the law's own torque",
                   IN_NAME[which], index, x, ctl_status_name(st));
    check(computed(st) && st == expected && torque_equal(tau, want) &&
              (tel.health.flags & (CTL_HEALTH_INPUT_FAULT | CTL_HEALTH_OUTPUT_FAULT | CTL_HEALTH_HOLDING)) == 0u,
          what);
    end();
}

static void test_non_finite_inputs(void)
{
    const double bad[3] = {NAN, INFINITY, -INFINITY};
    int b, i;
    for (b = 0; b < 3; ++b) {
        inject(IN_T, 0, bad[b], 1);
        for (i = 0; i < FBM_NV; ++i) {
            inject(IN_Q, i, bad[b], 1);
            inject(IN_V, i, bad[b], 1);
        }
        for (i = 0; i < FBM_NB; ++i) {
            inject(IN_VDOT_B, i, bad[b], 1);
        }
    }
}

static void test_huge_inputs(void)
{
    const double huge[3] = {1e300, -1e300, DBL_MAX};
    int b, i;
    for (b = 0; b < 3; ++b) {
        /* a time far ahead (more than CTL_MAX_TIME_GAP periods) or before the last one */
        inject(IN_T, 0, huge[b], 1);
        for (i = 0; i < FBM_NV; ++i) {
            /* flexible coordinates and every rate have a range; arm angles do not */
            inject(IN_Q, i, huge[b], i < FBM_NB);
            inject(IN_V, i, huge[b], 1);
        }
        for (i = 0; i < FBM_NB; ++i) {
            inject(IN_VDOT_B, i, huge[b], 0);
        }
    }
}

static void test_time(void)
{
    ctl_params_t p;
    double tau[FBM_NA], good[FBM_NA], q[FBM_NV], v[FBM_NV];
    good_params(&p);
    set_rest(q, v);
    check(ctl_init(&p, Q_REST) == CTL_OK, "init");
    check(ctl_step(-p.dt, q, v, NULL, tau, NULL) == CTL_ERR_INPUT && torque_zero(tau),
          "a time before the start (t < 0): CTL_ERR_INPUT");
    check(ctl_step((double)(CTL_MAX_TIME_GAP + 1) * p.dt, q, v, NULL, tau, NULL) == CTL_ERR_INPUT,
          "a first time more than CTL_MAX_TIME_GAP periods after the start: CTL_ERR_INPUT");
    check(computed(ctl_step(0.5 * p.dt, q, v, NULL, good, NULL)), "a good first time is accepted");
    check(ctl_step(0.25 * p.dt, q, v, NULL, tau, NULL) == CTL_ERR_INPUT && torque_equal(tau, good),
          "time going backwards: CTL_ERR_INPUT, last good torque held");
    check(computed(ctl_step(0.5 * p.dt, q, v, NULL, tau, NULL)), "the same time again is accepted (not decreasing)");
    check(ctl_step(0.5 * p.dt + (double)(CTL_MAX_TIME_GAP + 1) * p.dt, q, v, NULL, tau, NULL) == CTL_ERR_INPUT,
          "a jump of more than CTL_MAX_TIME_GAP periods: CTL_ERR_INPUT");
    check(computed(ctl_step(1.5 * p.dt, q, v, NULL, tau, NULL)), "the time base before the jump is kept: recovers");
    check(computed(ctl_step(1.5 * p.dt + (double)(CTL_MAX_TIME_GAP - 1) * p.dt, q, v, NULL, tau, NULL)),
          "a jump of CTL_MAX_TIME_GAP - 1 periods is accepted");
    end();
}

/* ---------------------------------------------------------------------------------------- */
/* Singularities.                                                                            */

static genfn_work_mem_t g_test_work;

static double det_a(const double q[FBM_NV])
{
    static const genfn_t DET = GENFN(detA);
    const double *in[1];
    double *out[1];
    double d = NAN;
    in[0] = q;
    out[0] = &d;
    if (genfn_check(&DET) != GENFN_OK || genfn_call(&DET, &g_test_work, in, 1, out, 1) != 0) {
        return NAN;
    }
    return d;
}

/* A configuration where det A = 0 to the last bit: along q_rest + s e_j (arm joint j), the
 * first sign change of det A on a grid of s in (0, pi], then bisection until the bracket is two
 * adjacent doubles; the end with the smaller |det A|. Returns 0 when no sign change is found. */
static int dynamic_singularity(double q[FBM_NV], double *det_found, double *det_rest)
{
    enum { GRID = 64 };
    int j, k, it;
    *det_rest = det_a(Q_REST);
    for (j = FBM_NB; j < FBM_NV; ++j) {
        double lo = 0.0, d_lo = *det_rest;
        for (k = 1; k <= GRID; ++k) {
            double hi = 3.141592653589793 * (double)k / (double)GRID, d_hi;
            for (it = 0; it < FBM_NV; ++it) {
                q[it] = Q_REST[it];
            }
            q[j] = Q_REST[j] + hi;
            d_hi = det_a(q);
            if (isfinite(d_lo) && isfinite(d_hi) && (d_lo < 0.0) != (d_hi < 0.0)) {
                for (it = 0; it < 200; ++it) {
                    const double mid = 0.5 * (lo + hi);
                    double d_mid;
                    if (!(mid > lo && mid < hi)) {
                        break;
                    }
                    q[j] = Q_REST[j] + mid;
                    d_mid = det_a(q);
                    if ((d_mid < 0.0) == (d_lo < 0.0)) {
                        lo = mid;
                        d_lo = d_mid;
                    } else {
                        hi = mid;
                        d_hi = d_mid;
                    }
                }
                q[j] = Q_REST[j] + (fabs(d_lo) < fabs(d_hi) ? lo : hi);
                *det_found = det_a(q);
                return 1;
            }
            lo = hi;
            d_lo = d_hi;
        }
    }
    return 0;
}

/* The controller at configuration qs (base velocity vb), in `mode` from the second step on;
 * then back at rest. A computed torque must be the law's own there (expected_torque), with its
 * status; where the law's output is not finite, CTL_ERR_OUTPUT and the last good torque held,
 * which is accepted only when `may_fail` (a law that does not exist at that point). */
static void step_at(const double qs[FBM_NV], double vb, int mode, int may_fail, const char *where)
{
    ctl_params_t p;
    ctl_telemetry_t tel;
    double tau[FBM_NA], good[FBM_NA], want[FBM_NA], q[FBM_NV], v[FBM_NV];
    char what[240];
    ctl_status_t st, expected;
    int i;
    static const char *const MODE[3] = {"VS", "VS off", "MC"};
    good_params(&p);
    p.inside_mode = mode;
    p.enter = mode == CTL_MODE_VS ? CTL_ENTER_NEVER : CTL_ENTER_TIME; /* t_in = 0: from step 2 */
    if (!begin(&p, good)) {
        check(0, "init and a good step");
        return;
    }
    set_rest(q, v);
    for (i = 0; i < FBM_NV; ++i) {
        q[i] = qs[i];
    }
    for (i = 0; i < FBM_NB; ++i) {
        v[i] = vb;
    }
    st = ctl_step(p.dt, q, v, NULL, tau, &tel);
    expected = expected_torque(&p, mode, p.dt, Q_REST, q, v, NULL, tel.mom_hold, tel.kl, want);
    if (expected == CTL_ERR_OUTPUT) {
        (void)snprintf(what, sizeof what, "%s, %s, base rate %g: the law has no finite output there: %s, "
                       "the last good torque held (det A = %.3g)", where, MODE[mode], vb, ctl_status_name(st), tel.det_a);
        check(may_fail && tel.mode == mode && st == CTL_ERR_OUTPUT && torque_equal(tau, good) &&
                  (tel.health.flags & CTL_HEALTH_OUTPUT_FAULT) != 0u,
              what);
    } else {
        (void)snprintf(what, sizeof what, "%s, %s, base rate %g: %s, the law's own torque (det A = %.3g)", where,
                       MODE[mode], vb, ctl_status_name(st), tel.det_a);
        check(tel.mode == mode && st == expected && torque_equal(tau, want), what);
    }
    set_rest(q, v);
    st = ctl_step(2.0 * p.dt, q, v, NULL, tau, &tel);
    expected = expected_torque(&p, mode, 2.0 * p.dt, Q_REST, q, v, NULL, tel.mom_hold, tel.kl, want);
    (void)snprintf(what, sizeof what, "%s, %s: back at rest, the law's own torque again (%s)", where, MODE[mode],
                   ctl_status_name(st));
    check(computed(st) && st == expected && torque_equal(tau, want), what);
    end();
}

static void test_dynamic_singularity(void)
{
    double q[FBM_NV], d = NAN, d_rest = NAN;
    char what[160];
    int mode;
    const int found = dynamic_singularity(q, &d, &d_rest);
    (void)snprintf(what, sizeof what, "a configuration with det A = 0 found by bisection (det A = %.3g, %.3g at rest)",
                   d, d_rest);
    check(found && fabs(d) <= 1e-12 * fabs(d_rest), what);
    if (!found) {
        return;
    }
    /* det A = 0 with J_e of full rank: only VS, which inverts H_bm P_Je, may have no output; VS
     * off (J_e^+ alone) and MC (the stacked [J_e; H_mom], which keeps its rank there) exist */
    for (mode = CTL_MODE_VS; mode <= CTL_MODE_MC; ++mode) {
        step_at(q, 0.0, mode, mode == CTL_MODE_VS, "at the dynamic singularity");
        step_at(q, 0.01, mode, mode == CTL_MODE_VS, "at the dynamic singularity");
    }
}

/* det(J J^T) / prod diag(J J^T) of the m x n task Jacobian: 1 for orthogonal rows, 0 exactly
 * when J loses rank (Hadamard's inequality). Gaussian elimination with partial pivoting. */
static double je_rank_measure(const double q[FBM_NV])
{
    static const genfn_t JE = GENFN(Je);
    enum { M = FBM_NT, N = FBM_NA };
    double J[M * N] = {0.0}, G[M][M], det = 1.0, diag = 1.0;
    const double *in[1];
    double *out[1];
    int r, c, k;
    in[0] = q;
    out[0] = J;
    if (genfn_check(&JE) != GENFN_OK || genfn_call(&JE, &g_test_work, in, 1, out, 1) != 0) {
        return NAN;
    }
    for (r = 0; r < M; ++r) {           /* G = J J^T, J column-major (M x N) */
        for (c = 0; c < M; ++c) {
            G[r][c] = 0.0;
            for (k = 0; k < N; ++k) {
                G[r][c] += J[k * M + r] * J[k * M + c];
            }
        }
        diag *= G[r][r];
    }
    for (k = 0; k < M; ++k) {
        int piv = k;
        for (r = k + 1; r < M; ++r) {
            if (fabs(G[r][k]) > fabs(G[piv][k])) {
                piv = r;
            }
        }
        if (piv != k) {
            for (c = 0; c < M; ++c) {
                const double tmp = G[k][c];
                G[k][c] = G[piv][c];
                G[piv][c] = tmp;
            }
            det = -det;
        }
        det *= G[k][k];
        if (!(fabs(G[k][k]) > 0.0)) {
            return 0.0;
        }
        for (r = k + 1; r < M; ++r) {
            const double f = G[r][k] / G[k][k];
            for (c = k; c < M; ++c) {
                G[r][c] -= f * G[k][c];
            }
        }
    }
    return fabs(det) / diag;
}

static void test_kinematic_singularity(void)
{
    static const double Q_KIN[FBM_NV] = FAULT_Q_KIN_SINGULAR;
    char what[160];
    const double at_rest = je_rank_measure(Q_REST), at_kin = je_rank_measure(Q_KIN);
    int mode;
    (void)snprintf(what, sizeof what, "J_e loses rank at the configuration (det(J J^T)/prod diag = %.3g, %.3g at rest)",
                   at_kin, at_rest);
    check(at_kin <= 1e-12 && at_rest >= 1e-6, what);
    for (mode = CTL_MODE_VS; mode <= CTL_MODE_MC; ++mode) { /* J_e loses rank: any law may fail */
        step_at(Q_KIN, 0.0, mode, 1, "at the kinematic singularity");
        step_at(Q_KIN, 0.01, mode, 1, "at the kinematic singularity");
    }
}

/* ---------------------------------------------------------------------------------------- */
/* Commands beyond the limits.                                                               */

static void test_saturation(void)
{
    static const double no_momentum[FBM_NMOM] = {0.0};
    ctl_params_t p;
    ctl_telemetry_t tel;
    double tau[FBM_NA], want[FBM_NA], q[FBM_NV], v[FBM_NV];
    ctl_status_t st;
    int i, at_limit = 0;
    good_params(&p);
    for (i = 0; i < 6; ++i) {
        p.kp[i] = 1e6;
        p.kd[i] = 1e3;
    }
    check(ctl_init(&p, Q_REST) == CTL_OK, "init with stiff gains");
    set_rest(q, v);
    for (i = FBM_NB; i < FBM_NV; ++i) {
        q[i] += 0.2; /* far from the reference */
    }
    st = ctl_step(0.0, q, v, NULL, tau, &tel);
    for (i = 0; i < FBM_NA; ++i) {
        at_limit |= same(fabs(tau[i]), LIMIT[i]);
    }
    check(st == CTL_SATURATED && expected_torque(&p, CTL_MODE_VS, 0.0, Q_REST, q, v, NULL, no_momentum, 0.0, want) ==
              CTL_SATURATED && torque_equal(tau, want) && at_limit &&
              (tel.health.flags & CTL_HEALTH_SATURATED) != 0u && tel.health.saturations == 1ul,
          "a command beyond the limits: CTL_SATURATED, flag and counter, the law's torque clamped, one at the limit");
    set_rest(q, v);
    st = ctl_step(p.dt, q, v, NULL, tau, &tel);
    check(st == CTL_OK && expected_torque(&p, CTL_MODE_VS, p.dt, Q_REST, q, v, NULL, no_momentum, 0.0, want) == CTL_OK &&
              torque_equal(tau, want) && (tel.health.flags & CTL_HEALTH_SATURATED) == 0u,
          "back on the reference: CTL_OK, the law's own torque, the saturation flag cleared");
    end();
    /* A finite gain so large that the law overflows. */
    good_params(&p);
    for (i = 0; i < 6; ++i) {
        p.kp[i] = 1e308;
    }
    check(ctl_init(&p, Q_REST) == CTL_OK, "init with kp = 1e308 (finite: the table accepts it)");
    set_rest(q, v);
    q[FBM_NV - 1] += 0.5;
    st = ctl_step(0.0, q, v, NULL, tau, &tel);
    check(st == expected_torque(&p, CTL_MODE_VS, 0.0, Q_REST, q, v, NULL, no_momentum, 0.0, want) &&
              (st == CTL_SATURATED || st == CTL_ERR_OUTPUT) && torque_safe(tau) &&
              (st == CTL_ERR_OUTPUT ? torque_zero(tau) : torque_equal(tau, want)),
          "kp = 1e308 far from the reference: the law's clamped torque, or an output fault and zero torque "
          "(no good one to hold yet)");
    end();
}

/* ---------------------------------------------------------------------------------------- */
/* Sensors dropped or frozen.                                                                */

/* v dropped (NaN) for `n` steps: held for max_hold_steps, then zero; recovery after. */
static void dropped(int n, int max_hold)
{
    ctl_params_t p;
    ctl_telemetry_t tel;
    double tau[FBM_NA], good[FBM_NA], q[FBM_NV], v[FBM_NV];
    char what[200];
    int k, ok_status = 1, ok_torque = 1;
    ctl_status_t st;
    good_params(&p);
    p.max_hold_steps = max_hold;
    set_rest(q, v);
    if (!begin(&p, good)) {
        check(0, "init and a good step");
        return;
    }
    for (k = 1; k <= n; ++k) {
        v[FBM_NV - 1] = NAN;
        st = ctl_step((double)k * p.dt, q, v, NULL, tau, &tel);
        ok_status = ok_status && st == CTL_ERR_INPUT;
        if (k <= max_hold) {
            ok_torque = ok_torque && torque_equal(tau, good) && (tel.health.flags & CTL_HEALTH_HOLDING) != 0u;
        } else {
            ok_torque = ok_torque && torque_zero(tau) && (tel.health.flags & CTL_HEALTH_ZERO_TORQUE) != 0u;
        }
    }
    (void)snprintf(what, sizeof what, "v dropped for %d steps (max_hold_steps %d): CTL_ERR_INPUT at each", n, max_hold);
    check(ok_status && tel.health.input_faults == (unsigned long)n, what);
    (void)snprintf(what, sizeof what,
                   "v dropped for %d steps (max_hold_steps %d): last good torque held %d steps, then zero", n,
                   max_hold, n < max_hold ? n : max_hold);
    check(ok_torque, what);
    v[FBM_NV - 1] = 0.0;
    st = ctl_step((double)(n + 1) * p.dt, q, v, NULL, tau, &tel);
    (void)snprintf(what, sizeof what, "v back after %d steps: computed again, flags cleared (%s)", n, ctl_status_name(st));
    check(computed(st) && torque_safe(tau) && (tel.health.flags & ~CTL_HEALTH_INSIDE) == 0u, what);
    /* the hold budget is renewed by the good step */
    v[FBM_NV - 1] = NAN;
    st = ctl_step((double)(n + 2) * p.dt, q, v, NULL, good, &tel);
    check(st == CTL_ERR_INPUT && (max_hold == 0 || (tel.health.flags & CTL_HEALTH_HOLDING) != 0u),
          "  a new fault holds again after recovery");
    end();
}

/* Closed loop with the plant: the arm starts off the reference (so the controller works);
 * v frozen at its last value or dropped for `n` steps from step FROM. Every step must give its
 * documented status and a limited torque, the plant must not break down; the trajectory of
 * q goes to `traj`. */
/* 3 s: the sampled loop leaves some of the base mode, which decays at (d_b + K_vs) / 2 M_b, in the tip */
enum { LOOP_STEPS = 3000, LOOP_FROM = 50 };
typedef enum { SENSOR_GOOD = 0, SENSOR_FROZEN = 1, SENSOR_DROPPED = 2 } sensor_fault_t;

static int closed_loop(sensor_fault_t fault, int n, double traj[LOOP_STEPS][FBM_NV], int *statuses_ok)
{
    ctl_params_t p;
    plant_limits_t lim;
    double tau[FBM_NA], q[FBM_NV], v[FBM_NV], v_meas[FBM_NV], v_frozen[FBM_NV];
    int k, i, ok = 1;
    good_params(&p);
    lim.max_deflection = 0.5;
    lim.max_rate = 10.0;
    set_rest(q, v);
    if (ctl_init(&p, Q_REST) != CTL_OK || plant_init() != PLANT_OK) {
        return 0;
    }
    q[FBM_NV - 1] += 0.01; /* 10 mrad off the reference at the last joint */
    for (k = 0; k < LOOP_STEPS; ++k) {
        const int faulty = fault != SENSOR_GOOD && k >= LOOP_FROM && k < LOOP_FROM + n;
        ctl_status_t st;
        plant_status_t ps;
        for (i = 0; i < FBM_NV; ++i) {
            if (k == LOOP_FROM) {
                v_frozen[i] = v[i];
            }
            v_meas[i] = !faulty ? v[i] : (fault == SENSOR_FROZEN ? v_frozen[i] : (double)NAN);
        }
        st = ctl_step((double)k * p.dt, q, v_meas, NULL, tau, NULL);
        if (fault == SENSOR_DROPPED && faulty) {
            ok = ok && st == CTL_ERR_INPUT;
        } else {
            ok = ok && computed(st); /* a frozen value is plausible: it is not detected */
        }
        ok = ok && torque_safe(tau);
        ps = plant_rk4(q, v, tau, p.dt, &lim, NULL);
        if (ps != PLANT_OK) {
            (void)ctl_terminate();
            return 0;
        }
        for (i = 0; i < FBM_NV; ++i) {
            traj[k][i] = q[i];
        }
    }
    *statuses_ok = ok;
    return ctl_terminate() == CTL_OK;
}

/* |tip(qa) - tip(qb)|: both runs track the same reference, so the tip (not the
 * joints, whose self-motion in the null space is free) must come back. */
static double tip_deviation(const double qa[FBM_NV], const double qb[FBM_NV])
{
    static const genfn_t TIP = GENFN(tip);
    double pa[3], pb[3], R[9], d2 = 0.0;
    const double *in[1];
    double *out[2];
    int i;
    out[0] = pa;
    out[1] = R;
    in[0] = qa;
    if (genfn_call(&TIP, &g_test_work, in, 1, out, 2) != 0) {
        return NAN;
    }
    out[0] = pb;
    in[0] = qb;
    if (genfn_call(&TIP, &g_test_work, in, 1, out, 2) != 0) {
        return NAN;
    }
    for (i = 0; i < 3; ++i) {
        d2 += (pa[i] - pb[i]) * (pa[i] - pb[i]);
    }
    return sqrt(d2);
}

static void test_sensor_faults(void)
{
    static double nominal[LOOP_STEPS][FBM_NV], faulty[LOOP_STEPS][FBM_NV];
    static const char *const NAME[3] = {"good", "frozen", "dropped"};
    int ok_nom = 0, f, k;
    dropped(5, 10);
    dropped(15, 10);
    dropped(3, 0);
    check(closed_loop(SENSOR_GOOD, 0, nominal, &ok_nom) && ok_nom, "closed loop with the plant, no fault: no breakdown");
    for (f = SENSOR_FROZEN; f <= SENSOR_DROPPED; ++f) {
        const int lengths[2] = {5, 20};
        int l;
        for (l = 0; l < 2; ++l) {
            char what[240];
            double peak = 0.0, last;
            int ok = 0;
            const int run = closed_loop((sensor_fault_t)f, lengths[l], faulty, &ok);
            for (k = 0; k < LOOP_STEPS; ++k) {
                peak = fmax(peak, tip_deviation(faulty[k], nominal[k]));
            }
            last = tip_deviation(faulty[LOOP_STEPS - 1], nominal[LOOP_STEPS - 1]);
            (void)snprintf(what, sizeof what,
                           "closed loop, v %s for %d steps: documented statuses, no breakdown; the tip "
                           "returns to the fault-free run (%.2g m apart at most, %.2g m at the end)",
                           NAME[f], lengths[l], peak, last);
            check(run && ok && peak > 0.0 && last <= 0.01 * peak, what);
        }
    }
}

#endif /* FAULTS_SMALL_WORK */

int main(void)
{
#ifdef FAULTS_SMALL_WORK
    test_small_work();
#else
    test_call_order();
    test_null_pointers();
    test_non_finite_inputs();
    test_huge_inputs();
    test_time();
    test_dynamic_singularity();
    test_kinematic_singularity();
    test_saturation();
    test_sensor_faults();
#endif
    return check_summary();
}
