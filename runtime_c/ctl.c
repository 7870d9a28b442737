/* The reaction controller and its supervisor: see ctl.h. */
#include <math.h>
#include <stddef.h>

#include "ctl.h"
#include "genfn.h"
#include "traj.h"

/* The law of every mode, in mode order (FBM_MODES, codegen/contract.py). */
#define CTL_LAW_ITEM(mode, term, name) GENFN(term),
static const genfn_t LAWS[FBM_N_MODES] = {FBM_MODES(CTL_LAW_ITEM)};
#undef CTL_LAW_ITEM
static const genfn_t TIP = GENFN(tip);
static const double Q_REST[FBM_NV] = FBM_Q_REST;
static const double TORQUE_LIMIT[FBM_NA] = FBM_TORQUE_LIMIT;
static const double PATH_DIRECTION[3] = FBM_PATH_DIRECTION;

/* Outputs of one law evaluation. */
typedef struct {
    double tau[FBM_NA];
    double qddot_r[FBM_NA];
    double vdot_b[FBM_NB];
    double det_a;
    double margin;
    double momentum[FBM_NMOM];
    double mom_hold[FBM_NMOM];   /* the held momentum the law was given */
    double kl;                   /* and the self-motion damping */
} law_out_t;

/* Everything the controller keeps between steps (one instance, static). */
typedef struct {
    int initialised;
    ctl_params_t params;
    traj_t traj;
    double gains[FBM_NGAIN];
    int mode;
    int entered, inside, armed, entries;
    double t_in, t_out, last_t, s_prev;
    double start_margin;     /* the reaction margin at the start (ctl_init) */
    double vtime, rate, rate_dot, vtime_t; /* retime: virtual time, its rate, when last advanced */
    double mom_hold[FBM_NMOM];
    double tau_good[FBM_NA];
    int hold_count;
    law_out_t last;          /* the last law outputs, reported while faults hold the torque */
    double ref[FBM_NREF];
    double s;
    ctl_health_t health;
    genfn_work_mem_t work;
} ctl_state_t;

static ctl_state_t g_ctl;

static int evaluate_law(const double q[FBM_NV], const double v[FBM_NV],
                        const double vdot_b_meas[FBM_NB], law_out_t *out);

static int all_finite(const double *x, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!isfinite(x[i])) {
            return 0;
        }
    }
    return 1;
}

/* No law output yet: zeros, det A not a number. */
static void clear_law_out(law_out_t *out)
{
    int i;
    for (i = 0; i < FBM_NA; ++i) {
        out->tau[i] = 0.0;
        out->qddot_r[i] = 0.0;
    }
    for (i = 0; i < FBM_NB; ++i) {
        out->vdot_b[i] = 0.0;
    }
    for (i = 0; i < FBM_NMOM; ++i) {
        out->momentum[i] = 0.0;
        out->mom_hold[i] = 0.0;
    }
    out->det_a = NAN;
    out->margin = NAN;
    out->kl = 0.0;
}

/* The laws' gains vector (layout FBM_GAIN_*). K_L starts at zero unless it always acts. */
static void pack_gains(const ctl_params_t *p, double gains[FBM_NGAIN])
{
    int i;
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
    gains[FBM_GAIN_KL] = p->self_motion_damping == CTL_DAMP_ALWAYS ? p->kl : 0.0;
    gains[FBM_GAIN_SR_H] = p->sr_h; /* sr_eps and sr_lambda: scale_by_start_margin */
}

static int tip_pose(const double q[FBM_NV], double p[3], double R[9])
{
    const double *in[1];
    double *out[2];
    in[0] = q;
    out[0] = p;
    out[1] = R;
    return genfn_call(&TIP, &g_ctl.work, in, 1, out, 2);
}

/* Every generated function the controller calls fits the work arrays, has dense outputs and,
 * for the laws, the input and output layout of the header. */
static ctl_status_t check_generated(void)
{
    static const int in_sizes[FBM_LAW_N_IN] = FBM_LAW_IN_SIZES;
    static const int out_sizes[FBM_LAW_N_OUT] = FBM_LAW_OUT_SIZES;
    int i;
    for (i = 0; i < FBM_N_MODES; ++i) {
        genfn_status_t st = genfn_check(&LAWS[i]);
        if (st != GENFN_OK) {
            return st == GENFN_ERR_WORK ? CTL_ERR_WORK : CTL_ERR_SPARSITY;
        }
        if (genfn_check_layout(&LAWS[i], FBM_LAW_N_IN, in_sizes, FBM_LAW_N_OUT, out_sizes) != GENFN_OK) {
            return CTL_ERR_LAYOUT;
        }
    }
    return genfn_check(&TIP) == GENFN_OK ? CTL_OK : CTL_ERR_WORK;
}

