/* The plant's RK4 (plant.c) against closed forms: linked with the test double of the generated
 * functions (model_double.h), whose fd is a set of independent damped oscillators
 *   qddot_i = -w2_i (q_i - q_rest_i) - c_i qdot_i + u_i      (u_i = tau for the actuated ones).
 * - One step is exactly the fourth-order Taylor polynomial of the flow (RK4 on a linear system).
 * - Over many steps the undamped oscillator lags its closed-form solution by the known phase
 *   error of RK4, (w h)^5 / 120 per step: the error is fourth order in h.
 * - The acceleration returned is fd at the start of the step; breakdown is classified.
 * Prints one line per check and "N passed, M failed"; exit status 0 when all pass. */
#include <math.h>
#include <stdio.h>

#include "check.h"
#include "model_double.h"
#include "plant.h"

static const double Q_REST[FBM_NV] = FBM_Q_REST;

static void set_oscillators(void)
{
    int i;
    for (i = 0; i < FBM_NV; ++i) {
        g_double_w2[i] = (double)((i % 4 + 1) * (i % 4 + 1)); /* w = 1, 2, 3, 4, 1, ... rad/s */
        g_double_c[i] = i % 2 == 0 ? 0.0 : 0.3;
    }
}

/* The input u_i of oscillator i. */
static double forcing(int i, const double tau[FBM_NA])
{
    return i >= FBM_NB ? tau[i - FBM_NB] : 0.0;
}

/* One RK4 step of x' = A x + b (A = [[0, 1], [-w2, -c]], b = [0, w2 q_rest + u]) in closed form:
 * x1 = x0 + h (I + hA/2 + h^2 A^2/6 + h^3 A^3/24) (A x0 + b). */
static void taylor_step(double w2, double c, double b2, double h, double *q, double *v)
{
    const double A[2][2] = {{0.0, 1.0}, {-w2, -c}};
    double term[2] = {*v, -w2 * *q - c * *v + b2}, sum[2];
    const double factor[4] = {1.0, 0.5, 1.0 / 3.0, 0.25}; /* h^k A^k / (k + 1)!, recursively */
    int k;
    sum[0] = term[0];
    sum[1] = term[1];
    for (k = 1; k < 4; ++k) {
        const double next0 = h * factor[k] * (A[0][0] * term[0] + A[0][1] * term[1]);
        const double next1 = h * factor[k] * (A[1][0] * term[0] + A[1][1] * term[1]);
        term[0] = next0;
        term[1] = next1;
        sum[0] += term[0];
        sum[1] += term[1];
    }
    *q += h * sum[0];
    *v += h * sum[1];
}

static void test_one_step_is_the_taylor_polynomial(void)
{
    const plant_limits_t lim = {10.0, 100.0};
    double q[FBM_NV], v[FBM_NV], vdot[FBM_NV], tau[FBM_NA], worst = 0.0, worst_acc = 0.0;
    const double h = 0.05;
    char what[160];
    int i;
    for (i = 0; i < FBM_NA; ++i) {
        tau[i] = 0.3 - 0.1 * (double)i;
    }
    for (i = 0; i < FBM_NV; ++i) {
        q[i] = Q_REST[i] + 0.1 * (double)(i + 1);
        v[i] = 0.2 - 0.05 * (double)i;
    }
    check(plant_rk4(q, v, tau, h, &lim, vdot) == PLANT_OK, "one step of the oscillators: PLANT_OK");
    for (i = 0; i < FBM_NV; ++i) {
        double qe = Q_REST[i] + 0.1 * (double)(i + 1), ve = 0.2 - 0.05 * (double)i;
        const double a0 = -g_double_w2[i] * (qe - Q_REST[i]) - g_double_c[i] * ve + forcing(i, tau);
        worst_acc = fmax(worst_acc, fabs(vdot[i] - a0) / (fabs(a0) + 1.0));
        taylor_step(g_double_w2[i], g_double_c[i], g_double_w2[i] * Q_REST[i] + forcing(i, tau), h, &qe, &ve);
        worst = fmax(worst, fmax(fabs(q[i] - qe) / (fabs(qe) + 1.0), fabs(v[i] - ve) / (fabs(ve) + 1.0)));
    }
    (void)snprintf(what, sizeof what, "one step equals the fourth-order Taylor polynomial of the flow (%.2g)", worst);
    check(worst <= 1e-14, what);
    (void)snprintf(what, sizeof what, "the acceleration returned is fd at the start of the step (%.2g)", worst_acc);
    check(worst_acc <= 1e-15, what);
}

