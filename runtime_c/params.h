/* The software-in-the-loop parameter file: one `key = value...` entry per line, `#` comments.
 * Every key is required exactly once; unknown, duplicated, malformed or out-of-range entries
 * are refused with a message that names the line, the key and what was expected.
 *
 * Keys (values are decimal numbers unless said otherwise; lists are space-separated). The range
 * of each is FBM_RANGE_<KEY> of the generated <model>_model.h (FBM_RANGE_<KEY>_TEXT says it in
 * the words of the messages), written from codegen/contract.py's PARAMETER_RANGES, the table the
 * Python validator (codegen/scenario.py) reads too; what follows gives the meaning and the unit.
 *   model                 name; must equal FBM_MODEL_NAME (the model this binary was built for)
 *   dt                    s, control and integration step, <= duration
 *   duration              s, quintic motion time
 *   rest                  s, time at rest after the motion; the run has
 *                         (duration + rest) / dt <= FBM_MAX_STEPS steps
 *   kp                    6 numbers (1/s^2)
 *   kd                    6 numbers (1/s)
 *   kvs                   FBM_NB numbers
 *   kmc                   FBM_NMOM numbers
 *   inside_mode           a mode of FBM_MODES: vs | vs_off | mc | sr
 *   enter                 never | base_accel | det_below | time | margin_below
 *   exit                  never | det_above | time | margin_above
 *   a_max, d_max          the thresholds of enter = base_accel and det_below, exit = det_above
 *   t_in                  s, before duration + rest (the end of the run)
 *   t_out                 > t_in
 *   reparameterize        0 | 1 (an integer)
 *   replan                0 | 1
 *   max_deflection        the controller's input guard, >= plant_max_deflection
 *   max_rate              the controller's input guard, >= plant_max_rate
 *   max_hold_steps        integer, steps a faulty input may hold the last good torque
 *   plant_max_deflection  breakdown bound of the simulated plant
 *   plant_max_rate        breakdown bound of the simulated plant
 *   initial_deflection    FBM_NB numbers, q_b - q_rest at t = 0, each |.| < plant_max_deflection
 *                         and < max_deflection
 *   max_entries           integer, times the neighbourhood may be entered
 *   kl                    1/s, the VS law's self-motion damping K_L
 *   self_motion_damping   never | after_exit | always: when K_L acts
 *   margin_in             the reaction margin that enters the neighbourhood
 *   margin_out            >= margin_in, the reaction margin that leaves it
 *   outside_mode          a mode (as inside_mode): the law outside the neighbourhood
 *   sr_eps                the SR law's damping threshold, times the margin at the start
 *   sr_lambda             the SR law's largest damping, times the margin at the start
 *   sr_h                  the weight of Hdot_bm qdot in the SR law's reaction
 *   retime                0 | 1, the path-timing slack (needs enter = never)
 *   retime_margin         the margin below which the path slows, times the margin at the start
 *   retime_min_rate       the path's rate where the margin vanishes
 *   retime_time           s, the time constant of the rate's lag
 *   path_direction        3 numbers, the unit direction of the tip path (world frame)
 *   path_length           m, the length of the path from the tip's start
 *   initial_arm           FBM_NA numbers, the actuated joints at t = 0 (rad or m)
 *   log_every             integer: the CSV gets every N-th step and the last
 *                         one (1: every step; 0: no rows, the JSON metrics only)
 * The plant and the sensors (plant.h, sensors.h; the nominal plant and no sensor model are the
 * values 1 for every scale and 0 for everything else):
 *   plant_mass_scale      FBM_NV numbers, each body's mass over the URDF's
 *   plant_com_offset      3 FBM_NV numbers (m), each body's centre of mass moved (x y z)
 *   plant_inertia_scale   FBM_NV numbers, each body's inertia about its centre of mass
 *   plant_payload         kg, a point mass at the end-effector frame
 *   plant_stiffness_scale FBM_NB numbers, of the base stiffness
 *   plant_damping_scale   FBM_NB numbers, of the base damping
 *   plant_joint_damping_scale FBM_NA numbers, of the joint damping D_m
 *   sensor_seed           integer, the seed of the measurement noise
 *   sensor_base_quantum   resolution of q_b (m or rad; 0: none)
 *   sensor_base_noise     standard deviation of the noise on q_b
 *   sensor_base_rate_quantum resolution of v_b
 *   sensor_base_rate_noise standard deviation of the noise on v_b
 *   sensor_rate_quantum   resolution of the joint rates
 *   sensor_rate_noise     standard deviation of the noise on the joint rates
 *   sensor_base_delay     integer, steps the base measurement lags
 *   torque_quantum        resolution of the applied torque, times each limit
 *   torque_bias           FBM_NA numbers, offset of the applied torque, times each limit
 *
 * Details of the syntax (as implemented by params.c):
 *   - Keys are case-sensitive and may appear in any order. Spaces and tabs around the key, the
 *     `=` and the values are free; `key=value` is accepted. Lists are separated by spaces or
 *     tabs (no commas).
 *   - `#` starts a comment anywhere on a line, up to the end of the line; blank and
 *     comment-only lines are ignored. Comments may hold any text except control characters.
 *   - Lines end with LF or CRLF; the last line may lack its line ending. A line is at most
 *     1024 bytes (without its line ending). Control characters other than tab (NUL, a lone CR,
 *     form feed, ...) and a leading UTF-8 byte-order mark are refused.
 *   - Numbers are plain decimal: [+-]digits[.digits][(e|E)[+-]digits] (".5" and "5." too),
 *     at most 64 characters; nan, inf, hex floats, digit separators and units are refused, as
 *     is a value that overflows or underflows a normal double (e.g. 1e999, 1e-310).
 *     max_hold_steps, reparameterize and replan are integers: [+-]digits only ("1.0" refused).
 *   - The name of `model` is one token, compared exactly with FBM_MODEL_NAME.
 *
 * Order of the checks: a mismatching `model` (the first well-formed model line) is reported
 * first, whatever else is wrong, since a file for another model has other list lengths; then
 * the lines in order (the first bad line is reported); then the first missing key in the order
 * above; then the checks that involve two keys, in this order: t_out > t_in, margin_out >=
 * margin_in, dt <= duration, the step count, t_in before the end, |initial_deflection| <
 * plant_max_deflection and < max_deflection, max_deflection >= plant_max_deflection, max_rate
 * >= plant_max_rate (the controller's guard would otherwise refuse, as a sensor fault, a state
 * the plant survives); then ctl_params_check (e.g. reparameterize = 1 needs inside_mode = mc).
 * codegen/scenario.py checks the same ranges and the same two-key rules (tests/test_limits.py
 * runs both on one table of cases).
 * Every message is one line; it starts with "line N: " when it concerns a line, and names the
 * key and what was expected, e.g. "line 7: kp expects 6 values, got 5". Text quoted from the
 * file is cut at 40 characters and shows non-printable bytes as '?'.
 */
