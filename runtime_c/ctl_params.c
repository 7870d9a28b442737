/* The controller's parameter table: defaults and validation (the cFS table-validation idea). */
#include <math.h>
#include <stddef.h>

#include "ctl.h"

void ctl_params_default(ctl_params_t *params)
{
    int i;
    if (params == NULL) {
        return;
    }
    params->dt = 1e-3;
    params->duration = 1.0;
    for (i = 0; i < 6; ++i) {
        params->kp[i] = 0.0;
        params->kd[i] = 0.0;
    }
    for (i = 0; i < FBM_NB; ++i) {
        params->kvs[i] = 0.0;
    }
    for (i = 0; i < FBM_NMOM; ++i) {
        params->kmc[i] = 0.0;
    }
    params->kl = 0.0;
    params->self_motion_damping = CTL_DAMP_NEVER;
    params->outside_mode = CTL_MODE_VS;
    params->inside_mode = CTL_MODE_VS_OFF;
    params->sr_eps = 0.0;
    params->sr_lambda = 0.0;
    params->sr_h = 0.0;
    params->retime = 0;
    params->retime_margin = 1.0;
    params->retime_min_rate = 1.0;
    params->retime_time = 0.1;
    {
        static const double direction[3] = FBM_PATH_DIRECTION; /* the model's path by default */
        for (i = 0; i < 3; ++i) {
            params->path_direction[i] = direction[i];
        }
    }
    params->path_length = FBM_PATH_LENGTH;
    params->enter = CTL_ENTER_NEVER;
    params->exit = CTL_EXIT_NEVER;
    params->a_max = 1.0;
    params->d_max = 1.0;
    params->margin_in = 0.5;
    params->margin_out = 0.5;
    params->t_in = 0.0;
    params->t_out = 1.0;
    params->reparameterize = 0;
    params->replan = 0;
    params->max_deflection = 1.0;
    params->max_rate = 100.0;
    params->max_hold_steps = 10;
    params->max_entries = 1;
}

int ctl_in_range(const ctl_range_t *range, double x)
{
    const ctl_range_t *const r = range;
    if (r == NULL || !isfinite(x)) {
        return 0;
    }
    if ((r->lo_kind == FBM_BOUND_INCL && !(x >= r->lo)) || (r->lo_kind == FBM_BOUND_EXCL && !(x > r->lo))) {
        return 0;
    }
    if ((r->hi_kind == FBM_BOUND_INCL && !(x <= r->hi)) || (r->hi_kind == FBM_BOUND_EXCL && !(x < r->hi))) {
        return 0;
    }
    return 1;
}

/* Every range of the generated header, in static storage (a compound literal per check would put
 * each on the stack), and RANGE(P), the range of parameter P. */
#define RANGE_ID(P) R_##P,
#define RANGE_ITEM(P) FBM_RANGE_##P,
enum { FBM_RANGES(RANGE_ID) R_COUNT };
static const ctl_range_t RANGES[R_COUNT] = {FBM_RANGES(RANGE_ITEM)};
#undef RANGE_ID
#undef RANGE_ITEM
#define RANGE(P) (&RANGES[R_##P])
#define IN_RANGE(x, P) ctl_in_range(RANGE(P), (x))

static int all_in_range(const double *x, int n, const ctl_range_t *range)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!ctl_in_range(range, x[i])) {
            return 0;
        }
    }
    return 1;
}

static int unit_vector(const double d[3])
{
    double n2 = 0.0;
    int i;
    for (i = 0; i < 3; ++i) {
        if (!IN_RANGE(d[i], PATH_DIRECTION)) {
            return 0;
        }
        n2 += d[i] * d[i];
    }
    return fabs(n2 - 1.0) <= 2e-9;
}