/* The state of a new run: the first mode, no entry yet, nothing held, no output reported. */
static void reset_run(void)
{
    int i;
    g_ctl.mode = g_ctl.params.outside_mode;
    g_ctl.entered = g_ctl.inside = g_ctl.armed = g_ctl.entries = 0;
    g_ctl.t_in = g_ctl.t_out = -1.0;
    g_ctl.last_t = 0.0;
    g_ctl.s_prev = 0.0;
    g_ctl.s = 0.0;
    g_ctl.vtime = g_ctl.vtime_t = g_ctl.rate_dot = 0.0;
    g_ctl.rate = 1.0;
    g_ctl.hold_count = 0;
    for (i = 0; i < FBM_NA; ++i) {
        g_ctl.tau_good[i] = 0.0;
    }
    for (i = 0; i < FBM_NMOM; ++i) {
        g_ctl.mom_hold[i] = 0.0;
    }
    traj_reference(&g_ctl.traj, 0.0, 0.0, 0.0, g_ctl.ref);
    clear_law_out(&g_ctl.last); /* nothing of a previous run is reported */
    g_ctl.health.flags = 0u;
    g_ctl.health.steps = g_ctl.health.input_faults = g_ctl.health.output_faults = 0ul;
    g_ctl.health.saturations = g_ctl.health.mode_switches = 0ul;
}

/* The SR law's damping rule is given relative to the reaction margin at the start (a model's
 * margins differ by orders of magnitude): evaluate the first mode's law at rest at q0 and scale
 * sr_eps and sr_lambda by its margin. 0 if the margin there is not a positive number. */
static int scale_by_start_margin(const double q0[FBM_NV])
{
    static const double rest[FBM_NV] = {0.0};
    law_out_t out;
    if (!evaluate_law(q0, rest, NULL, &out) || !(out.margin > 0.0)) {
        return 0;
    }
    g_ctl.start_margin = out.margin;
    g_ctl.gains[FBM_GAIN_SR_EPS] = g_ctl.params.sr_eps * out.margin;
    g_ctl.gains[FBM_GAIN_SR_LAMBDA] = g_ctl.params.sr_lambda * out.margin;
    return 1;
}

ctl_status_t ctl_init(const ctl_params_t *params, const double q0[FBM_NV])
{
    double p0[3], R0[9];
    ctl_status_t st;
    if (params == NULL || q0 == NULL) {
        return CTL_ERR_NULL;
    }
    if (g_ctl.initialised) {
        return CTL_ERR_ALREADY_INITIALISED;
    }
    if (ctl_params_check(params, NULL) != CTL_OK || !all_finite(q0, FBM_NV)) {
        return CTL_ERR_PARAMS;
    }
    st = check_generated();
    if (st != CTL_OK) {
        return st;
    }
    if (tip_pose(q0, p0, R0) != 0 || !all_finite(p0, 3) || !all_finite(R0, 9)) {
        return CTL_ERR_PARAMS;
    }
    g_ctl.params = *params;
    pack_gains(params, g_ctl.gains);
    traj_init(&g_ctl.traj, p0, R0, PATH_DIRECTION, FBM_PATH_LENGTH, params->duration);
    reset_run();
    if (!scale_by_start_margin(q0)) {
        return CTL_ERR_PARAMS;
    }
    g_ctl.initialised = 1;
    return CTL_OK;
}

ctl_status_t ctl_terminate(void)
{
    if (!g_ctl.initialised) {
        return CTL_ERR_NOT_INITIALISED;
    }
    g_ctl.initialised = 0;
    return CTL_OK;
}

/* The time of a step: finite, not before the last valid time (0 at init), and at most
 * CTL_MAX_TIME_GAP control periods after it (a corrupt, huge time is refused instead of
 * becoming the time that every later step would have to exceed). */
static int time_valid(double t)
{
    return isfinite(t) && t >= g_ctl.last_t &&
           t - g_ctl.last_t <= (double)CTL_MAX_TIME_GAP * g_ctl.params.dt;
}

static int inputs_valid(const double q[FBM_NV], const double v[FBM_NV],
                        const double vdot_b_meas[FBM_NB])
{
    int i;
    if (!all_finite(q, FBM_NV) || !all_finite(v, FBM_NV)) {
        return 0;
    }
    if (vdot_b_meas != NULL && !all_finite(vdot_b_meas, FBM_NB)) {
        return 0;
    }
    for (i = 0; i < FBM_NB; ++i) {
        if (fabs(q[i] - Q_REST[i]) > g_ctl.params.max_deflection) {
            return 0;
        }
    }
    for (i = 0; i < FBM_NV; ++i) {
        if (fabs(v[i]) > g_ctl.params.max_rate) {
            return 0;
        }
    }
    return 1;
}

