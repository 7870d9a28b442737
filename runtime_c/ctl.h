/* Fixed-step reaction controller: resolved acceleration, reaction null space, momentum
 * conservation and computed torque (Hara, Sato, Kanamiya 2012), with the supervisor that
 * switches modes near the dynamic singularity.
 *
 * One instance, static memory sized from the generated macros, no heap. Call ctl_init once,
 * ctl_step once per control period, ctl_terminate at the end. Every function returns a
 * ctl_status_t; ctl_step never writes a non-finite torque. */
#ifndef CTL_H
#define CTL_H

#include "fbm_model.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Status of every call: the codes of codegen/contract.py (FBM_STATUSES), as CTL_<name>. Values
 * below CTL_ERR_FIRST mean the outputs are the law's outputs.
 *   OK                      outputs computed
 *   SATURATED               outputs computed, at least one torque clamped to its limit
 *   ERR_NULL                a required pointer argument is NULL; nothing written
 *   ERR_NOT_INITIALISED     ctl_step or ctl_terminate before ctl_init
 *   ERR_ALREADY_INITIALISED ctl_init twice without ctl_terminate
 *   ERR_PARAMS              the parameter table failed validation; see ctl_params_check
 *   ERR_WORK                a generated function needs more work memory than reserved
 *   ERR_SPARSITY            a generated output is not dense
 *   ERR_INPUT               an input is non-finite or out of range: safe torque output
 *   ERR_OUTPUT              the law's output is non-finite: safe torque output
 *   ERR_LAYOUT              a law's inputs or outputs differ from the header's layout */
#define CTL_STATUS_ENUM_ITEM(name, value, text) CTL_##name = value,
typedef enum { FBM_STATUSES(CTL_STATUS_ENUM_ITEM) CTL_ERR_FIRST = FBM_STATUS_ERROR_FIRST } ctl_status_t;
#undef CTL_STATUS_ENUM_ITEM

/* The modes, numbered as the generated laws (FBM_MODES, codegen/contract.py): CTL_MODE_VS
 * (vibration suppression, eqs. 12, 19, 21), CTL_MODE_VS_OFF (the null-space term removed,
 * eq. 26 with beta = 0), CTL_MODE_MC (momentum conservation, eqs. 13, 16, 38). */
#define CTL_MODE_ITEM(mode, term, name) CTL_MODE_##mode = FBM_MODE_##mode,
typedef enum { FBM_MODES(CTL_MODE_ITEM) CTL_MODE_COUNT = FBM_N_MODES } ctl_mode_t;
#undef CTL_MODE_ITEM

#define CTL_CHOICE_ITEM(prefix, name) prefix##name,
#define CTL_DAMP_ITEM(name, text) CTL_CHOICE_ITEM(CTL_DAMP_, name)
#define CTL_ENTER_ITEM(name, text) CTL_CHOICE_ITEM(CTL_ENTER_, name)
#define CTL_EXIT_ITEM(name, text) CTL_CHOICE_ITEM(CTL_EXIT_, name)

/* When the VS law's self-motion damping K_L acts (FBM_DAMPING, codegen/contract.py): NEVER,
 * AFTER_EXIT (from the first neighbourhood exit on), ALWAYS. */
typedef enum { FBM_DAMPING(CTL_DAMP_ITEM) CTL_DAMP_COUNT } ctl_damping_t;

/* How the neighbourhood of the dynamic singularity is entered (FBM_ENTER, codegen/contract.py):
 *   NEVER         stay in VS for the whole run
 *   BASE_ACCEL    |vdot_b| >= a_max (the paper's planar t_in)
 *   DET_BELOW     |det A| <= d_max
 *   TIME          t >= t_in
 *   MARGIN_BELOW  reaction margin <= margin_in (dimensionless, ours) */
typedef enum { FBM_ENTER(CTL_ENTER_ITEM) CTL_ENTER_COUNT } ctl_enter_t;

/* How it is left (FBM_EXIT):
 *   NEVER
 *   DET_ABOVE     |det A| >= d_max, once |det A| has been below d_max inside
 *   TIME          t >= t_out
 *   MARGIN_ABOVE  margin >= margin_out, once it has been <= margin_in inside */
