/* The SIL's sensor and actuator models (sensors.h): off means the state itself, bit for bit;
 * quantisation, the delay line, the torque's quantum, bias and clamp exactly as specified; the
 * noise zero-mean with the given deviation and a Gaussian tail, the same for the same seed.
 * Prints one line per check and "N passed, M failed"; exit status 0 when all pass. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "sensors.h"

static const double LIMIT[FBM_NA] = FBM_TORQUE_LIMIT;

static void off(sensor_params_t *p)
{
    memset(p, 0, sizeof *p);
}

static int eq(double a, double b) { return !(a < b) && !(a > b); }

static int same_bits(const double *a, const double *b, int n) { return memcmp(a, b, (size_t)n * sizeof *a) == 0; }

static void state(int step, double q[FBM_NV], double v[FBM_NV])
{
    int i;
    for (i = 0; i < FBM_NV; ++i) {
        q[i] = 0.001 * (double)(step + 1) + 0.1 * (double)i;
        v[i] = -0.002 * (double)(step + 1) + 0.3 * (double)i;
    }
}

static void test_off(void)
{
    sensor_params_t p;
    double q[FBM_NV], v[FBM_NV], qm[FBM_NV], vm[FBM_NV], tau[FBM_NA], applied[FBM_NA];
    int step, i, ok = 1;
    off(&p);
    p.seed = 7;
    sensors_init(&p);
    for (step = 0; step < 50; ++step) {
        state(step, q, v);
        sensors_measure(q, v, qm, vm);
        ok = ok && same_bits(q, qm, FBM_NV) && same_bits(v, vm, FBM_NV);
    }
    check(ok, "all off: the measurement is the state, bit for bit");
    for (i = 0; i < FBM_NA; ++i) tau[i] = 0.37 * LIMIT[i] * (i % 2 ? -1.0 : 1.0);
    sensors_actuate(tau, applied);
    check(same_bits(tau, applied, FBM_NA), "all off: the applied torque is the commanded one");
}

static void test_quantisation(void)
{
    sensor_params_t p;
    double q[FBM_NV], v[FBM_NV], qm[FBM_NV], vm[FBM_NV];
    int i, ok = 1;
    off(&p);
    p.base_quantum = 0.25;
    p.base_rate_quantum = 0.5;
    p.rate_quantum = 0.125;
    sensors_init(&p);
    for (i = 0; i < FBM_NV; ++i) {
        q[i] = 0.3 + (double)i;     /* q_b -> the nearest multiple of 0.25; q_m exact */
        v[i] = -0.7 - (double)i;    /* v_b -> nearest of 0.5; qdot -> nearest of 0.125 */
    }
    sensors_measure(q, v, qm, vm);
    for (i = 0; i < FBM_NB; ++i) {
        ok = ok && eq(qm[i], 0.25 * floor(q[i] / 0.25 + 0.5)) &&
             eq(vm[i], 0.5 * floor(v[i] / 0.5 + 0.5));
    }
    for (i = FBM_NB; i < FBM_NV; ++i) {
        ok = ok && eq(qm[i], q[i]) && eq(vm[i], 0.125 * floor(v[i] / 0.125 + 0.5));
    }
    check(ok, "quantisation: q_b, v_b and the joint rates to the nearest multiple, joint positions exact");
    check(eq(qm[0], 0.25) && eq(vm[0], -0.5), "quantisation: 0.3 -> 0.25 and -0.7 -> -0.5");
}

static void test_delay(void)
{
    enum { DELAY = 4, STEPS = 20 };
    sensor_params_t p;
    double q[STEPS][FBM_NV], v[STEPS][FBM_NV], qm[FBM_NV], vm[FBM_NV];
    int step, i, ok = 1;
    off(&p);
    p.base_delay = DELAY;
    sensors_init(&p);
    for (step = 0; step < STEPS; ++step) {
        int from = step < DELAY ? 0 : step - DELAY; /* the oldest sample stands for the missing ones */
        state(step, q[step], v[step]);
        sensors_measure(q[step], v[step], qm, vm);
        for (i = 0; i < FBM_NB; ++i) {
            ok = ok && eq(qm[i], q[from][i]) && eq(vm[i], v[from][i]);
        }
        for (i = FBM_NB; i < FBM_NV; ++i) {
            ok = ok && eq(qm[i], q[step][i]) && eq(vm[i], v[step][i]);
        }
    }
    check(ok, "delay: the base measurement is the one of DELAY steps before (the first before that), the arm's now");
    p.base_delay = SENSOR_MAX_DELAY;
    sensors_init(&p);
    for (step = 0; step < SENSOR_MAX_DELAY + 3; ++step) {
        double qs[FBM_NV], vs[FBM_NV];
        state(step, qs, vs);
        sensors_measure(qs, vs, qm, vm);
    }
    {
        double q2[FBM_NV], v2[FBM_NV];
        state(2, q2, v2);
        check(eq(qm[0], q2[0]), "delay: the longest delay (SENSOR_MAX_DELAY steps) wraps the ring right");
    }
}