/* The path-timing slack (retime): the time law runs on a virtual time vtime whose rate r lags,
 * with time constant retime_time, behind r* = r_min + (1 - r_min) min(margin / margin_r, 1)
 * (margin_r = retime_margin times the margin at the start, the margin that of the last step's
 * law). Advance vtime and r to time t and set r' for the next interval. */
static void advance_virtual_time(double t)
{
    const ctl_params_t *p = &g_ctl.params;
    const double h = t - g_ctl.vtime_t;
    const double margin_r = p->retime_margin * g_ctl.start_margin;
    double target = 1.0;
    g_ctl.vtime += g_ctl.rate * h;
    g_ctl.rate += g_ctl.rate_dot * h;
    g_ctl.rate = g_ctl.rate < p->retime_min_rate ? p->retime_min_rate : (g_ctl.rate > 1.0 ? 1.0 : g_ctl.rate);
    g_ctl.vtime_t = t;
    if (isfinite(g_ctl.last.margin) && g_ctl.last.margin < margin_r) {
        target = p->retime_min_rate + (1.0 - p->retime_min_rate) * (g_ctl.last.margin / margin_r);
    }
    g_ctl.rate_dot = (target - g_ctl.rate) / p->retime_time;
}

/* The time law at t: s and its time derivatives, on the virtual time when retiming
 * (d/dt s(vtime) = s' r, d2/dt2 = s'' r^2 + s' r'). */
static void time_law(double t, double *s, double *sdot, double *sddot)
{
    double ds, dds;
    if (!g_ctl.params.retime) {
        traj_time_law(&g_ctl.traj, t, s, sdot, sddot);
        return;
    }
    advance_virtual_time(t);
    traj_time_law(&g_ctl.traj, g_ctl.vtime, s, &ds, &dds);
    *sdot = ds * g_ctl.rate;
    *sddot = dds * g_ctl.rate * g_ctl.rate + ds * g_ctl.rate_dot;
}

/* The reference of this step: the time law, or the tip's projection during a re-parameterised
 * MC (eq. 31). The projection has sdot = sddot = 0: exact for the task rows orthogonal to the
 * path, which are the only ones MC tracks when it re-parameterises. */
static int compute_reference(double t, const double q[FBM_NV])
{
    double s, sdot = 0.0, sddot = 0.0;
    if (g_ctl.mode == CTL_MODE_MC && g_ctl.params.reparameterize) {
        double p[3], R[9];
        if (tip_pose(q, p, R) != 0 || !all_finite(p, 3)) {
            return 0;
        }
        s = traj_project(&g_ctl.traj, p);
    } else {
        time_law(t, &s, &sdot, &sddot);
    }
    g_ctl.s = s;
    traj_reference(&g_ctl.traj, s, sdot, sddot, g_ctl.ref);
    return 1;
}

static int evaluate_law(const double q[FBM_NV], const double v[FBM_NV],
                        const double vdot_b_meas[FBM_NB], law_out_t *out)
{
    static const double zeros[FBM_NB] = {0.0};
    const double *in[FBM_LAW_N_IN];
    double *res[FBM_LAW_N_OUT];
    int i;
    for (i = 0; i < FBM_NMOM; ++i) {
        out->mom_hold[i] = g_ctl.mom_hold[i];
    }
    out->kl = g_ctl.gains[FBM_GAIN_KL];
    in[FBM_LAW_IN_Q_ALL] = q;
    in[FBM_LAW_IN_V_ALL] = v;
    in[FBM_LAW_IN_REF] = g_ctl.ref;
    in[FBM_LAW_IN_MOM_HOLD] = g_ctl.mom_hold;
    in[FBM_LAW_IN_GAINS] = g_ctl.gains;
    in[FBM_LAW_IN_VDOT_B_MEAS] = vdot_b_meas != NULL ? vdot_b_meas : zeros;
    res[FBM_LAW_OUT_TAU] = out->tau;
    res[FBM_LAW_OUT_QDDOT_R] = out->qddot_r;
    res[FBM_LAW_OUT_VDOT_B] = out->vdot_b;
    res[FBM_LAW_OUT_DETA] = &out->det_a;
    res[FBM_LAW_OUT_MARGIN] = &out->margin;
    res[FBM_LAW_OUT_MOMENTUM] = out->momentum;
    if (genfn_call(&LAWS[g_ctl.mode], &g_ctl.work, in, FBM_LAW_N_IN, res, FBM_LAW_N_OUT) != 0) {
        return 0;
    }
    return all_finite(out->tau, FBM_NA) && all_finite(out->qddot_r, FBM_NA) &&
           all_finite(out->vdot_b, FBM_NB) && isfinite(out->det_a) && isfinite(out->margin) &&
           all_finite(out->momentum, FBM_NMOM);
}