typedef enum { FBM_EXIT(CTL_EXIT_ITEM) CTL_EXIT_COUNT } ctl_exit_t;
#undef CTL_DAMP_ITEM
#undef CTL_ENTER_ITEM
#undef CTL_EXIT_ITEM
#undef CTL_CHOICE_ITEM
/* After an exit the neighbourhood may be entered again, up to max_entries times in all; the
 * MC momentum is sampled anew at every entry. */

/* Health word bits (ctl_health_t.flags): the conditions of the last step. */
#define CTL_HEALTH_INPUT_FAULT  0x01u
#define CTL_HEALTH_OUTPUT_FAULT 0x02u
#define CTL_HEALTH_SATURATED    0x04u
#define CTL_HEALTH_HOLDING      0x08u /* the torque is the last good one, held */
#define CTL_HEALTH_ZERO_TORQUE  0x10u /* faults lasted longer than max_hold_steps */
#define CTL_HEALTH_INSIDE       0x20u /* inside the neighbourhood */

/* The range of a run parameter: FBM_RANGE_<PARAM> of the generated header (codegen/contract.py
 * writes it, for this parser and the Python validator alike). Each bound is FBM_BOUND_NONE,
 * FBM_BOUND_INCL or FBM_BOUND_EXCL; text is what a value must be, for the messages. */
typedef struct {
    int lo_kind;
    double lo;
    int hi_kind;
    double hi;
    const char *text;
} ctl_range_t;

/* 1 when x is finite and within the range, else 0. */
int ctl_in_range(const ctl_range_t *range, double x);

/* The parameter table, checked by ctl_params_check at ctl_init. Units SI. */
typedef struct {
    double dt;                   /* s, control period, FBM_RANGE_DT */
    double duration;             /* s, quintic motion time T, > 0 */
    double kp[6];                /* 1/s^2, resolved acceleration K_p over [v; w], >= 0 */
    double kd[6];                /* 1/s, K_d, >= 0 */
    double kvs[FBM_NB];          /* VS gain K_vs (N s/m or N m s/rad), >= 0 */
    double kmc[FBM_NMOM];        /* MC gain K_mc (1/s), >= 0 */
    double kl;                   /* VS self-motion damping K_L (1/s), >= 0 */
    int self_motion_damping;     /* ctl_damping_t: when K_L acts */
    double sr_eps, sr_lambda;    /* SR law's damping rule, in units of the reaction margin at the
                                    start (ctl_init scales them by it), >= 0 */
    double sr_h;                 /* weight of Hdot_bm qdot in the SR law's reaction, [0, 1] */
    int retime;                  /* 0/1: the time law runs on a virtual time whose rate falls where
                                    the reaction margin is low (ours; needs enter = never) */
    double retime_margin;        /* the margin below which the rate falls, times the margin at the
                                    start, > 0 */
    double retime_min_rate;      /* the rate where the margin vanishes, (0, 1] */
    double retime_time;          /* s, time constant of the rate's first-order lag, > 0 */
    double path_direction[3];    /* unit direction of the straight tip path, world frame */
    double path_length;          /* m, > 0; the path starts at the tip's initial position */
    int outside_mode;            /* ctl_mode_t outside the neighbourhood (the run starts in it) */
    int inside_mode;             /* ctl_mode_t used inside the neighbourhood */
    int enter;                   /* ctl_enter_t */
    int exit;                    /* ctl_exit_t */
    double a_max;                /* m/s^2 or rad/s^2, for CTL_ENTER_BASE_ACCEL, > 0 */
    double d_max;                /* unit of det A, for the det triggers, > 0 */
    double margin_in, margin_out;/* reaction margin thresholds, 0 < margin_in <= margin_out <= 1 */
    double t_in, t_out;          /* s, for the time triggers, 0 <= t_in < t_out */
    int reparameterize;          /* 0/1: during MC the path parameter follows the tip (eq. 31) */
    int replan;                  /* 0/1: after t_out a new quintic to rest at the goal */
    double max_deflection;       /* |q_b - q_rest| accepted as input (m or rad), > 0 */
    double max_rate;             /* |v_all| accepted as input (m/s or rad/s), > 0 */
    int max_hold_steps;          /* faulty steps the last good torque is held, >= 0 */
    int max_entries;             /* times the neighbourhood may be entered, >= 1 */
} ctl_params_t;

