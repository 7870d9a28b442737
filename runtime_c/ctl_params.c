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

static int is_nonneg(double x) { return isfinite(x) && x >= 0.0; }
static int is_pos(double x) { return isfinite(x) && x > 0.0; }

static int all_nonneg(const double *x, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!is_nonneg(x[i])) {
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
        if (!isfinite(d[i])) {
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
    } else if (!(isfinite(p->dt) && p->dt >= CTL_DT_MIN && p->dt <= CTL_DT_MAX)) {
        bad = "dt must be in [1e-6, 0.1] s";
    } else if (!(is_pos(p->duration) && p->duration <= 1e4)) {
        bad = "duration must be in (0, 1e4] s";
    } else if (!all_nonneg(p->kp, 6)) {
        bad = "kp must be 6 finite numbers >= 0";
    } else if (!all_nonneg(p->kd, 6)) {
        bad = "kd must be 6 finite numbers >= 0";
    } else if (!all_nonneg(p->kvs, FBM_NB)) {
        bad = "kvs must be finite numbers >= 0";
    } else if (!all_nonneg(p->kmc, FBM_NMOM)) {
        bad = "kmc must be finite numbers >= 0";
    } else if (!is_nonneg(p->kl)) {
        bad = "kl must be a finite number >= 0";
    } else if (p->self_motion_damping < 0 || p->self_motion_damping >= (int)CTL_DAMP_COUNT) {
        bad = "self_motion_damping must be a ctl_damping_t value (CTL_DAMP_*)";
    } else if (p->inside_mode < 0 || p->inside_mode >= FBM_N_MODES || p->outside_mode < 0 ||
               p->outside_mode >= FBM_N_MODES) {
        bad = "inside_mode and outside_mode must be ctl_mode_t values (CTL_MODE_*)";
    } else if (!is_nonneg(p->sr_eps) || !is_nonneg(p->sr_lambda)) {
        bad = "sr_eps and sr_lambda must be finite numbers >= 0";
    } else if (!(is_nonneg(p->sr_h) && p->sr_h <= 1.0)) {
        bad = "sr_h must be in [0, 1]";
    } else if (!unit_vector(p->path_direction) || !(is_pos(p->path_length) && p->path_length <= 1e3)) {
        bad = "path_direction must be a unit vector (to 1e-9) and path_length in (0, 1e3] m";
    } else if (p->retime != 0 && p->retime != 1) {
        bad = "retime must be 0 or 1";
    } else if (p->retime == 1 && p->enter != CTL_ENTER_NEVER) {
        bad = "retime needs enter = never (it is the switching-free path-timing slack)";
    } else if (!is_pos(p->retime_margin) || !is_pos(p->retime_time) ||
               !(is_pos(p->retime_min_rate) && p->retime_min_rate <= 1.0)) {
        bad = "retime_margin and retime_time must be > 0, retime_min_rate in (0, 1]";
    } else if (p->enter < 0 || p->enter >= (int)CTL_ENTER_COUNT) {
        bad = "enter must be a ctl_enter_t value (CTL_ENTER_*)";
    } else if (p->exit < 0 || p->exit >= (int)CTL_EXIT_COUNT) {
        bad = "exit must be a ctl_exit_t value (CTL_EXIT_*)";
    } else if (!is_pos(p->a_max)) {
        bad = "a_max must be > 0";
    } else if (!is_pos(p->d_max)) {
        bad = "d_max must be > 0";
    } else if (!(is_pos(p->margin_in) && isfinite(p->margin_out) && p->margin_in <= p->margin_out &&
                 p->margin_out <= 1.0)) {
        bad = "margin_in and margin_out must satisfy 0 < margin_in <= margin_out <= 1";
    } else if (!(is_nonneg(p->t_in) && isfinite(p->t_out) && p->t_out > p->t_in)) {
        bad = "t_in and t_out must satisfy 0 <= t_in < t_out";
    } else if ((p->reparameterize != 0 && p->reparameterize != 1) || (p->replan != 0 && p->replan != 1)) {
        bad = "reparameterize and replan must be 0 or 1";
    } else if (p->reparameterize == 1 && p->inside_mode != CTL_MODE_MC) {
        bad = "reparameterize needs inside_mode = mc";
    } else if (!is_pos(p->max_deflection) || !is_pos(p->max_rate)) {
        bad = "max_deflection and max_rate must be > 0";
    } else if (p->max_hold_steps < 0 || p->max_hold_steps > 1000000) {
        bad = "max_hold_steps must be in [0, 1000000]";
    } else if (p->max_entries < 1 || p->max_entries > 1000000) {
        bad = "max_entries must be in [1, 1000000]";
    }
    if (what != NULL) {
        *what = bad;
    }
    return bad == NULL ? CTL_OK : CTL_ERR_PARAMS;
}