/* Each check: a condition and the text reported when it fails. */
ctl_status_t ctl_params_check(const ctl_params_t *params, const char **what)
{
    const ctl_params_t *const p = params;
    const char *bad = NULL;
    if (p == NULL) {
        bad = "parameter table is NULL";
    } else if (!IN_RANGE(p->dt, DT)) {
        bad = "dt must be " FBM_RANGE_DT_TEXT;
    } else if (!IN_RANGE(p->duration, DURATION)) {
        bad = "duration must be " FBM_RANGE_DURATION_TEXT;
    } else if (!all_in_range(p->kp, 6, RANGE(KP))) {
        bad = "kp must be 6 finite numbers " FBM_RANGE_KP_TEXT;
    } else if (!all_in_range(p->kd, 6, RANGE(KD))) {
        bad = "kd must be 6 finite numbers " FBM_RANGE_KD_TEXT;
    } else if (!all_in_range(p->kvs, FBM_NB, RANGE(KVS))) {
        bad = "kvs must be finite numbers " FBM_RANGE_KVS_TEXT;
    } else if (!all_in_range(p->kmc, FBM_NMOM, RANGE(KMC))) {
        bad = "kmc must be finite numbers " FBM_RANGE_KMC_TEXT;
    } else if (!IN_RANGE(p->kl, KL)) {
        bad = "kl must be a finite number " FBM_RANGE_KL_TEXT;
    } else if (p->self_motion_damping < 0 || p->self_motion_damping >= (int)CTL_DAMP_COUNT) {
        bad = "self_motion_damping must be a ctl_damping_t value (CTL_DAMP_*)";
    } else if (p->inside_mode < 0 || p->inside_mode >= FBM_N_MODES || p->outside_mode < 0 ||
               p->outside_mode >= FBM_N_MODES) {
        bad = "inside_mode and outside_mode must be ctl_mode_t values (CTL_MODE_*)";
    } else if (!IN_RANGE(p->sr_eps, SR_EPS) || !IN_RANGE(p->sr_lambda, SR_LAMBDA)) {
        bad = "sr_eps and sr_lambda must be finite numbers " FBM_RANGE_SR_EPS_TEXT;
    } else if (!IN_RANGE(p->sr_h, SR_H)) {
        bad = "sr_h must be " FBM_RANGE_SR_H_TEXT;
    } else if (!unit_vector(p->path_direction) || !IN_RANGE(p->path_length, PATH_LENGTH)) {
        bad = "path_direction must be a unit vector (to 1e-9) and path_length " FBM_RANGE_PATH_LENGTH_TEXT;
    } else if (!IN_RANGE(p->retime, RETIME)) {
        bad = "retime must be " FBM_RANGE_RETIME_TEXT;
    } else if (p->retime == 1 && p->enter != CTL_ENTER_NEVER) {
        bad = "retime needs enter = never (it is the switching-free path-timing slack)";
    } else if (!IN_RANGE(p->retime_margin, RETIME_MARGIN) || !IN_RANGE(p->retime_time, RETIME_TIME) ||
               !IN_RANGE(p->retime_min_rate, RETIME_MIN_RATE)) {
        bad = "retime_margin must be " FBM_RANGE_RETIME_MARGIN_TEXT ", retime_time " FBM_RANGE_RETIME_TIME_TEXT
              ", retime_min_rate " FBM_RANGE_RETIME_MIN_RATE_TEXT;
    } else if (p->enter < 0 || p->enter >= (int)CTL_ENTER_COUNT) {
        bad = "enter must be a ctl_enter_t value (CTL_ENTER_*)";
    } else if (p->exit < 0 || p->exit >= (int)CTL_EXIT_COUNT) {
        bad = "exit must be a ctl_exit_t value (CTL_EXIT_*)";
    } else if (!IN_RANGE(p->a_max, A_MAX)) {
        bad = "a_max must be " FBM_RANGE_A_MAX_TEXT;
    } else if (!IN_RANGE(p->d_max, D_MAX)) {
        bad = "d_max must be " FBM_RANGE_D_MAX_TEXT;
    } else if (!(IN_RANGE(p->margin_in, MARGIN_IN) && IN_RANGE(p->margin_out, MARGIN_OUT) &&
                 p->margin_in <= p->margin_out)) {
        bad = "margin_in must be " FBM_RANGE_MARGIN_IN_TEXT ", margin_out " FBM_RANGE_MARGIN_OUT_TEXT;
    } else if (!(IN_RANGE(p->t_in, T_IN) && isfinite(p->t_out) && p->t_out > p->t_in)) {
        bad = "t_in must be " FBM_RANGE_T_IN_TEXT ", t_out " FBM_RANGE_T_OUT_TEXT;
    } else if (!IN_RANGE(p->reparameterize, REPARAMETERIZE) || !IN_RANGE(p->replan, REPLAN)) {
        bad = "reparameterize and replan must be " FBM_RANGE_REPLAN_TEXT;
    } else if (p->reparameterize == 1 && p->inside_mode != CTL_MODE_MC) {
        bad = "reparameterize needs inside_mode = mc";
    } else if (!IN_RANGE(p->max_deflection, MAX_DEFLECTION) || !IN_RANGE(p->max_rate, MAX_RATE)) {
        bad = "max_deflection and max_rate must be " FBM_RANGE_MAX_RATE_TEXT;
    } else if (!IN_RANGE(p->max_hold_steps, MAX_HOLD_STEPS)) {
        bad = "max_hold_steps must be " FBM_RANGE_MAX_HOLD_STEPS_TEXT;
    } else if (!IN_RANGE(p->max_entries, MAX_ENTRIES)) {
        bad = "max_entries must be " FBM_RANGE_MAX_ENTRIES_TEXT;
    }
    if (what != NULL) {
        *what = bad;
    }
    return bad == NULL ? CTL_OK : CTL_ERR_PARAMS;
}