/* The torque while inputs or outputs are bad: the last good one for max_hold_steps, then 0. */
static void safe_torque(double tau[FBM_NA])
{
    int i;
    const int hold = g_ctl.hold_count < g_ctl.params.max_hold_steps;
    for (i = 0; i < FBM_NA; ++i) {
        tau[i] = hold ? g_ctl.tau_good[i] : 0.0;
    }
    if (hold) {
        g_ctl.hold_count++;
        g_ctl.health.flags |= CTL_HEALTH_HOLDING;
    } else {
        g_ctl.health.flags |= CTL_HEALTH_ZERO_TORQUE;
    }
}

static int saturate(const double in[FBM_NA], double tau[FBM_NA])
{
    int i, clamped = 0;
    for (i = 0; i < FBM_NA; ++i) {
        double x = in[i];
        if (x > TORQUE_LIMIT[i]) {
            x = TORQUE_LIMIT[i];
            clamped = 1;
        } else if (x < -TORQUE_LIMIT[i]) {
            x = -TORQUE_LIMIT[i];
            clamped = 1;
        }
        tau[i] = x;
    }
    return clamped;
}

static int max_abs_at_least(const double *x, int n, double bound)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (fabs(x[i]) >= bound) {
            return 1;
        }
    }
    return 0;
}

static int should_enter(double t, const law_out_t *out)
{
    const ctl_params_t *p = &g_ctl.params;
    switch (p->enter) {
    case CTL_ENTER_BASE_ACCEL: return max_abs_at_least(out->vdot_b, FBM_NB, p->a_max);
    case CTL_ENTER_DET_BELOW: return fabs(out->det_a) <= p->d_max;
    case CTL_ENTER_TIME: return t >= p->t_in;
    case CTL_ENTER_MARGIN_BELOW: return out->margin <= p->margin_in;
    default: return 0;
    }
}

/* Whether this step's outputs are in the low region that arms the exit rule: an exit on a
 * measure rising again needs the measure to have been low inside (an entry made early, on
 * the base acceleration or by time, is not left at once). */
static int exit_armed_by(const law_out_t *out)
{
    const ctl_params_t *p = &g_ctl.params;
    if (p->exit == CTL_EXIT_MARGIN_ABOVE) {
        return out->margin <= p->margin_in;
    }
    return fabs(out->det_a) <= p->d_max;
}

static int should_exit(double t, const law_out_t *out)
{
    const ctl_params_t *p = &g_ctl.params;
    switch (p->exit) {
    case CTL_EXIT_DET_ABOVE: return g_ctl.armed && fabs(out->det_a) >= p->d_max;
    case CTL_EXIT_TIME: return t >= p->t_out;
    case CTL_EXIT_MARGIN_ABOVE: return g_ctl.armed && out->margin >= p->margin_out;
    default: return 0;
    }
}

/* A new time law to rest at the goal, never faster than the nominal average speed. */
static void replan_after_exit(double t)
{
    const ctl_params_t *p = &g_ctl.params;
    double s = g_ctl.s, sdot, sddot, remaining;
    if (p->reparameterize) {
        sdot = (g_ctl.s - g_ctl.s_prev) / p->dt;
        sddot = 0.0;
    } else {
        traj_time_law(&g_ctl.traj, t, &s, &sdot, &sddot);
    }
    remaining = p->duration - t;
    if (remaining < (1.0 - s) * p->duration) {
        remaining = (1.0 - s) * p->duration;
    }
    if (remaining > 0.0 && s < 1.0) {
        traj_replan(&g_ctl.traj, t, s, sdot, sddot, remaining);
    }
}

/* Switch modes for the next step from this step's outputs (one step of latency). t_in is the
 * first entry, t_out the last exit. */