#ifndef PARAMS_H
#define PARAMS_H

#include <stddef.h>

#include "ctl.h"
#include "plant.h"
#include "sensors.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    ctl_params_t ctl;
    plant_limits_t plant;
    double rest;                              /* s */
    double initial_deflection[FBM_NB];
    double initial_arm[FBM_NA];              /* the actuated joints at t = 0 */
    int log_every;                           /* CSV rows: every N-th step and the last; 0: none */
    double plant_params[FBM_NPLANT];         /* the plant's parameters (plant_set_params) */
    sensor_params_t sensors;                 /* the sensor and actuator models (sensors.h) */
} sil_params_t;

/* Parse and validate a parameter file held in memory (`text`, `length` bytes, need not be
 * NUL-terminated; bytes after `length` are never read). Returns 0, fills `out` and writes an
 * empty string into `err` on success; returns -1 and writes a one-line message into `err`
 * (size `err_size`, always NUL-terminated, truncated if too small) otherwise. On failure `out`
 * is not written at all. `err` must not be NULL and `err_size` must be > 0: otherwise -1 is
 * returned and nothing is written. No heap, no static state: reentrant. */
int sil_params_parse(const char *text, size_t length, sil_params_t *out, char *err, size_t err_size);

/* Read and parse a file: as sil_params_parse, plus a message when the file cannot be opened
 * or read, or is larger than 65536 bytes. The file is read into a static buffer: not
 * reentrant (one call at a time). */
int sil_params_read(const char *path, sil_params_t *out, char *err, size_t err_size);

#ifdef __cplusplus
}
#endif

#endif /* PARAMS_H */