static void test_torque(void)
{
    sensor_params_t p;
    double tau[FBM_NA], applied[FBM_NA];
    int i, ok = 1, clamp = 1;
    off(&p);
    p.torque_quantum = 1.0 / 64.0;
    for (i = 0; i < FBM_NA; ++i) {
        p.torque_bias[i] = i % 2 ? -0.03125 : 0.0625;
        tau[i] = 0.3 * LIMIT[i];
    }
    sensors_init(&p);
    sensors_actuate(tau, applied);
    for (i = 0; i < FBM_NA; ++i) {
        /* 0.3 L -> 19/64 L (0.296875), plus the bias */
        const double expected = (19.0 / 64.0 + p.torque_bias[i]) * LIMIT[i];
        ok = ok && fabs(applied[i] - expected) <= 1e-15 * LIMIT[i];
    }
    check(ok, "torque: quantised to torque_quantum times the limit, then the bias added");
    for (i = 0; i < FBM_NA; ++i) {
        tau[i] = (i % 2 ? -1.0 : 1.0) * LIMIT[i];
        p.torque_bias[i] = i % 2 ? -0.5 : 0.5;
    }
    sensors_init(&p);
    sensors_actuate(tau, applied);
    for (i = 0; i < FBM_NA; ++i) {
        clamp = clamp && eq(fabs(applied[i]), LIMIT[i]);
    }
    check(clamp, "torque: a bias past the limit is clamped to it");
}

/* n draws of the noise on q_b[0] (base_noise = 1, nothing else on). */
static void draws(int seed, int n, double *out)
{
    sensor_params_t p;
    double q[FBM_NV] = {0.0}, v[FBM_NV] = {0.0}, qm[FBM_NV], vm[FBM_NV];
    int i;
    off(&p);
    p.seed = seed;
    p.base_noise = 1.0;
    sensors_init(&p);
    for (i = 0; i < n; ++i) {
        sensors_measure(q, v, qm, vm);
        out[i] = qm[0];
    }
}

static void test_noise(void)
{
    enum { N = 200000 };
    static double x[N], y[N];
    double mean = 0.0, var = 0.0, m4 = 0.0;
    long beyond = 0;
    int i;
    draws(12345, N, x);
    for (i = 0; i < N; ++i) mean += x[i];
    mean /= N;
    for (i = 0; i < N; ++i) {
        const double d = x[i] - mean;
        var += d * d;
        m4 += d * d * d * d;
        beyond += fabs(x[i]) > 1.959963984540054;
    }
    var /= N - 1;
    m4 /= N;
    /* standard errors: mean 1/sqrt(N) = 0.0022, variance sqrt(2/N) = 0.0032, tail fraction
     * sqrt(0.05 0.95 / N) = 0.00049; kurtosis 3 within 0.05 (its error is about 0.011): 5 of each */
    check(fabs(mean) < 5.0 / sqrt((double)N), "noise: zero mean (within 5 standard errors)");
    check(fabs(var - 1.0) < 5.0 * sqrt(2.0 / N), "noise: unit variance (within 5 standard errors)");
    check(fabs((double)beyond / N - 0.05) < 5.0 * sqrt(0.05 * 0.95 / N), "noise: 5 % beyond 1.96 sigma (Gaussian tail)");
    check(fabs(m4 / (var * var) - 3.0) < 0.06, "noise: kurtosis 3 (Gaussian)");
    draws(12345, N, y);
    check(same_bits(x, y, N), "noise: the same seed gives the same draws, bit for bit");
    draws(12346, 1000, y);
    {
        int differ = 0;
        for (i = 0; i < 1000; ++i) differ += fabs(x[i] - y[i]) > 0.0;
        check(differ == 1000, "noise: another seed gives other draws");
    }
}

int main(void)
{
    test_off();
    test_quantisation();
    test_delay();
    test_torque();
    test_noise();
    return check_summary();
}