static void supervise(double t, const law_out_t *out)
{
    const ctl_params_t *p = &g_ctl.params;
    if (!g_ctl.entered) {
        if (should_enter(t, out)) {
            int i;
            g_ctl.entered = g_ctl.inside = 1;
            if (g_ctl.entries == 0) {
                g_ctl.t_in = t;
            }
            g_ctl.entries++;
            g_ctl.mode = p->inside_mode;
            g_ctl.armed = exit_armed_by(out);
            for (i = 0; i < FBM_NMOM; ++i) {
                g_ctl.mom_hold[i] = out->momentum[i]; /* sample and hold at t_in (eq. 24) */
            }
            g_ctl.health.mode_switches++;
        }
    } else if (g_ctl.inside) {
        if (exit_armed_by(out)) {
            g_ctl.armed = 1;
        }
        if (should_exit(t, out)) {
            g_ctl.inside = 0;
            g_ctl.t_out = t;
            if (p->replan) {
                replan_after_exit(t);
            }
            g_ctl.mode = p->outside_mode;
            if (p->self_motion_damping == CTL_DAMP_AFTER_EXIT) {
                g_ctl.gains[FBM_GAIN_KL] = p->kl; /* from the first exit on */
            }
            g_ctl.health.mode_switches++;
            g_ctl.entered = g_ctl.entries >= p->max_entries; /* may enter again */
        }
    }
    g_ctl.s_prev = g_ctl.s;
}

static void fill_telemetry(ctl_telemetry_t *tel, int mode)
{
    int i;
    if (tel == NULL) {
        return;
    }
    tel->mode = mode;
    tel->det_a = g_ctl.last.det_a;
    tel->margin = g_ctl.last.margin;
    tel->kl = g_ctl.last.kl;
    for (i = 0; i < FBM_NB; ++i) {
        tel->vdot_b[i] = g_ctl.last.vdot_b[i];
    }
    for (i = 0; i < FBM_NMOM; ++i) {
        tel->momentum[i] = g_ctl.last.momentum[i];
        tel->mom_hold[i] = g_ctl.last.mom_hold[i];
    }
    for (i = 0; i < FBM_NA; ++i) {
        tel->qddot_r[i] = g_ctl.last.qddot_r[i];
    }
    for (i = 0; i < FBM_NREF; ++i) {
        tel->ref[i] = g_ctl.ref[i];
    }
    tel->s = g_ctl.s;
    tel->t_in = g_ctl.t_in;
    tel->t_out = g_ctl.t_out;
    tel->entries = g_ctl.entries;
    tel->health = g_ctl.health;
}

ctl_status_t ctl_step(double t, const double q[FBM_NV], const double v[FBM_NV],
                      const double vdot_b_meas[FBM_NB], double tau[FBM_NA],
                      ctl_telemetry_t *telemetry)
{
    law_out_t out;
    const int mode = g_ctl.mode;
    ctl_status_t status = CTL_OK;
    int t_ok;
    if (tau == NULL) {
        return CTL_ERR_NULL;
    }
    if (!g_ctl.initialised) {
        int i;
        for (i = 0; i < FBM_NA; ++i) {
            tau[i] = 0.0;
        }
        return CTL_ERR_NOT_INITIALISED;
    }
    g_ctl.health.flags = g_ctl.inside ? CTL_HEALTH_INSIDE : 0u;
    g_ctl.health.steps++;
    t_ok = time_valid(t);
    if (t_ok) {
        g_ctl.last_t = t; /* a valid time is kept even when another input is bad */
    }
    if (q == NULL || v == NULL || !t_ok || !inputs_valid(q, v, vdot_b_meas)) {
        g_ctl.health.flags |= CTL_HEALTH_INPUT_FAULT;
        g_ctl.health.input_faults++;
        safe_torque(tau);
        status = (q == NULL || v == NULL) ? CTL_ERR_NULL : CTL_ERR_INPUT;
    } else if (!compute_reference(t, q) || !evaluate_law(q, v, vdot_b_meas, &out)) {
        g_ctl.health.flags |= CTL_HEALTH_OUTPUT_FAULT;
        g_ctl.health.output_faults++;
        safe_torque(tau);
        status = CTL_ERR_OUTPUT;
    } else {
        if (saturate(out.tau, tau)) {
            g_ctl.health.flags |= CTL_HEALTH_SATURATED;
            g_ctl.health.saturations++;
            status = CTL_SATURATED;
        }
        g_ctl.last = out;
        g_ctl.hold_count = 0;
        {
            int i;
            for (i = 0; i < FBM_NA; ++i) {
                g_ctl.tau_good[i] = tau[i];
            }
        }
        supervise(t, &out);
    }
    fill_telemetry(telemetry, mode);
    return status;
}

const char *ctl_status_name(ctl_status_t status)
{
#define CTL_STATUS_CASE(name, value, text) case CTL_##name: return text;
    switch (status) {
    FBM_STATUSES(CTL_STATUS_CASE)
    default: return "unknown status";
    }
#undef CTL_STATUS_CASE
}
