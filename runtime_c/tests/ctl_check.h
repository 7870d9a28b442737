/* What the controller's C tests (test_ctl.c, test_faults.c) share: the check harness (check.h)
 * and what both need to judge a torque, down to the expected value of a computed one. Include
 * after ctl.h, in one translation unit per executable (linked with genfn.c and traj.c). */
#ifndef FBM_CTL_CHECK_H
#define FBM_CTL_CHECK_H

#include <math.h>
#include <string.h>

#include "check.h"
#include "genfn.h"
#include "traj.h"

static const double Q_REST[FBM_NV] = FBM_Q_REST;
static const double LIMIT[FBM_NA] = FBM_TORQUE_LIMIT;

/* Finite and within the limits. */
static inline int torque_safe(const double tau[FBM_NA])
{
    int i;
    for (i = 0; i < FBM_NA; ++i) {
        if (!isfinite(tau[i]) || fabs(tau[i]) > LIMIT[i]) {
            return 0;
        }
    }
    return 1;
}

static inline int torque_equal(const double a[FBM_NA], const double b[FBM_NA])
{
    return memcmp(a, b, sizeof(double) * FBM_NA) == 0;
}

static inline int all_finite_n(const double *x, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!isfinite(x[i])) {
            return 0;
        }
    }
    return 1;
}

/* The torque ctl_step must output at (t, q, v) before any re-plan or re-parameterisation, from
 * the definition: the generated law of `mode` called directly, with the reference of the nominal
 * time law from the tip at q0 (traj.h), the gains of the table in the layout FBM_GAIN_* (K_L =
 * kl), the held momentum mom_hold and the measured base acceleration vdot_b_meas (NULL: zeros),
 * then clamped to the limits.
 * Returns the status that implies: CTL_OK, CTL_SATURATED, or CTL_ERR_OUTPUT when an output of the
 * law is not finite (tau is then untouched). */
static inline ctl_status_t expected_torque(const ctl_params_t *p, int mode, double t,
                                           const double q0[FBM_NV], const double q[FBM_NV],
                                           const double v[FBM_NV], const double vdot_b_meas[FBM_NB],
                                           const double mom_hold[FBM_NMOM], double kl, double tau[FBM_NA])
{
#define CHECK_LAW_ITEM(m, term, name) GENFN(term),
    static const genfn_t LAWS[FBM_N_MODES] = {FBM_MODES(CHECK_LAW_ITEM)};
#undef CHECK_LAW_ITEM
    static const genfn_t TIP = GENFN(tip);
    static const double DIR[3] = FBM_PATH_DIRECTION;
    static genfn_work_mem_t work;
    static const double zeros[FBM_NB] = {0.0};
    double p0[3], R0[9], ref[FBM_NREF], gains[FBM_NGAIN], s, sd, sdd;
    double out_tau[FBM_NA] = {0.0}, qddot_r[FBM_NA] = {0.0}, vdot_b[FBM_NB] = {0.0};
    double law_det = NAN, margin = NAN, momentum[FBM_NMOM] = {0.0};
    const double *in[FBM_LAW_N_IN];
    double *res[FBM_LAW_N_OUT];
    double *tip_out[2];
    traj_t traj;
    int i, clamped = 0;
    in[0] = q0;
    tip_out[0] = p0;
    tip_out[1] = R0;
    if (genfn_call(&TIP, &work, in, 1, tip_out, 2) != 0) {
        return CTL_ERR_OUTPUT;
    }
    traj_init(&traj, p0, R0, DIR, FBM_PATH_LENGTH, p->duration);
    traj_time_law(&traj, t, &s, &sd, &sdd);
    traj_reference(&traj, s, sd, sdd, ref);
    /* the gains packed here from the layout, not by ctl.c: the expected value must not share the
     * code it checks */
    for (i = 0; i < 6; ++i) {
        gains[FBM_GAIN_KP + i] = p->kp[i];
        gains[FBM_GAIN_KD + i] = p->kd[i];
    }
    for (i = 0; i < FBM_NB; ++i) {
        gains[FBM_GAIN_KVS + i] = p->kvs[i];
    }
    for (i = 0; i < FBM_NMOM; ++i) {
        gains[FBM_GAIN_KMC + i] = p->kmc[i];
    }
    gains[FBM_GAIN_KL] = kl;
    in[FBM_LAW_IN_Q_ALL] = q;
    in[FBM_LAW_IN_V_ALL] = v;
    in[FBM_LAW_IN_REF] = ref;
    in[FBM_LAW_IN_MOM_HOLD] = mom_hold;
    in[FBM_LAW_IN_GAINS] = gains;
    in[FBM_LAW_IN_VDOT_B_MEAS] = vdot_b_meas != NULL ? vdot_b_meas : zeros;
    res[FBM_LAW_OUT_TAU] = out_tau;
    res[FBM_LAW_OUT_QDDOT_R] = qddot_r;
    res[FBM_LAW_OUT_VDOT_B] = vdot_b;
    res[FBM_LAW_OUT_DETA] = &law_det;
    res[FBM_LAW_OUT_MARGIN] = &margin;
    res[FBM_LAW_OUT_MOMENTUM] = momentum;
    if (genfn_call(&LAWS[mode], &work, in, FBM_LAW_N_IN, res, FBM_LAW_N_OUT) != 0 ||
        !all_finite_n(out_tau, FBM_NA) || !all_finite_n(qddot_r, FBM_NA) || !all_finite_n(vdot_b, FBM_NB) ||
        !isfinite(law_det) || !isfinite(margin) || !all_finite_n(momentum, FBM_NMOM)) {
        return CTL_ERR_OUTPUT;
    }
    for (i = 0; i < FBM_NA; ++i) {
        tau[i] = out_tau[i] > LIMIT[i] ? LIMIT[i] : (out_tau[i] < -LIMIT[i] ? -LIMIT[i] : out_tau[i]);
        clamped |= fabs(out_tau[i]) > LIMIT[i];
    }
    return clamped ? CTL_SATURATED : CTL_OK;
}

#endif /* FBM_CTL_CHECK_H */