typedef struct {
    unsigned flags;              /* CTL_HEALTH_* of the last step */
    unsigned long steps;         /* ctl_step calls that computed or held an output */
    unsigned long input_faults;  /* steps with CTL_ERR_INPUT */
    unsigned long output_faults; /* steps with CTL_ERR_OUTPUT */
    unsigned long saturations;   /* steps with at least one torque clamped */
    unsigned long mode_switches; /* neighbourhood entries and exits */
} ctl_health_t;

/* What one step computed, for the log and the supervisor's user. */
typedef struct {
    int mode;                    /* ctl_mode_t of this step */
    double det_a;                /* det A (or det(A A^T)) at this state */
    double margin;               /* reaction margin at this state, [0, 1] */
    double vdot_b[FBM_NB];       /* base acceleration the law used */
    double momentum[FBM_NMOM];   /* momentum rows of ctrl_mc at this state */
    double mom_hold[FBM_NMOM];   /* the held momentum this step's law was given (0 before an entry) */
    double kl;                   /* the self-motion damping K_L this step's law was given */
    double qddot_r[FBM_NA];      /* commanded joint acceleration */
    double ref[FBM_NREF];        /* reference of this step (p_d, R_d, V_d, Vdot_d) */
    double s;                    /* path parameter of this step, [0, 1] */
    double t_in, t_out;          /* first entry and last exit so far, -1 if none */
    int entries;                 /* neighbourhood entries so far */
    ctl_health_t health;
} ctl_telemetry_t;

/* Fill a table with the defaults (VS throughout, no switching, 1 ms, zero gains). */
void ctl_params_default(ctl_params_t *params);

/* Check every entry of a table. Returns CTL_OK or CTL_ERR_PARAMS; when `what` is not NULL,
 * it points to a static text naming the first bad entry and the expected range. */
ctl_status_t ctl_params_check(const ctl_params_t *params, const char **what);

/* Validate params, check the generated functions' work sizes, sparsity and the laws' input and
 * output layout (FBM_LAW_*), and latch the start of the path and the reaction margin there from
 * the initial configuration (CTL_ERR_PARAMS if the law cannot be evaluated there).
 * \param[in] params   the parameter table (copied)
 * \param[in] q0       initial configuration q_all (dim FBM_NV) */
ctl_status_t ctl_init(const ctl_params_t *params, const double q0[FBM_NV]);

/* The largest advance of t between two calls, in control periods (dt): a time further ahead
 * is an input fault (CTL_ERR_INPUT), as is a time before the last valid one. */
#define CTL_MAX_TIME_GAP 1000

/* One control period. A bad input or law output gives the safe torque: the last good torque
 * for max_hold_steps steps, then zero; the first good step after the fault computes again.
 * \param[in]  t            time since the start (s): finite, >= the last valid t (0 at init),
 *                          at most CTL_MAX_TIME_GAP * dt after it
 * \param[in]  q            measured q_all (dim FBM_NV)
 * \param[in]  v            measured v_all (dim FBM_NV)
 * \param[in]  vdot_b_meas  measured base acceleration (dim FBM_NB); may be NULL (zeros)
 * \param[out] tau          torques (dim FBM_NA), always finite and within the limits
 * \param[out] telemetry    may be NULL */
ctl_status_t ctl_step(double t, const double q[FBM_NV], const double v[FBM_NV],
                      const double vdot_b_meas[FBM_NB], double tau[FBM_NA],
                      ctl_telemetry_t *telemetry);

/* End the run; ctl_init may be called again afterwards. */
ctl_status_t ctl_terminate(void);

/* A static, human-readable name of a status. */
const char *ctl_status_name(ctl_status_t status);

#ifdef __cplusplus
}
#endif

#endif /* CTL_H */
