/* The SIL's sensor and actuator models: see sensors.h. */
#include <math.h>
#include <stdint.h>
#include <stddef.h>

#include "sensors.h"

static const double TORQUE_LIMIT[FBM_NA] = FBM_TORQUE_LIMIT;

typedef struct {
    double q_b[FBM_NB];
    double v_b[FBM_NB];
} base_sample_t;

static struct {
    sensor_params_t p;
    uint64_t s[4];                       /* xoshiro256** state */
    int has_spare;                       /* Box-Muller gives two deviates; the second is kept */
    double spare;
    base_sample_t line[SENSOR_MAX_DELAY + 1]; /* the delay line, a ring */
    int head;                            /* where the newest sample goes */
    unsigned long count;                 /* samples taken since sensors_init */
} g_sen;

static uint64_t splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9E3779B97F4A7C15u);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9u;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBu;
    return z ^ (z >> 31);
}

static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

/* xoshiro256** (Blackman and Vigna), one 64-bit output. */
static uint64_t next_u64(void)
{
    uint64_t *s = g_sen.s;
    const uint64_t result = rotl(s[1] * 5u, 7) * 9u;
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
}

/* Uniform in (0, 1]: the top 53 bits, plus one. */
static double uniform(void) { return ((double)(next_u64() >> 11) + 1.0) * 0x1.0p-53; }

/* A standard normal deviate (Box-Muller, both deviates used in turn). */
static double gaussian(void)
{
    double r, a;
    if (g_sen.has_spare) {
        g_sen.has_spare = 0;
        return g_sen.spare;
    }
    r = sqrt(-2.0 * log(uniform()));
    a = 6.283185307179586 * uniform();
    g_sen.spare = r * sin(a);
    g_sen.has_spare = 1;
    return r * cos(a);
}

static double quantise(double x, double quantum)
{
    return quantum > 0.0 ? quantum * floor(x / quantum + 0.5) : x;
}

static double sense(double x, double noise, double quantum)
{
    return quantise(noise > 0.0 ? x + noise * gaussian() : x, quantum);
}

void sensors_init(const sensor_params_t *p)
{
    uint64_t x;
    int i;
    g_sen.p = *p;
    if (g_sen.p.base_delay < 0 || g_sen.p.base_delay > SENSOR_MAX_DELAY) {
        g_sen.p.base_delay = 0;          /* params.c refuses such a file; never read outside */
    }
    x = (uint64_t)p->seed;
    for (i = 0; i < 4; ++i) {
        g_sen.s[i] = splitmix64(&x);
    }
    g_sen.has_spare = 0;
    g_sen.spare = 0.0;
    g_sen.head = 0;
    g_sen.count = 0ul;
}

void sensors_measure(const double q[FBM_NV], const double v[FBM_NV], double q_meas[FBM_NV],
                     double v_meas[FBM_NV])
{
    const sensor_params_t *p = &g_sen.p;
    const int size = SENSOR_MAX_DELAY + 1;
    base_sample_t *now = &g_sen.line[g_sen.head];
    const base_sample_t *out;
    int i, lag;
    for (i = 0; i < FBM_NB; ++i) {
        now->q_b[i] = sense(q[i], p->base_noise, p->base_quantum);
    }
    for (i = 0; i < FBM_NB; ++i) {
        now->v_b[i] = sense(v[i], p->base_rate_noise, p->base_rate_quantum);
    }
    /* Before base_delay samples exist, the oldest one stands for the missing ones. */
    lag = (unsigned long)p->base_delay < g_sen.count ? p->base_delay : (int)g_sen.count;
    out = &g_sen.line[(g_sen.head - lag + size) % size];
    for (i = 0; i < FBM_NB; ++i) {
        q_meas[i] = out->q_b[i];
        v_meas[i] = out->v_b[i];
    }
    for (i = FBM_NB; i < FBM_NV; ++i) {
        q_meas[i] = q[i];
        v_meas[i] = sense(v[i], p->rate_noise, p->rate_quantum);
    }
    g_sen.head = (g_sen.head + 1) % size;
    g_sen.count += 1ul;
}

void sensors_actuate(const double tau[FBM_NA], double applied[FBM_NA])
{
    const sensor_params_t *p = &g_sen.p;
    int i;
    for (i = 0; i < FBM_NA; ++i) {
        const double limit = TORQUE_LIMIT[i];
        double x = quantise(tau[i], p->torque_quantum * limit) + p->torque_bias[i] * limit;
        applied[i] = x > limit ? limit : (x < -limit ? -limit : x);
    }
}