/* |error| in the phase plane (q, v / w) of the undamped oscillator 0 after time T with step h,
 * from q = q_rest + 1, v = 0 (closed form: q_rest + cos(w t)). */
static double phase_plane_error(double T, double h)
{
    const plant_limits_t lim = {10.0, 100.0};
    const double w = sqrt(g_double_w2[0]);
    double q[FBM_NV], v[FBM_NV], tau[FBM_NA] = {0.0};
    const long n = lround(T / h);
    long k;
    int i;
    for (i = 0; i < FBM_NV; ++i) {
        q[i] = Q_REST[i];
        v[i] = 0.0;
    }
    q[0] += 1.0;
    for (k = 0; k < n; ++k) {
        if (plant_rk4(q, v, tau, h, &lim, NULL) != PLANT_OK) {
            return NAN;
        }
    }
    return hypot(q[0] - Q_REST[0] - cos(w * T), (v[0] + w * sin(w * T)) / w);
}

static void test_fourth_order_error(void)
{
    const double T = 10.0, w = sqrt(g_double_w2[0]);
    const double h[3] = {0.04, 0.02, 0.01};
    double e[3];
    char what[200];
    int j;
    for (j = 0; j < 3; ++j) {
        /* the phase lags by (w h)^5 / 120 per step: w T (w h)^4 / 120 at T, on a unit circle */
        const double predicted = w * T * pow(w * h[j], 4.0) / 120.0;
        e[j] = phase_plane_error(T, h[j]);
        (void)snprintf(what, sizeof what, "undamped oscillator, h = %g: error %.4g, RK4's phase lag predicts %.4g",
                       h[j], e[j], predicted);
        check(fabs(e[j] / predicted - 1.0) <= 0.01, what);
    }
    for (j = 0; j < 2; ++j) {
        (void)snprintf(what, sizeof what, "halving h from %g divides the error by %.3f (2^4 = 16)", h[j], e[j] / e[j + 1]);
        check(fabs(e[j] / e[j + 1] - 16.0) <= 0.1, what);
    }
}

static void test_breakdown_is_classified(void)
{
    const plant_limits_t lim = {0.5, 2.0};
    double q[FBM_NV], v[FBM_NV], tau[FBM_NA] = {0.0};
    int i;
    for (i = 0; i < FBM_NV; ++i) {
        q[i] = Q_REST[i];
        v[i] = 0.0;
    }
    check(plant_rk4(q, v, tau, 1e-3, &lim, NULL) == PLANT_OK, "at rest: PLANT_OK");
    v[FBM_NB - 1] = 1.9; /* a base coordinate moving out, 1 mm from its bound */
    q[FBM_NB - 1] = Q_REST[FBM_NB - 1] + 0.499;
    check(plant_rk4(q, v, tau, 1e-3, &lim, NULL) == PLANT_DEFLECTION && q[FBM_NB - 1] - Q_REST[FBM_NB - 1] > 0.5,
          "a base deflection past its bound after the step: PLANT_DEFLECTION");
    q[FBM_NB - 1] = Q_REST[FBM_NB - 1];
    v[FBM_NB - 1] = 0.0;
    tau[FBM_NA - 1] = 1e4; /* the last joint accelerated past the rate bound within the step */
    check(plant_rk4(q, v, tau, 1e-3, &lim, NULL) == PLANT_RATE && fabs(v[FBM_NV - 1]) > 2.0,
          "a rate past its bound after the step: PLANT_RATE");
    tau[FBM_NA - 1] = NAN;
    check(plant_rk4(q, v, tau, 1e-3, &lim, NULL) == PLANT_NONFINITE, "a non-finite torque: PLANT_NONFINITE");
}

int main(void)
{
    check(plant_init() == PLANT_OK, "plant_init accepts the double's fd");
    set_oscillators();
    test_one_step_is_the_taylor_polynomial();
    test_fourth_order_error();
    test_breakdown_is_classified();
    return check_summary();
}
