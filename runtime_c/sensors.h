/* The SIL's sensor and actuator models (host side, not the flight controller): what the
 * controller measures and what the joints apply, between the plant and ctl_step.
 *
 *   measured q_b  = quantise(q_b + noise, base_quantum), delayed by base_delay whole steps
 *   measured v_b  = quantise(v_b + noise, base_rate_quantum), delayed with q_b
 *   measured qdot = quantise(qdot + noise, rate_quantum)
 *   applied tau_i = clamp(quantise(tau_i, torque_quantum L_i) + torque_bias_i L_i, -L_i, L_i)
 *
 * with L_i the torque limit of joint i (FBM_TORQUE_LIMIT), the noise zero-mean Gaussian with the
 * given standard deviations, drawn from one seeded xoshiro256** stream (seeded by splitmix64) in
 * a fixed order, so the same seed gives the same run bit for bit. A quantum, a deviation, the
 * delay or the bias of 0 turns that part off (the measurement is then the state itself, and
 * nothing is drawn); all zero is the SIL without sensor models. The joint positions are measured
 * exactly. No heap; the state is static (one run at a time). */
#ifndef SENSORS_H
#define SENSORS_H

#include "fbm_model.h"

/* The longest delay of the base measurement (steps): the top of FBM_RANGE_SENSOR_BASE_DELAY. */
#define SENSOR_MAX_DELAY FBM_RANGE_SENSOR_BASE_DELAY_HI

typedef struct {
    int seed;                            /* seed of the noise, FBM_RANGE_SENSOR_SEED */
    double base_quantum;                 /* m or rad, resolution of q_b (0: none) */
    double base_noise;                   /* m or rad, standard deviation of the noise on q_b */
    double base_rate_quantum;            /* m/s or rad/s, resolution of v_b */
    double base_rate_noise;              /* m/s or rad/s, standard deviation on v_b */
    double rate_quantum;                 /* rad/s or m/s, resolution of the joint rates */
    double rate_noise;                   /* standard deviation on the joint rates */
    int base_delay;                      /* whole steps the base measurement lags, [0, SENSOR_MAX_DELAY] */
    double torque_quantum;               /* resolution of the applied torque, times each limit */
    double torque_bias[FBM_NA];          /* offset of the applied torque, times each limit */
} sensor_params_t;

/* Reset the stream to the seed and empty the delay line; p is copied. */
void sensors_init(const sensor_params_t *p);

/* What the controller measures of the state (q, v: the plant's, FBM_NV each). */
void sensors_measure(const double q[FBM_NV], const double v[FBM_NV], double q_meas[FBM_NV],
                     double v_meas[FBM_NV]);

/* The torque the joints apply for the commanded tau (FBM_NA each). */
void sensors_actuate(const double tau[FBM_NA], double applied[FBM_NA]);

#endif /* SENSORS_H */
