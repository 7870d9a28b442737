/* Tests of the SIL parameter file parser (params.h, params.c).
 *
 * Build and run from the repository root:
 *   cc -std=c99 -pedantic -Wall -Wextra -Werror -g -fsanitize=address,undefined,float-divide-by-zero \
 *      -fno-sanitize-recover=all -DFBM_MODEL_HEADER='"planar3_model.h"' -Igenerated/planar3 \
 *      -Iruntime_c runtime_c/tests/test_params.c runtime_c/params.c runtime_c/ctl_params.c -lm \
 *      -o /tmp/test_params && /tmp/test_params
 *
 * Every input is copied into a heap block of exactly its length, so that AddressSanitizer
 * catches any read past `length`. Every failure must return -1, write a non-empty one-line
 * NUL-terminated message within err_size, and leave the caller's table untouched. The lists
 * of the valid file are built from FBM_NB and FBM_NMOM, so the tests hold for any model. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "params.h"

/* ---------------------------------------------------------------------------------------- */
/* Reporting.                                                                                */

static int g_passed = 0;
static int g_failed = 0;

static void check(int ok, const char *name, const char *detail)
{
    if (ok) {
        g_passed += 1;
        printf("PASS %s\n", name);
    } else {
        g_failed += 1;
        printf("FAIL %s%s%s\n", name, detail != NULL ? ": " : "", detail != NULL ? detail : "");
    }
}

static int same(double a, double b) { return !(a < b) && !(a > b); }

/* ---------------------------------------------------------------------------------------- */
/* The valid file.                                                                           */

enum {
    K_MODEL, K_DT, K_DURATION, K_REST, K_KP, K_KD, K_KVS, K_KMC, K_INSIDE_MODE, K_ENTER, K_EXIT,
    K_A_MAX, K_D_MAX, K_T_IN, K_T_OUT, K_REPARAMETERIZE, K_REPLAN, K_MAX_DEFLECTION, K_MAX_RATE,
    K_MAX_HOLD_STEPS, K_PLANT_MAX_DEFLECTION, K_PLANT_MAX_RATE, K_INITIAL_DEFLECTION, K_MAX_ENTRIES,
    K_KL, K_SELF_MOTION_DAMPING, K_MARGIN_IN, K_MARGIN_OUT, K_OUTSIDE_MODE, K_SR_EPS, K_SR_LAMBDA,
    K_SR_H, K_RETIME, K_RETIME_MARGIN, K_RETIME_MIN_RATE, K_RETIME_TIME, K_PATH_DIRECTION, K_PATH_LENGTH,
    K_INITIAL_ARM, K_LOG_EVERY,
    K_PLANT_MASS_SCALE, K_PLANT_COM_OFFSET, K_PLANT_INERTIA_SCALE, K_PLANT_PAYLOAD,
    K_PLANT_STIFFNESS_SCALE, K_PLANT_DAMPING_SCALE, K_PLANT_JOINT_DAMPING_SCALE, K_SENSOR_SEED,
    K_SENSOR_BASE_QUANTUM, K_SENSOR_BASE_NOISE, K_SENSOR_BASE_RATE_QUANTUM, K_SENSOR_BASE_RATE_NOISE,
    K_SENSOR_RATE_QUANTUM, K_SENSOR_RATE_NOISE, K_SENSOR_BASE_DELAY, K_TORQUE_QUANTUM, K_TORQUE_BIAS,
    NKEYS
};

/* In the order of params.h. */
static const char *const KEY_NAMES[NKEYS] = {
    "model", "dt", "duration", "rest", "kp", "kd", "kvs", "kmc", "inside_mode", "enter", "exit",
    "a_max", "d_max", "t_in", "t_out", "reparameterize", "replan", "max_deflection", "max_rate",
    "max_hold_steps", "plant_max_deflection", "plant_max_rate", "initial_deflection", "max_entries",
    "kl", "self_motion_damping", "margin_in", "margin_out", "outside_mode", "sr_eps", "sr_lambda",
    "sr_h", "retime", "retime_margin", "retime_min_rate", "retime_time", "path_direction", "path_length",
    "initial_arm", "log_every",
    "plant_mass_scale", "plant_com_offset", "plant_inertia_scale", "plant_payload",
    "plant_stiffness_scale", "plant_damping_scale", "plant_joint_damping_scale", "sensor_seed",
    "sensor_base_quantum", "sensor_base_noise", "sensor_base_rate_quantum", "sensor_base_rate_noise",
    "sensor_rate_quantum", "sensor_rate_noise", "sensor_base_delay", "torque_quantum", "torque_bias"};

static char g_value[NKEYS][512];

/* "inside_mode must be one of vs, vs_off, mc, ...; got '<got>'": the modes of the generated
 * header, listed as the parser lists them (adding a mode needs no edit here). */
#define MODE_LIST_ITEM(mode, term, name) ", " name
static const char MODE_NAMES_JOINED[] = FBM_MODES(MODE_LIST_ITEM);
#undef MODE_LIST_ITEM

static const char *mode_message(const char *got)
{
    static char out[256];
    (void)snprintf(out, sizeof out, "inside_mode must be one of %s; got '%s'", MODE_NAMES_JOINED + 2, got);
    return out;
}

static double kp_at(int i) { return 10.0 * (double)(i + 1); }
static double kd_at(int i) { return 2.0 * (double)(i + 1); }
static double kvs_at(int i) { return 5.5 + (double)i; }
static double kmc_at(int i) { return 0.25 * (double)(i + 1); }
static double defl_at(int i) { return (i % 2 == 0) ? 0.01 : -0.02; }
static double arm_at(int i) { return 0.1 * (double)(i + 1) - 0.35; }
static double mass_scale_at(int i) { return 0.5 + 0.125 * (double)(i % 7); }
static double com_at(int i) { return 0.0625 * (double)(i % 5) - 0.125; }
static double inertia_scale_at(int i) { return 2.0 - 0.25 * (double)(i % 4); }
static double stiffness_at(int i) { return 0.75 + 0.5 * (double)i; }
static double damping_at(int i) { return 0.5 * (double)i; }
static double joint_damping_at(int i) { return 1.5 + 0.25 * (double)i; }
static double bias_at(int i) { return (i % 2 == 0) ? 0.015625 : -0.03125; }

/* A list of n numbers f(0..n-1), blank-separated (a tab after the first one). */
static void list_text(char *out, size_t cap, int n, double (*f)(int))
{
    size_t len = 0u;
    int i;
    out[0] = '\0';
    for (i = 0; i < n && len < cap; ++i) {
        int w = snprintf(out + len, cap - len, "%s%.17g", i == 0 ? "" : (i == 1 ? "\t" : " "), f(i));
        if (w < 0) {
            break;
        }
        len += (size_t)w;
    }
}

static void init_valid(void)
{
    (void)snprintf(g_value[K_MODEL], sizeof g_value[0], "%s", FBM_MODEL_NAME);
    (void)snprintf(g_value[K_DT], sizeof g_value[0], "0.001");
    (void)snprintf(g_value[K_DURATION], sizeof g_value[0], "2.5");
    (void)snprintf(g_value[K_REST], sizeof g_value[0], "1");
    list_text(g_value[K_KP], sizeof g_value[0], 6, kp_at);
    list_text(g_value[K_KD], sizeof g_value[0], 6, kd_at);
    list_text(g_value[K_KVS], sizeof g_value[0], FBM_NB, kvs_at);
    list_text(g_value[K_KMC], sizeof g_value[0], FBM_NMOM, kmc_at);
    (void)snprintf(g_value[K_INSIDE_MODE], sizeof g_value[0], "mc");
    (void)snprintf(g_value[K_ENTER], sizeof g_value[0], "base_accel");
    (void)snprintf(g_value[K_EXIT], sizeof g_value[0], "time");
    (void)snprintf(g_value[K_A_MAX], sizeof g_value[0], "0.05");
    (void)snprintf(g_value[K_D_MAX], sizeof g_value[0], "1e-3");
    (void)snprintf(g_value[K_T_IN], sizeof g_value[0], "0.2");
    (void)snprintf(g_value[K_T_OUT], sizeof g_value[0], "0.7");
    (void)snprintf(g_value[K_REPARAMETERIZE], sizeof g_value[0], "1");
    (void)snprintf(g_value[K_REPLAN], sizeof g_value[0], "1");
    (void)snprintf(g_value[K_MAX_DEFLECTION], sizeof g_value[0], "0.8");
    (void)snprintf(g_value[K_MAX_RATE], sizeof g_value[0], "60");
    (void)snprintf(g_value[K_MAX_HOLD_STEPS], sizeof g_value[0], "5");
    (void)snprintf(g_value[K_PLANT_MAX_DEFLECTION], sizeof g_value[0], "0.5");
    (void)snprintf(g_value[K_PLANT_MAX_RATE], sizeof g_value[0], "50");
    list_text(g_value[K_INITIAL_DEFLECTION], sizeof g_value[0], FBM_NB, defl_at);
    (void)snprintf(g_value[K_MAX_ENTRIES], sizeof g_value[0], "3");
    (void)snprintf(g_value[K_KL], sizeof g_value[0], "1.5");
    (void)snprintf(g_value[K_SELF_MOTION_DAMPING], sizeof g_value[0], "after_exit");
    (void)snprintf(g_value[K_MARGIN_IN], sizeof g_value[0], "0.002");
    (void)snprintf(g_value[K_MARGIN_OUT], sizeof g_value[0], "0.004");
    (void)snprintf(g_value[K_OUTSIDE_MODE], sizeof g_value[0], "vs");
    (void)snprintf(g_value[K_SR_EPS], sizeof g_value[0], "2");
    (void)snprintf(g_value[K_SR_LAMBDA], sizeof g_value[0], "3.5");
    (void)snprintf(g_value[K_SR_H], sizeof g_value[0], "0.25");
    (void)snprintf(g_value[K_RETIME], sizeof g_value[0], "0");
    (void)snprintf(g_value[K_RETIME_MARGIN], sizeof g_value[0], "1.5");
    (void)snprintf(g_value[K_RETIME_MIN_RATE], sizeof g_value[0], "0.5");
    (void)snprintf(g_value[K_RETIME_TIME], sizeof g_value[0], "0.25");
    (void)snprintf(g_value[K_PATH_DIRECTION], sizeof g_value[0], "0.6 0 -0.8");
    (void)snprintf(g_value[K_PATH_LENGTH], sizeof g_value[0], "0.75");
    list_text(g_value[K_INITIAL_ARM], sizeof g_value[0], FBM_NA, arm_at);
    (void)snprintf(g_value[K_LOG_EVERY], sizeof g_value[0], "7");
    list_text(g_value[K_PLANT_MASS_SCALE], sizeof g_value[0], FBM_NV, mass_scale_at);
    list_text(g_value[K_PLANT_COM_OFFSET], sizeof g_value[0], 3 * FBM_NV, com_at);
    list_text(g_value[K_PLANT_INERTIA_SCALE], sizeof g_value[0], FBM_NV, inertia_scale_at);
    (void)snprintf(g_value[K_PLANT_PAYLOAD], sizeof g_value[0], "12.5");
    list_text(g_value[K_PLANT_STIFFNESS_SCALE], sizeof g_value[0], FBM_NB, stiffness_at);
    list_text(g_value[K_PLANT_DAMPING_SCALE], sizeof g_value[0], FBM_NB, damping_at);
    list_text(g_value[K_PLANT_JOINT_DAMPING_SCALE], sizeof g_value[0], FBM_NA, joint_damping_at);
    (void)snprintf(g_value[K_SENSOR_SEED], sizeof g_value[0], "123456789");
    (void)snprintf(g_value[K_SENSOR_BASE_QUANTUM], sizeof g_value[0], "1e-6");
    (void)snprintf(g_value[K_SENSOR_BASE_NOISE], sizeof g_value[0], "2e-6");
    (void)snprintf(g_value[K_SENSOR_BASE_RATE_QUANTUM], sizeof g_value[0], "3e-5");
    (void)snprintf(g_value[K_SENSOR_BASE_RATE_NOISE], sizeof g_value[0], "4e-4");
    (void)snprintf(g_value[K_SENSOR_RATE_QUANTUM], sizeof g_value[0], "5e-5");
    (void)snprintf(g_value[K_SENSOR_RATE_NOISE], sizeof g_value[0], "6e-4");
    (void)snprintf(g_value[K_SENSOR_BASE_DELAY], sizeof g_value[0], "3");
    (void)snprintf(g_value[K_TORQUE_QUANTUM], sizeof g_value[0], "4.8828125e-4");
    list_text(g_value[K_TORQUE_BIAS], sizeof g_value[0], FBM_NA, bias_at);
}

typedef struct {
    int skip;                  /* key left out, -1 for none */
    int repl;                  /* key whose value is replaced, -1 for none */
    const char *value;         /* its replacement (the text after "key = ") */
    const char *extra;         /* a raw line inserted before the last line, NULL for none */
    const char *eol;           /* "\n" or "\r\n" */
    int decorate;              /* comments, blank lines, tabs, odd spacing */
    int last;                  /* key written last */
    int reverse;               /* keys in reverse order (last still last) */
} render_t;

static render_t plain(void)
{
    render_t r;
    r.skip = -1;
    r.repl = -1;
    r.value = NULL;
    r.extra = NULL;
    r.eol = "\n";
    r.decorate = 1;
    r.last = K_REPLAN;
    r.reverse = 0;
    return r;
}

static size_t append(char *buf, size_t cap, size_t len, const char *s)
{
    size_t n = strlen(s);
    if (len + n + 1u > cap) {
        fprintf(stderr, "test buffer too small\n");
        exit(2);
    }
    memcpy(buf + len, s, n + 1u);
    return len + n;
}

/* The text of a file; returns its length (the buffer is also NUL-terminated). */
static size_t render(char *buf, size_t cap, const render_t *r)
{
    size_t len = 0u;
    int step;
    buf[0] = '\0';
    if (r->decorate) {
        len = append(buf, cap, len, "# SIL parameters (test)");
        len = append(buf, cap, len, r->eol);
        len = append(buf, cap, len, "#");
        len = append(buf, cap, len, r->eol);
        len = append(buf, cap, len, r->eol);
    }
    for (step = 0; step <= NKEYS; ++step) {
        int k;
        const char *v;
        if (step == NKEYS) {
            k = r->last;       /* the last line */
            if (r->extra != NULL) {
                len = append(buf, cap, len, r->extra);
                len = append(buf, cap, len, r->eol);
            }
        } else {
            k = r->reverse ? NKEYS - 1 - step : step;
            if (k == r->last) {
                continue;
            }
        }
        if (k == r->skip) {
            continue;
        }
        v = (k == r->repl) ? r->value : g_value[k];
        if (r->decorate && step < NKEYS && k % 3 == 0) {
            len = append(buf, cap, len, "  ");
            len = append(buf, cap, len, KEY_NAMES[k]);
            len = append(buf, cap, len, " = ");
            len = append(buf, cap, len, v);
        } else if (r->decorate && step < NKEYS && k % 3 == 1) {
            len = append(buf, cap, len, KEY_NAMES[k]);
            len = append(buf, cap, len, "\t=\t");
            len = append(buf, cap, len, v);
            len = append(buf, cap, len, "   # a comment = with # signs 1 2 3");
        } else if (r->decorate && step < NKEYS) {
            len = append(buf, cap, len, KEY_NAMES[k]);
            len = append(buf, cap, len, "=");
            len = append(buf, cap, len, v);
            len = append(buf, cap, len, " \t");
        } else {
            len = append(buf, cap, len, KEY_NAMES[k]);
            len = append(buf, cap, len, " = ");
            len = append(buf, cap, len, v);
        }
        len = append(buf, cap, len, r->eol);
        if (r->decorate && step == NKEYS / 2) {
            len = append(buf, cap, len, "   \t ");
            len = append(buf, cap, len, r->eol);
            len = append(buf, cap, len, "# halfway");
            len = append(buf, cap, len, r->eol);
        }
    }
    return len;
}

/* Line number (from 1) of the n-th line (from 1) whose content starts with `key` then a blank
 * or '='; 0 when there is none. */
static size_t line_of(const char *text, size_t len, const char *key, int nth)
{
    size_t pos = 0u;
    size_t line = 1u;
    size_t klen = strlen(key);
    int found = 0;
    while (pos < len) {
        size_t b = pos;
        while (b < len && (text[b] == ' ' || text[b] == '\t')) {
            ++b;
        }
        if (b + klen < len && memcmp(text + b, key, klen) == 0 &&
            (text[b + klen] == ' ' || text[b + klen] == '\t' || text[b + klen] == '=')) {
            found += 1;
            if (found == nth) {
                return line;
            }
        }
        while (pos < len && text[pos] != '\n') {
            ++pos;
        }
        if (pos < len) {
            ++pos;
        }
        ++line;
    }
    return 0u;
}

/* ---------------------------------------------------------------------------------------- */
/* Calling the parser.                                                                       */

#define ERR_SIZE 512u
#define CANARY 0x5Au
#define CANARY_LEN 16u

typedef struct {
    int rc;
    char err[ERR_SIZE + CANARY_LEN];
    sil_params_t out;
    int untouched;             /* out is still the sentinel */
    int canary_ok;             /* nothing written after err[ERR_SIZE - 1] */
    int terminated;            /* a NUL within err_size */
    int one_line;              /* no '\n' or '\r' in the message */
} result_t;

static void fill_sentinel(sil_params_t *p)
{
    memset(p, 0xA5, sizeof *p);
}

/* Parse `len` bytes of `text` from a heap copy of exactly that size. */
static void run(const char *text, size_t len, size_t err_size, result_t *res)
{
    char *copy = malloc(len > 0u ? len : 1u);
    sil_params_t sentinel;
    size_t i;
    if (copy == NULL) {
        fprintf(stderr, "out of memory\n");
        exit(2);
    }
    if (len > 0u) {
        memcpy(copy, text, len);
    }
    fill_sentinel(&res->out);
    fill_sentinel(&sentinel);
    memset(res->err, CANARY, sizeof res->err);
    res->rc = sil_params_parse(copy, len, &res->out, res->err, err_size);
    free(copy);
    res->untouched = memcmp(&res->out, &sentinel, sizeof sentinel) == 0;
    res->canary_ok = 1;
    for (i = err_size; i < sizeof res->err; ++i) {
        if ((unsigned char)res->err[i] != CANARY) {
            res->canary_ok = 0;
        }
    }
    res->terminated = memchr(res->err, '\0', err_size) != NULL;
    res->one_line = res->terminated && strchr(res->err, '\n') == NULL && strchr(res->err, '\r') == NULL;
}

/* A failure with a message containing `want` (if not NULL). Returns 1 when all holds. */
static int expect_fail(const char *name, const char *text, size_t len, const char *want)
{
    static result_t res;
    char detail[ERR_SIZE + 200];
    int ok;
    run(text, len, ERR_SIZE, &res);
    ok = res.rc == -1 && res.untouched && res.canary_ok && res.terminated && res.one_line &&
         res.err[0] != '\0' && (want == NULL || strstr(res.err, want) != NULL);
    (void)snprintf(detail, sizeof detail, "rc=%d untouched=%d canary=%d nul=%d one_line=%d msg=[%s] want=[%s]",
                   res.rc, res.untouched, res.canary_ok, res.terminated, res.one_line,
                   res.terminated ? res.err : "(unterminated)", want != NULL ? want : "");
    check(ok, name, ok ? NULL : detail);
    if (ok) {
        printf("     -> %s\n", res.err);
    }
    return ok;
}

static int expect_ok(const char *name, const char *text, size_t len, sil_params_t *out)
{
    static result_t res;
    char detail[ERR_SIZE + 100];
    int ok;
    run(text, len, ERR_SIZE, &res);
    ok = res.rc == 0 && res.terminated && res.err[0] == '\0' && res.canary_ok;
    (void)snprintf(detail, sizeof detail, "rc=%d msg=[%s]", res.rc, res.terminated ? res.err : "?");
    check(ok, name, ok ? NULL : detail);
    if (ok && out != NULL) {
        *out = res.out;
    }
    return ok;
}

/* The valid file with one value replaced. */
static size_t with_value(char *buf, size_t cap, int key, const char *value)
{
    render_t r = plain();
    r.repl = key;
    r.value = value;
    return render(buf, cap, &r);
}

/* ---------------------------------------------------------------------------------------- */

static char g_text[16384];
static char g_text2[16384];

static int values_are_valid(const sil_params_t *p)
{
    int i;
    int ok = 1;
    ok = ok && same(p->ctl.dt, 0.001) && same(p->ctl.duration, 2.5) && same(p->rest, 1.0);
    for (i = 0; i < 6; ++i) {
        ok = ok && same(p->ctl.kp[i], kp_at(i)) && same(p->ctl.kd[i], kd_at(i));
    }
    for (i = 0; i < FBM_NB; ++i) {
        ok = ok && same(p->ctl.kvs[i], kvs_at(i)) && same(p->initial_deflection[i], defl_at(i));
    }
    for (i = 0; i < FBM_NMOM; ++i) {
        ok = ok && same(p->ctl.kmc[i], kmc_at(i));
    }
    ok = ok && p->ctl.inside_mode == CTL_MODE_MC && p->ctl.enter == CTL_ENTER_BASE_ACCEL &&
         p->ctl.exit == CTL_EXIT_TIME;
    ok = ok && same(p->ctl.a_max, 0.05) && same(p->ctl.d_max, 1e-3) && same(p->ctl.t_in, 0.2) &&
         same(p->ctl.t_out, 0.7);
    ok = ok && p->ctl.reparameterize == 1 && p->ctl.replan == 1 && p->ctl.max_hold_steps == 5;
    ok = ok && same(p->ctl.max_deflection, 0.8) && same(p->ctl.max_rate, 60.0);
    ok = ok && same(p->plant.max_deflection, 0.5) && same(p->plant.max_rate, 50.0);
    ok = ok && p->ctl.max_entries == 3 && same(p->ctl.kl, 1.5) &&
         p->ctl.self_motion_damping == CTL_DAMP_AFTER_EXIT;
    ok = ok && same(p->ctl.margin_in, 0.002) && same(p->ctl.margin_out, 0.004);
    ok = ok && p->ctl.outside_mode == CTL_MODE_VS && same(p->ctl.sr_eps, 2.0) && same(p->ctl.sr_lambda, 3.5) &&
         same(p->ctl.sr_h, 0.25);
    ok = ok && p->ctl.retime == 0 && same(p->ctl.retime_margin, 1.5) && same(p->ctl.retime_min_rate, 0.5) &&
         same(p->ctl.retime_time, 0.25);
    ok = ok && same(p->ctl.path_direction[0], 0.6) && same(p->ctl.path_direction[1], 0.0) &&
         same(p->ctl.path_direction[2], -0.8) && same(p->ctl.path_length, 0.75);
    for (i = 0; i < FBM_NA; ++i) {
        ok = ok && same(p->initial_arm[i], arm_at(i));
    }
    ok = ok && p->log_every == 7;
    for (i = 0; i < FBM_NV; ++i) {
        ok = ok && same(p->plant_params[FBM_PLANT_MASS_SCALE + i], mass_scale_at(i)) &&
             same(p->plant_params[FBM_PLANT_INERTIA_SCALE + i], inertia_scale_at(i));
    }
    for (i = 0; i < 3 * FBM_NV; ++i) {
        ok = ok && same(p->plant_params[FBM_PLANT_COM_OFFSET + i], com_at(i));
    }
    ok = ok && same(p->plant_params[FBM_PLANT_PAYLOAD], 12.5);
    for (i = 0; i < FBM_NB; ++i) {
        ok = ok && same(p->plant_params[FBM_PLANT_STIFFNESS_SCALE + i], stiffness_at(i)) &&
             same(p->plant_params[FBM_PLANT_DAMPING_SCALE + i], damping_at(i));
    }
    for (i = 0; i < FBM_NA; ++i) {
        ok = ok && same(p->plant_params[FBM_PLANT_JOINT_DAMPING_SCALE + i], joint_damping_at(i)) &&
             same(p->sensors.torque_bias[i], bias_at(i));
    }
    ok = ok && p->sensors.seed == 123456789 && same(p->sensors.base_quantum, 1e-6) &&
         same(p->sensors.base_noise, 2e-6) && same(p->sensors.base_rate_quantum, 3e-5) &&
         same(p->sensors.base_rate_noise, 4e-4) && same(p->sensors.rate_quantum, 5e-5) &&
         same(p->sensors.rate_noise, 6e-4) && p->sensors.base_delay == 3 &&
         same(p->sensors.torque_quantum, 4.8828125e-4);
    return ok;
}

static void test_valid(void)
{
    sil_params_t p;
    render_t r = plain();
    size_t len = render(g_text, sizeof g_text, &r);
    char name[128];

    if (expect_ok("valid file (comments, blank lines, tabs, odd spacing)", g_text, len, &p)) {
        check(values_are_valid(&p), "valid file: every value as written", NULL);
    }
    r.eol = "\r\n";
    len = render(g_text, sizeof g_text, &r);
    if (expect_ok("valid file with CRLF line endings", g_text, len, &p)) {
        check(values_are_valid(&p), "CRLF file: every value as written", NULL);
    }
    r = plain();
    len = render(g_text, sizeof g_text, &r);
    if (expect_ok("valid file without the final newline", g_text, len - 1u, &p)) {
        check(values_are_valid(&p), "no final newline: every value as written", NULL);
    }
    r.eol = "\r\n";
    len = render(g_text, sizeof g_text, &r);
    (void)expect_ok("CRLF file cut after the final CR", g_text, len - 1u, NULL);
    r = plain();
    r.decorate = 0;
    len = render(g_text, sizeof g_text, &r);
    (void)expect_ok("valid file, no decoration", g_text, len, NULL);
    r = plain();
    r.reverse = 1;
    len = render(g_text, sizeof g_text, &r);
    if (expect_ok("valid file, keys in reverse order", g_text, len, &p)) {
        check(values_are_valid(&p), "reverse order: every value as written", NULL);
    }
    /* Accepted spellings and boundaries. */
    {
        static const struct {
            int key;
            const char *value;
        } cases[] = {
            {K_DT, "0.1"}, {K_DT, ".5e-3"}, {K_DT, "5.e-3"}, {K_DT, "+1E-3"}, {K_DT, "1e-6"},
            {K_DURATION, "1e4"}, {K_DURATION, "10000.0"}, {K_REST, "0"}, {K_REST, "-0"},
            {K_REST, "1e4"}, {K_T_IN, "0"}, {K_T_IN, "0.0"}, {K_MAX_HOLD_STEPS, "0"},
            {K_MAX_HOLD_STEPS, "1000000"}, {K_MAX_HOLD_STEPS, "007"}, {K_MAX_HOLD_STEPS, "+3"},
            {K_REPLAN, "0"}, {K_REPLAN, "-0"}, {K_INSIDE_MODE, "mc"}, {K_EXIT, "never"},
            {K_EXIT, "det_above"}, {K_ENTER, "never"}, {K_ENTER, "det_below"},
            {K_ENTER, "time"}, {K_A_MAX, "1e300"}, {K_PLANT_MAX_DEFLECTION, "0.021"},
            {K_ENTER, "margin_below"}, {K_EXIT, "margin_above"}, {K_KL, "0"},
            {K_SELF_MOTION_DAMPING, "never"}, {K_SELF_MOTION_DAMPING, "always"}, {K_MARGIN_OUT, "0.002"},
            {K_MARGIN_OUT, "1"},
            {K_OUTSIDE_MODE, "sr"}, {K_SR_H, "1"}, {K_RETIME_MIN_RATE, "1"},
            {K_PLANT_PAYLOAD, "0"}, {K_PLANT_PAYLOAD, "1e5"}, {K_SENSOR_SEED, "0"},
            {K_SENSOR_SEED, "999999999"}, {K_SENSOR_BASE_DELAY, "0"}, {K_SENSOR_BASE_DELAY, "100"},
            {K_SENSOR_BASE_NOISE, "0"}, {K_SENSOR_RATE_NOISE, "1"}, {K_TORQUE_QUANTUM, "0"},
            {K_TORQUE_QUANTUM, "1"},
        };
        size_t i;
        for (i = 0u; i < sizeof cases / sizeof cases[0]; ++i) {
            len = with_value(g_text, sizeof g_text, cases[i].key, cases[i].value);
            (void)snprintf(name, sizeof name, "accepted: %s = %s", KEY_NAMES[cases[i].key],
                           cases[i].value);
            (void)expect_ok(name, g_text, len, NULL);
        }
    }
    /* All gains zero, initial deflection just inside the plant bound. */
    {
        char zeros[256];
        char inside[256];
        int i;
        zeros[0] = '\0';
        inside[0] = '\0';
        for (i = 0; i < 6; ++i) {
            (void)strcat(zeros, i == 0 ? "0" : " 0");
        }
        len = with_value(g_text, sizeof g_text, K_KP, zeros);
        (void)expect_ok("accepted: kp all 0", g_text, len, NULL);
        for (i = 0; i < FBM_NB; ++i) {
            (void)strcat(inside, i % 2 == 0 ? "-0.4999 " : "0.4999\t");
        }
        len = with_value(g_text, sizeof g_text, K_INITIAL_DEFLECTION, inside);
        (void)expect_ok("accepted: initial_deflection just inside plant_max_deflection", g_text, len, NULL);
    }
}

static void test_empty(void)
{
    static const char only_comments[] = "# nothing\n\n   # more\r\n\t\n#";
    (void)expect_fail("empty text (length 0)", "", 0u, "no entries");
    (void)expect_fail("only comments and blank lines", only_comments, sizeof only_comments - 1u,
                      "no entries");
    (void)expect_fail("a single newline", "\n", 1u, "no entries");
}

static void test_null_args(void)
{
    sil_params_t out;
    sil_params_t sentinel;
    char err[64];
    render_t r = plain();
    size_t len = render(g_text, sizeof g_text, &r);
    int rc;

    fill_sentinel(&out);
    fill_sentinel(&sentinel);
    rc = sil_params_parse(NULL, 10u, &out, err, sizeof err);
    check(rc == -1 && strstr(err, "text is NULL") != NULL && memcmp(&out, &sentinel, sizeof out) == 0,
          "text NULL refused with a message", err);
    rc = sil_params_parse(g_text, len, NULL, err, sizeof err);
    check(rc == -1 && strstr(err, "out is NULL") != NULL, "out NULL refused with a message", err);
    rc = sil_params_parse(g_text, len, &out, NULL, 64u);
    check(rc == -1 && memcmp(&out, &sentinel, sizeof out) == 0, "err NULL refused, out untouched", NULL);
    memset(err, 'x', sizeof err);
    rc = sil_params_parse(g_text, len, &out, err, 0u);
    check(rc == -1 && err[0] == 'x' && memcmp(&out, &sentinel, sizeof out) == 0,
          "err_size 0 refused, nothing written", NULL);
    rc = sil_params_read(NULL, &out, err, sizeof err);
    check(rc == -1 && strstr(err, "path is NULL") != NULL, "read: path NULL refused", err);
    rc = sil_params_read("/nonexistent", NULL, err, sizeof err);
    check(rc == -1 && strstr(err, "out is NULL") != NULL, "read: out NULL refused", err);
    rc = sil_params_read("/nonexistent", &out, NULL, 10u);
    check(rc == -1, "read: err NULL refused", NULL);
}

static void test_small_err(void)
{
    static result_t res;
    size_t sizes[] = {1u, 2u, 8u, 40u};
    size_t i;
    render_t r = plain();
    size_t len;
    char name[96];
    r.extra = "definitely_not_a_key = 1";
    len = render(g_text, sizeof g_text, &r);
    for (i = 0u; i < sizeof sizes / sizeof sizes[0]; ++i) {
        run(g_text, len, sizes[i], &res);
        (void)snprintf(name, sizeof name, "err_size %lu: truncated, NUL-terminated, no overflow",
                       (unsigned long)sizes[i]);
        check(res.rc == -1 && res.canary_ok && res.terminated && strlen(res.err) == sizes[i] - 1u &&
                  res.untouched,
              name, res.terminated ? res.err : "unterminated");
    }
}

static void test_missing(void)
{
    int k;
    char name[96];
    char want[96];
    for (k = 0; k < NKEYS; ++k) {
        render_t r = plain();
        size_t len;
        r.skip = k;
        if (k == K_REPLAN) {
            r.last = K_MAX_HOLD_STEPS;
        }
        len = render(g_text, sizeof g_text, &r);
        (void)snprintf(name, sizeof name, "missing key %s", KEY_NAMES[k]);
        (void)snprintf(want, sizeof want, "missing key '%s'", KEY_NAMES[k]);
        (void)expect_fail(name, g_text, len, want);
    }
    /* Two missing: the first one in the order of params.h is named. */
    {
        render_t r = plain();
        size_t len = render(g_text, sizeof g_text, &r);
        size_t l1 = line_of(g_text, len, "kd", 1);
        size_t l2 = line_of(g_text, len, "max_rate", 1);
        /* Blank both lines out with '#'. */
        size_t pos = 0u;
        size_t line = 1u;
        for (pos = 0u; pos < len; ++pos) {
            if (line == l1 || line == l2) {
                if (g_text[pos] != '\n') {
                    g_text[pos] = '#';
                }
            }
            if (g_text[pos] == '\n') {
                ++line;
            }
        }
        (void)expect_fail("two keys missing: the first in params.h order is named", g_text, len,
                          "missing key 'kd'");
    }
}

static void test_unknown_duplicate(void)
{
    render_t r = plain();
    size_t len;
    size_t l1;
    size_t l2;
    char want[128];

    r.extra = "kq = 1";
    len = render(g_text, sizeof g_text, &r);
    (void)snprintf(want, sizeof want, "line %lu: unknown key 'kq'",
                   (unsigned long)line_of(g_text, len, "kq", 1));
    (void)expect_fail("unknown key", g_text, len, want);
    (void)expect_fail("unknown key lists the keys", g_text, len, "the keys are model, dt,");
    r.extra = "DT = 0.001";
    len = render(g_text, sizeof g_text, &r);
    (void)expect_fail("keys are case-sensitive", g_text, len, "unknown key 'DT'");

    r.extra = "dt = 0.002";
    len = render(g_text, sizeof g_text, &r);
    l1 = line_of(g_text, len, "dt", 1);
    l2 = line_of(g_text, len, "dt", 2);
    (void)snprintf(want, sizeof want, "line %lu: duplicated key 'dt' (first at line %lu)",
                   (unsigned long)l2, (unsigned long)l1);
    (void)expect_fail("duplicated key names both lines", g_text, len, want);
    r.extra = "model = " FBM_MODEL_NAME;
    len = render(g_text, sizeof g_text, &r);
    (void)expect_fail("duplicated model", g_text, len, "duplicated key 'model'");
    r.extra = "initial_deflection = 0 0 0 0 0 0 0 0 0 0 0 0 0 0";
    len = render(g_text, sizeof g_text, &r);
    (void)expect_fail("duplicated list key (even with a wrong count)", g_text, len,
                      "duplicated key 'initial_deflection'");
}

static void test_syntax(void)
{
    render_t r = plain();
    size_t len;
    char longline[3000];
    static const struct {
        const char *line;
        const char *want;
    } cases[] = {
        {"dt 0.001", "expected 'key = value', got 'dt 0.001'"},
        {"= 5", "expected a key before '='"},
        {"  =", "expected a key before '='"},
        {"d t = 1", "malformed key 'd t'"},
        {"dt- = 1", "malformed key 'dt-'"},
        {"[section]", "expected 'key = value'"},
        {"kp: 1 2 3", "expected 'key = value'"},
    };
    size_t i;
    char name[128];
    for (i = 0u; i < sizeof cases / sizeof cases[0]; ++i) {
        r.extra = cases[i].line;
        len = render(g_text, sizeof g_text, &r);
        (void)snprintf(name, sizeof name, "malformed line \"%s\"", cases[i].line);
        (void)expect_fail(name, g_text, len, cases[i].want);
    }
    /* Line too long: a comment and a value. */
    memset(longline, 0, sizeof longline);
    longline[0] = '#';
    memset(longline + 1, 'x', 2000u);
    r.extra = longline;
    len = render(g_text, sizeof g_text, &r);
    (void)expect_fail("comment line longer than the limit", g_text, len, "longer than 1024 characters");
    memset(longline, 0, sizeof longline);
    memcpy(longline, "rest = 1", 8u);
    memset(longline + 8, '0', 1100u);
    r.extra = longline;
    len = render(g_text, sizeof g_text, &r);
    (void)expect_fail("value line longer than the limit", g_text, len, "longer than 1024 characters");
    /* A line of exactly the limit is fine (a long comment). */
    memset(longline, 0, sizeof longline);
    longline[0] = '#';
    memset(longline + 1, 'y', 1023u);
    r.extra = longline;
    len = render(g_text, sizeof g_text, &r);
    (void)expect_ok("comment line of exactly 1024 characters", g_text, len, NULL);
    /* Control characters. */
    r = plain();
    len = render(g_text, sizeof g_text, &r);
    {
        size_t at = (size_t)(strstr(g_text, "duration") - g_text) + 3u;
        char saved = g_text[at];
        char want[64];
        (void)snprintf(want, sizeof want, "line %lu: control character at column",
                       (unsigned long)line_of(g_text, len, "duration", 1));
        g_text[at] = '\0';
        (void)expect_fail("NUL byte inside a line", g_text, len, want);
        g_text[at] = '\r';
        (void)expect_fail("lone CR inside a line", g_text, len, "control character");
        g_text[at] = '\f';
        (void)expect_fail("form feed inside a line", g_text, len, "control character");
        g_text[at] = saved;
    }
    /* UTF-8 byte-order mark. */
    g_text2[0] = (char)0xEF;
    g_text2[1] = (char)0xBB;
    g_text2[2] = (char)0xBF;
    r = plain();
    len = render(g_text2 + 3, sizeof g_text2 - 3u, &r);
    (void)expect_fail("UTF-8 byte-order mark", g_text2, len + 3u, "line 1: the file starts with a UTF-8 byte-order mark");
    /* Non-ASCII text in a comment is fine; in a value it is quoted safely. */
    r.extra = "# d\xC3\xA9j\xC3\xA0 vu";
    len = render(g_text, sizeof g_text, &r);
    (void)expect_ok("UTF-8 text in a comment", g_text, len, NULL);
    len = with_value(g_text, sizeof g_text, K_INSIDE_MODE, "m\xC3\xA7");
    (void)expect_fail("non-ASCII value quoted with '?'", g_text, len, "got 'm?" "?'");
}

static void test_numbers(void)
{
    static const struct {
        int key;
        const char *value;
        const char *want;
    } cases[] = {
        {K_DT, "abc", "dt must be a decimal number"},
        {K_DT, "1.2.3", "dt must be a decimal number"},
        {K_DT, "1e", "dt must be a decimal number"},
        {K_DT, "1e+", "dt must be a decimal number"},
        {K_DT, ".", "dt must be a decimal number"},
        {K_DT, "-", "dt must be a decimal number"},
        {K_DT, "--1", "dt must be a decimal number"},
        {K_DT, "1,0", "dt must be a decimal number"},
        {K_DT, "0.001s", "got '0.001s'"},
        {K_DT, "1e-3x", "got '1e-3x'"},
        {K_DT, "0x1p-10", "got '0x1p-10'"},
        {K_DT, "0x10", "dt must be a decimal number"},
        {K_DT, "nan", "got 'nan'"},
        {K_DT, "NaN", "got 'NaN'"},
        {K_DT, "nan(0x1)", "dt must be a decimal number"},
        {K_A_MAX, "inf", "a_max must be a decimal number"},
        {K_A_MAX, "-inf", "a_max must be a decimal number"},
        {K_A_MAX, "Infinity", "a_max must be a decimal number"},
        {K_A_MAX, "1e999", "a_max is outside the range of a normal double"},
        {K_A_MAX, "1e-400", "a_max is outside the range of a normal double"},
        {K_A_MAX, "1e-310", "a_max is outside the range of a normal double"},
        {K_KP, "1 2 3 nan 5 6", "kp value 4 must be a decimal number"},
        {K_KP, "1, 2, 3, 4, 5, 6", "kp value 1 must be a decimal number"},
        {K_KD, "1 2 3 4 5 inf", "kd value 6 must be a decimal number"},
        {K_REST, "0.00000000000000000000000000000000000000000000000000000000000000001",
         "rest must be a number of at most 64 characters"},
        {K_MAX_HOLD_STEPS, "10.0", "max_hold_steps must be an integer"},
        {K_MAX_HOLD_STEPS, "1e3", "max_hold_steps must be an integer"},
        {K_MAX_HOLD_STEPS, "5x", "max_hold_steps must be an integer"},
        {K_MAX_HOLD_STEPS, "-", "max_hold_steps must be an integer"},
        {K_MAX_HOLD_STEPS, "0x10", "max_hold_steps must be an integer"},
        {K_MAX_HOLD_STEPS, "99999999999999999999", "max_hold_steps has too many digits"},
        {K_REPLAN, "1.0", "replan must be an integer"},
        {K_REPLAN, "true", "replan must be an integer"},
        {K_REPARAMETERIZE, "yes", "reparameterize must be an integer"},
    };
    size_t i;
    char name[160];
    for (i = 0u; i < sizeof cases / sizeof cases[0]; ++i) {
        size_t len = with_value(g_text, sizeof g_text, cases[i].key, cases[i].value);
        char want[200];
        (void)snprintf(name, sizeof name, "bad number: %s = %s", KEY_NAMES[cases[i].key], cases[i].value);
        (void)snprintf(want, sizeof want, "line %lu: %s",
                       (unsigned long)line_of(g_text, len, KEY_NAMES[cases[i].key], 1), cases[i].want);
        if (strncmp(cases[i].want, "got", 3u) == 0) {
            (void)snprintf(want, sizeof want, "%s", cases[i].want);
        }
        (void)expect_fail(name, g_text, len, want);
    }
}

/* n numbers "1 1 1 ...". */
static const char *ones(int n)
{
    static char buf[256];
    int i;
    buf[0] = '\0';
    for (i = 0; i < n && i < 100; ++i) {
        (void)strcat(buf, i == 0 ? "0.001" : " 0.001");
    }
    return buf;
}

static void test_counts(void)
{
    static const struct {
        int key;
        int n;
    } cases[] = {
        {K_KP, 5}, {K_KP, 7}, {K_KP, 0}, {K_KD, 1}, {K_KVS, FBM_NB + 1}, {K_KVS, 0},
        {K_KMC, FBM_NMOM + 1}, {K_KMC, 0}, {K_INITIAL_DEFLECTION, FBM_NB + 1},
        {K_INITIAL_DEFLECTION, 0}, {K_DT, 2}, {K_DT, 0}, {K_MAX_HOLD_STEPS, 2}, {K_REPLAN, 0},
    };
    static const int expected[NKEYS] = {1, 1, 1, 1, 6, 6, FBM_NB, FBM_NMOM, 1, 1, 1, 1, 1, 1, 1,
                                        1, 1, 1, 1, 1, 1, 1, FBM_NB};
    size_t i;
    char name[96];
    char want[128];
    for (i = 0u; i < sizeof cases / sizeof cases[0]; ++i) {
        int k = cases[i].key;
        size_t len = with_value(g_text, sizeof g_text, k, ones(cases[i].n));
        (void)snprintf(name, sizeof name, "wrong count: %s with %d values", KEY_NAMES[k], cases[i].n);
        (void)snprintf(want, sizeof want, "line %lu: %s expects %d value%s, got %d",
                       (unsigned long)line_of(g_text, len, KEY_NAMES[k], 1), KEY_NAMES[k],
                       expected[k], expected[k] == 1 ? "" : "s", cases[i].n);
        (void)expect_fail(name, g_text, len, want);
    }
    {
        size_t len = with_value(g_text, sizeof g_text, K_MODEL, FBM_MODEL_NAME " extra");
        (void)expect_fail("wrong count: model with 2 names", g_text, len, "model expects 1 value, got 2");
        len = with_value(g_text, sizeof g_text, K_INSIDE_MODE, "mc vs");
        (void)expect_fail("wrong count: inside_mode with 2 names", g_text, len,
                          "inside_mode expects 1 value, got 2");
        len = with_value(g_text, sizeof g_text, K_EXIT, "");
        (void)expect_fail("wrong count: exit with nothing", g_text, len, "exit expects 1 value, got 0");
    }
    /* kp exactly as the brief's example. */
    {
        size_t len = with_value(g_text, sizeof g_text, K_KP, "1 2 3 4 5");
        (void)expect_fail("\"kp expects 6 values, got 5\"", g_text, len, "kp expects 6 values, got 5");
    }
}

static void test_types(void)
{
    static const struct {
        int key;
        const char *value;
        const char *want;
    } cases[] = {
        {K_INSIDE_MODE, "fast", NULL},
        {K_INSIDE_MODE, "MC", NULL},
        {K_INSIDE_MODE, "2", NULL},
        {K_INSIDE_MODE, "vs_offf", "got 'vs_offf'"},
        {K_ENTER, "sometimes",
         "enter must be one of never, base_accel, det_below, time, margin_below; got 'sometimes'"},
        {K_ENTER, "det_above", "enter must be one of never, base_accel, det_below, time, margin_below"},
        {K_EXIT, "always", "exit must be one of never, det_above, time, margin_above; got 'always'"},
        {K_EXIT, "base_accel", "exit must be one of never, det_above, time, margin_above"},
        {K_SELF_MOTION_DAMPING, "sometimes",
         "self_motion_damping must be one of never, after_exit, always; got 'sometimes'"},
        {K_KP, "1 2 x 4 5 6", "kp value 3 must be a decimal number"},
    };
    size_t i;
    char name[160];
    char want[300];
    for (i = 0u; i < sizeof cases / sizeof cases[0]; ++i) {
        size_t len = with_value(g_text, sizeof g_text, cases[i].key, cases[i].value);
        const char *expected = cases[i].want != NULL ? cases[i].want : mode_message(cases[i].value);
        (void)snprintf(name, sizeof name, "wrong type: %s = %s", KEY_NAMES[cases[i].key], cases[i].value);
        (void)snprintf(want, sizeof want, "line %lu: %s",
                       (unsigned long)line_of(g_text, len, KEY_NAMES[cases[i].key], 1), expected);
        if (strncmp(expected, "got", 3u) == 0) {
            (void)snprintf(want, sizeof want, "%s", expected);
        }
        (void)expect_fail(name, g_text, len, want);
    }
}

/* The checks of params.h that involve the length of the run and the guards (duration 2.5 s,
 * rest 1 s, t_in 0.2 s, max_deflection 0.8, plant_max_deflection 0.5, max_rate 60, plant_max_rate
 * 50 in the valid file). */
static void test_run_length_and_guards(void)
{
    static const struct {
        int key;
        const char *value;
        const char *want;
    } cases[] = {
        {K_MAX_DEFLECTION, "0.4", "max_deflection must be >= plant_max_deflection ('0.5' at line"},
        {K_MAX_DEFLECTION, "0.5", NULL},
        {K_MAX_RATE, "49.9", "max_rate must be >= plant_max_rate ('50' at line"},
        {K_MAX_RATE, "50", NULL},
    };
    size_t i, len;
    char name[160];
    /* t_in before the end, with t_out after it (allowed: the run ends inside) */
    (void)snprintf(g_value[K_T_OUT], sizeof g_value[0], "100");
    len = with_value(g_text, sizeof g_text, K_T_IN, "3.5");
    (void)expect_fail("run length: t_in = 3.5 at the end", g_text, len,
                      "t_in must be before the end of the run (duration + rest); got '3.5'");
    len = with_value(g_text, sizeof g_text, K_T_IN, "3.49");
    (void)expect_ok("run length: t_in = 3.49 before the end, t_out = 100 after it", g_text, len, NULL);
    init_valid();
    for (i = 0u; i < sizeof cases / sizeof cases[0]; ++i) {
        len = with_value(g_text, sizeof g_text, cases[i].key, cases[i].value);
        (void)snprintf(name, sizeof name, "run length and guards: %s = %s", KEY_NAMES[cases[i].key], cases[i].value);
        if (cases[i].want == NULL) {
            (void)expect_ok(name, g_text, len, NULL);
        } else {
            (void)expect_fail(name, g_text, len, cases[i].want);
        }
    }
    {   /* dt longer than the motion */
        render_t r = plain();
        r.repl = K_DURATION;
        r.value = "0.05";
        r.extra = NULL;
        (void)snprintf(g_value[K_DT], sizeof g_value[0], "0.06");
        len = render(g_text, sizeof g_text, &r);
        (void)expect_fail("run length: dt = 0.06 > duration = 0.05", g_text, len, "dt must be <= duration ('0.05' at line");
        init_valid();
    }
    {   /* the step count: 1e4 + 1e4 s at 1e-4 s is 2e8 steps */
        render_t r = plain();
        r.repl = K_DURATION;
        r.value = "1e4";
        (void)snprintf(g_value[K_REST], sizeof g_value[0], "1e4");
        (void)snprintf(g_value[K_DT], sizeof g_value[0], "1e-4");
        len = render(g_text, sizeof g_text, &r);
        (void)expect_fail("run length: 2e8 steps", g_text, len,
                          "dt = '1e-4' gives more than 1e8 steps over duration + rest");
        (void)snprintf(g_value[K_DT], sizeof g_value[0], "2e-4");
        len = render(g_text, sizeof g_text, &r);
        (void)expect_ok("run length: 1e8 steps exactly", g_text, len, NULL);
        init_valid();
    }
    {   /* |initial_deflection| < max_deflection: reported before the guard's own bound */
        char list[256];
        int j;
        list[0] = '\0';
        for (j = 0; j < FBM_NB; ++j) {
            (void)strcat(list, j == 0 ? "" : " ");
            (void)strcat(list, j + 1 == FBM_NB ? "0.45" : "0");
        }
        (void)snprintf(g_value[K_MAX_DEFLECTION], sizeof g_value[0], "0.45");
        len = with_value(g_text, sizeof g_text, K_INITIAL_DEFLECTION, list);
        (void)expect_fail("initial_deflection at the controller's guard", g_text, len,
                          "must satisfy |x| < max_deflection ('0.45'");
        init_valid();
    }
}

static void test_ranges(void)
{
    static const struct {
        int key;
        const char *value;
        const char *want;
    } cases[] = {
        {K_DT, "0", "dt must be in [1e-6, 0.1] s; got '0'"},
        {K_DT, "-0", "dt must be in [1e-6, 0.1] s"},
        {K_DT, "-0.001", "dt must be in [1e-6, 0.1] s"},
        {K_DT, "9.99e-7", "dt must be in [1e-6, 0.1] s; got '9.99e-7'"},
        {K_DT, "1e-19", "dt must be in [1e-6, 0.1] s; got '1e-19'"},
        {K_DT, "0.1000001", "dt must be in [1e-6, 0.1] s; got '0.1000001'"},
        {K_DURATION, "0", "duration must be in (0, 1e4] s"},
        {K_DURATION, "10000.001", "duration must be in (0, 1e4] s"},
        {K_REST, "-1e-9", "rest must be in [0, 1e4] s"},
        {K_REST, "1e5", "rest must be in [0, 1e4] s"},
        {K_KP, "1 2 3 -1 5 6", "kp value 4 must be >= 0; got '-1'"},
        {K_KD, "-0.5 2 3 4 5 6", "kd value 1 must be >= 0"},
        {K_A_MAX, "0", "a_max must be > 0"},
        {K_A_MAX, "-1", "a_max must be > 0"},
        {K_D_MAX, "0", "d_max must be > 0"},
        {K_T_IN, "-0.1", "t_in must be >= 0 s"},
        {K_REPARAMETERIZE, "2", "reparameterize must be 0 or 1; got '2'"},
        {K_REPARAMETERIZE, "-1", "reparameterize must be 0 or 1"},
        {K_REPLAN, "2", "replan must be 0 or 1"},
        {K_MAX_DEFLECTION, "0", "max_deflection must be > 0"},
        {K_MAX_RATE, "-3", "max_rate must be > 0"},
        {K_MAX_HOLD_STEPS, "-1", "max_hold_steps must be in [0, 1000000]; got '-1'"},
        {K_MAX_HOLD_STEPS, "1000001", "max_hold_steps must be in [0, 1000000]"},
        {K_PLANT_MAX_DEFLECTION, "0", "plant_max_deflection must be > 0"},
        {K_PLANT_MAX_RATE, "-50", "plant_max_rate must be > 0"},
        {K_KL, "-0.5", "kl must be >= 0 (1/s)"},
        {K_MARGIN_IN, "0", "margin_in must be in (0, 1]"},
        {K_MARGIN_IN, "1.5", "margin_in must be in (0, 1]"},
        {K_MARGIN_OUT, "1.01", "margin_out must be in [margin_in, 1]"},
        {K_SR_EPS, "-1", "sr_eps must be >= 0 (times the margin at the start)"},
        {K_SR_H, "1.5", "sr_h must be in [0, 1]"},
        {K_RETIME, "2", "retime must be 0 or 1"},
        {K_RETIME_MIN_RATE, "0", "retime_min_rate must be in (0, 1]"},
        {K_RETIME_TIME, "0", "retime_time must be > 0 s"},
        {K_PATH_LENGTH, "0", "path_length must be in (0, 1e3] m"},
        {K_LOG_EVERY, "-1", "log_every must be in [0, 1000000]"},
        {K_LOG_EVERY, "1.5", "log_every must be an integer"},
        {K_PATH_DIRECTION, "0 2 0", "path_direction value 2 must be in [-1, 1], together a unit vector"},
        {K_PLANT_PAYLOAD, "-1", "plant_payload must be in [0, 1e5] kg; got '-1'"},
        {K_PLANT_PAYLOAD, "100001", "plant_payload must be in [0, 1e5] kg"},
        {K_SENSOR_SEED, "-1", "sensor_seed must be in [0, 999999999]; got '-1'"},
        {K_SENSOR_SEED, "1.5", "sensor_seed must be an integer"},
        {K_SENSOR_BASE_QUANTUM, "-1e-9", "sensor_base_quantum must be in [0, 1]"},
        {K_SENSOR_BASE_NOISE, "1.5", "sensor_base_noise must be in [0, 1]; got '1.5'"},
        {K_SENSOR_BASE_RATE_QUANTUM, "2", "sensor_base_rate_quantum must be in [0, 1]"},
        {K_SENSOR_BASE_RATE_NOISE, "-0.1", "sensor_base_rate_noise must be in [0, 1]"},
        {K_SENSOR_RATE_QUANTUM, "-1", "sensor_rate_quantum must be in [0, 1]"},
        {K_SENSOR_RATE_NOISE, "nan", "sensor_rate_noise must be a decimal number"},
        {K_SENSOR_BASE_DELAY, "101", "sensor_base_delay must be in [0, 100] steps; got '101'"},
        {K_SENSOR_BASE_DELAY, "-1", "sensor_base_delay must be in [0, 100] steps"},
        {K_TORQUE_QUANTUM, "1.01", "torque_quantum must be in [0, 1] (times the torque limit)"},
    };
    size_t i;
    char name[160];
    char want[200];
    char list[256];
    int j;
    for (i = 0u; i < sizeof cases / sizeof cases[0]; ++i) {
        size_t len = with_value(g_text, sizeof g_text, cases[i].key, cases[i].value);
        (void)snprintf(name, sizeof name, "out of range: %s = %s", KEY_NAMES[cases[i].key], cases[i].value);
        (void)snprintf(want, sizeof want, "line %lu: %s",
                       (unsigned long)line_of(g_text, len, KEY_NAMES[cases[i].key], 1), cases[i].want);
        (void)expect_fail(name, g_text, len, want);
    }
    /* The model-sized lists: the last entry negative. */
    {
        static const int keys[] = {K_KVS, K_KMC};
        size_t q;
        for (q = 0u; q < 2u; ++q) {
            int n = keys[q] == K_KVS ? FBM_NB : FBM_NMOM;
            size_t len;
            list[0] = '\0';
            for (j = 0; j < n; ++j) {
                (void)strcat(list, j + 1 == n ? " -2" : " 1");
            }
            len = with_value(g_text, sizeof g_text, keys[q], list);
            (void)snprintf(name, sizeof name, "out of range: %s last entry -2", KEY_NAMES[keys[q]]);
            if (n == 1) {
                (void)snprintf(want, sizeof want, "%s must be >= 0; got '-2'", KEY_NAMES[keys[q]]);
            } else {
                (void)snprintf(want, sizeof want, "%s value %d must be >= 0; got '-2'", KEY_NAMES[keys[q]], n);
            }
            (void)expect_fail(name, g_text, len, want);
        }
    }
    /* The plant's and the sensors' lists: one entry out of its range (the last, or the first). */
    {
        static const struct {
            int key;
            int n;
            int last;          /* the bad entry is the last one (else the first) */
            const char *bad;
            const char *expect;
        } lists[] = {
            {K_PLANT_MASS_SCALE, FBM_NV, 1, "0.05", "in [0.1, 10]"},
            {K_PLANT_MASS_SCALE, FBM_NV, 0, "10.5", "in [0.1, 10]"},
            {K_PLANT_COM_OFFSET, 3 * FBM_NV, 1, "-10.5", "in [-10, 10] m"},
            {K_PLANT_INERTIA_SCALE, FBM_NV, 0, "0", "in [0.1, 10]"},
            {K_PLANT_STIFFNESS_SCALE, FBM_NB, 1, "0.09", "in [0.1, 10]"},
            {K_PLANT_DAMPING_SCALE, FBM_NB, 1, "-0.5", "in [0, 10]"},
            {K_PLANT_JOINT_DAMPING_SCALE, FBM_NA, 1, "11", "in [0, 10]"},
            {K_TORQUE_BIAS, FBM_NA, 1, "-1.5", "in [-1, 1] (times the torque limit)"},
        };
        size_t q;
        for (q = 0u; q < sizeof lists / sizeof lists[0]; ++q) {
            int n = lists[q].n;
            int at = lists[q].last ? n : 1;
            size_t len;
            list[0] = '\0';
            for (j = 1; j <= n; ++j) {
                (void)strcat(list, j == 1 ? "" : " ");
                (void)strcat(list, j == at ? lists[q].bad : "1");
            }
            len = with_value(g_text, sizeof g_text, lists[q].key, list);
            (void)snprintf(name, sizeof name, "out of range: %s entry %d = %s", KEY_NAMES[lists[q].key], at,
                           lists[q].bad);
            if (n == 1) {
                (void)snprintf(want, sizeof want, "line %lu: %s must be %s; got '%s'",
                               (unsigned long)line_of(g_text, len, KEY_NAMES[lists[q].key], 1),
                               KEY_NAMES[lists[q].key], lists[q].expect, lists[q].bad);
            } else {
                (void)snprintf(want, sizeof want, "line %lu: %s value %d must be %s; got '%s'",
                               (unsigned long)line_of(g_text, len, KEY_NAMES[lists[q].key], 1),
                               KEY_NAMES[lists[q].key], at, lists[q].expect, lists[q].bad);
            }
            (void)expect_fail(name, g_text, len, want);
        }
        /* A list of the wrong length: the layout's length is named. */
        {
            size_t len = with_value(g_text, sizeof g_text, K_PLANT_COM_OFFSET, ones(FBM_NV));
            (void)snprintf(want, sizeof want, "plant_com_offset expects %d values, got %d", 3 * FBM_NV, FBM_NV);
            (void)expect_fail("wrong count: plant_com_offset with FBM_NV values", g_text, len, want);
            len = with_value(g_text, sizeof g_text, K_TORQUE_BIAS, ones(FBM_NA + 1));
            (void)snprintf(want, sizeof want, "torque_bias expects %d values, got %d", FBM_NA, FBM_NA + 1);
            (void)expect_fail("wrong count: torque_bias with FBM_NA + 1 values", g_text, len, want);
        }
    }
    /* Cross-key: t_out > t_in. */
    {
        size_t len = with_value(g_text, sizeof g_text, K_T_OUT, "0.2");
        (void)snprintf(want, sizeof want, "line %lu: t_out must be > t_in ('0.2' at line %lu); got '0.2'",
                       (unsigned long)line_of(g_text, len, "t_out", 1),
                       (unsigned long)line_of(g_text, len, "t_in", 1));
        (void)expect_fail("out of range: t_out = t_in", g_text, len, want);
        len = with_value(g_text, sizeof g_text, K_T_OUT, "0.1");
        (void)expect_fail("out of range: t_out < t_in", g_text, len, "t_out must be > t_in");
        len = with_value(g_text, sizeof g_text, K_T_OUT, "-5");
        (void)expect_fail("out of range: t_out negative", g_text, len, "t_out must be > t_in");
    }
    /* The controller's table check: the path direction must be a unit vector. */
    {
        size_t len = with_value(g_text, sizeof g_text, K_PATH_DIRECTION, "0.6 0 0.6");
        (void)expect_fail("table check: path_direction not a unit vector", g_text, len,
                          "path_direction must be a unit vector");
    }
    /* Cross-key: margin_out >= margin_in (0.002 in the valid file). */
    {
        size_t len = with_value(g_text, sizeof g_text, K_MARGIN_OUT, "0.0019");
        (void)snprintf(want, sizeof want, "line %lu: margin_out must be >= margin_in ('0.002' at line %lu); "
                       "got '0.0019'", (unsigned long)line_of(g_text, len, "margin_out", 1),
                       (unsigned long)line_of(g_text, len, "margin_in", 1));
        (void)expect_fail("out of range: margin_out < margin_in", g_text, len, want);
    }
    /* Cross-key: |initial_deflection| < plant_max_deflection (0.5 in the valid file). */
    {
        static const char *const bad[] = {"0.5", "-0.5", "0.6", "-7"};
        size_t b;
        for (b = 0u; b < sizeof bad / sizeof bad[0]; ++b) {
            size_t len;
            list[0] = '\0';
            for (j = 0; j < FBM_NB; ++j) {
                (void)strcat(list, j == 0 ? "" : " ");
                (void)strcat(list, j + 1 == FBM_NB ? bad[b] : "0");
            }
            len = with_value(g_text, sizeof g_text, K_INITIAL_DEFLECTION, list);
            (void)snprintf(name, sizeof name, "out of range: initial_deflection last entry %s", bad[b]);
            (void)snprintf(want, sizeof want,
                           "line %lu: initial_deflection%s must satisfy |x| < plant_max_deflection ('0.5' at line %lu); got '%s'",
                           (unsigned long)line_of(g_text, len, "initial_deflection", 1),
                           FBM_NB > 1 ? " value" : "", (unsigned long)line_of(g_text, len, "plant_max_deflection", 1),
                           bad[b]);
            if (FBM_NB > 1) {
                (void)snprintf(want, sizeof want, "must satisfy |x| < plant_max_deflection ('0.5' at line %lu); got '%s'",
                               (unsigned long)line_of(g_text, len, "plant_max_deflection", 1), bad[b]);
            }
            (void)expect_fail(name, g_text, len, want);
        }
        /* The bound is checked after all keys: a smaller plant bound makes the valid deflection bad. */
        {
            size_t len = with_value(g_text, sizeof g_text, K_PLANT_MAX_DEFLECTION, "0.005");
            (void)expect_fail("initial_deflection checked against a later-changed plant bound",
                              g_text, len, "must satisfy |x| < plant_max_deflection ('0.005'");
        }
    }
    test_run_length_and_guards();
    /* ctl_params_check's own rule (not in params.h): reparameterize needs inside_mode = mc. */
    {
        size_t len = with_value(g_text, sizeof g_text, K_INSIDE_MODE, "vs");
        (void)expect_fail("ctl_params_check failure reported", g_text, len,
                          "controller's table check failed: reparameterize needs inside_mode = mc");
    }
}

static void test_model(void)
{
    size_t len = with_value(g_text, sizeof g_text, K_MODEL, "another_model");
    char want[160];
    (void)snprintf(want, sizeof want, "line %lu: this binary is built for model '%s', the file is for 'another_model'",
                   (unsigned long)line_of(g_text, len, "model", 1), FBM_MODEL_NAME);
    (void)expect_fail("model mismatch", g_text, len, want);
    len = with_value(g_text, sizeof g_text, K_MODEL, FBM_MODEL_NAME "x");
    (void)expect_fail("model mismatch (longer name)", g_text, len, "this binary is built for model");
    /* A file of another model also has other list lengths: the model is still what is reported. */
    {
        render_t r = plain();
        char bad_list[256];
        (void)snprintf(bad_list, sizeof bad_list, "%s", ones(FBM_NB + 3));
        r.repl = K_KVS;
        r.value = bad_list;
        r.extra = "model = another_model";
        r.skip = K_MODEL;
        len = render(g_text, sizeof g_text, &r);
        (void)expect_fail("model mismatch reported before the wrong counts it causes", g_text, len,
                          "the file is for 'another_model'");
    }
}

/* Every cut of the valid file: only the full text (or without its final line ending) parses. */
static void test_truncation(void)
{
    static const char *const eols[] = {"\n", "\r\n"};
    size_t e;
    static result_t res;
    char name[128];
    for (e = 0u; e < 2u; ++e) {
        render_t r = plain();
        size_t len;
        size_t cut;
        size_t bad = 0u;
        size_t first_bad = 0u;
        size_t eol_len = strlen(eols[e]);
        r.eol = eols[e];
        len = render(g_text, sizeof g_text, &r);
        for (cut = 0u; cut <= len; ++cut) {
            int must_parse = cut >= len - eol_len;
            int ok;
            run(g_text, cut, ERR_SIZE, &res);
            if (must_parse) {
                ok = res.rc == 0;
            } else {
                ok = res.rc == -1 && res.untouched && res.canary_ok && res.terminated &&
                     res.one_line && res.err[0] != '\0';
            }
            if (!ok) {
                if (bad == 0u) {
                    first_bad = cut;
                }
                ++bad;
            }
        }
        (void)snprintf(name, sizeof name, "truncation (%s): all %lu cut points parse only when complete, else a message",
                       e == 0u ? "LF" : "CRLF", (unsigned long)(len + 1u));
        {
            char detail[64];
            (void)snprintf(detail, sizeof detail, "%lu bad cuts, first at %lu", (unsigned long)bad,
                           (unsigned long)first_bad);
            check(bad == 0u, name, bad == 0u ? NULL : detail);
        }
    }
    /* A few cut points with their message. */
    {
        render_t r = plain();
        size_t len = render(g_text, sizeof g_text, &r);
        size_t at_kp = (size_t)(strstr(g_text, "kp") - g_text);
        (void)expect_fail("cut at 1 byte", g_text, 1u, "no entries");
        (void)expect_fail("cut in the header comment", g_text, 10u, "no entries");
        (void)expect_fail("cut just before kp", g_text, at_kp, "missing key 'kp'");
        (void)expect_fail("cut inside 'replan = 1' (value gone)", g_text, len - 2u,
                          "replan expects 1 value, got 0");
        (void)expect_fail("cut inside the last key", g_text, len - 8u, "expected 'key = value', got 'rep'");
    }
    /* A list cut in the middle: a wrong count. */
    {
        render_t r = plain();
        size_t len;
        char *p;
        r.last = K_KP;
        r.decorate = 0;
        len = render(g_text, sizeof g_text, &r);
        p = strstr(g_text, "kp = ");
        if (p != NULL) {
            char *last_blank = strrchr(p, ' ');
            size_t cut = last_blank != NULL ? (size_t)(last_blank - g_text) : len;
            (void)expect_fail("cut in the middle of the kp list", g_text, cut, "kp expects 6 values, got 5");
        } else {
            check(0, "cut in the middle of the kp list", "kp line not found");
        }
    }
}

/* ---------------------------------------------------------------------------------------- */
/* sil_params_read.                                                                          */

static int write_file(const char *path, const char *data, size_t len)
{
    FILE *f = fopen(path, "wb");
    size_t w;
    if (f == NULL) {
        return -1;
    }
    w = fwrite(data, 1u, len, f);
    if (fclose(f) != 0 || w != len) {
        return -1;
    }
    return 0;
}

static char g_big[70000];

static void test_read(void)
{
    static const char path[] = "/tmp/test_params_input.txt";
    sil_params_t out;
    sil_params_t sentinel;
    char err[256];
    render_t r = plain();
    size_t len = render(g_text, sizeof g_text, &r);
    int rc;
    size_t pad;

    check(write_file(path, g_text, len) == 0, "read: test file written", NULL);
    rc = sil_params_read(path, &out, err, sizeof err);
    check(rc == 0 && err[0] == '\0' && values_are_valid(&out), "read: valid file", err);

    fill_sentinel(&out);
    fill_sentinel(&sentinel);
    rc = sil_params_read("/nonexistent/dir/params.txt", &out, err, sizeof err);
    check(rc == -1 && strstr(err, "cannot open parameter file '/nonexistent/dir/params.txt'") != NULL &&
              memcmp(&out, &sentinel, sizeof out) == 0,
          "read: missing file", err);
    printf("     -> %s\n", err);
    rc = sil_params_read("/tmp", &out, err, sizeof err);
    check(rc == -1 && strstr(err, "cannot") != NULL && memcmp(&out, &sentinel, sizeof out) == 0,
          "read: a directory", err);
    printf("     -> %s\n", err);

    /* Exactly 65536 bytes: accepted. The valid text followed by comment lines. */
    memcpy(g_big, g_text, len);
    for (pad = len; pad < 65536u; ++pad) {
        g_big[pad] = ((pad - len) % 64u == 63u || pad == 65535u) ? '\n' : '#';
    }
    check(write_file(path, g_big, 65536u) == 0, "read: 65536-byte file written", NULL);
    rc = sil_params_read(path, &out, err, sizeof err);
    check(rc == 0, "read: a file of exactly 65536 bytes is accepted", err);
    /* 65537 bytes: refused. */
    g_big[65536] = '\n';
    check(write_file(path, g_big, 65537u) == 0, "read: 65537-byte file written", NULL);
    fill_sentinel(&out);
    rc = sil_params_read(path, &out, err, sizeof err);
    check(rc == -1 && strstr(err, "is larger than 65536 bytes") != NULL &&
              memcmp(&out, &sentinel, sizeof out) == 0,
          "read: a file larger than 65536 bytes is refused", err);
    printf("     -> %s\n", err);
    /* A parse error comes through. */
    len = with_value(g_text, sizeof g_text, K_INSIDE_MODE, "fast");
    check(write_file(path, g_text, len) == 0, "read: bad file written", NULL);
    rc = sil_params_read(path, &out, err, sizeof err);
    check(rc == -1 && strstr(err, mode_message("fast")) != NULL,
          "read: parse error passed through", err);
    /* Empty file. */
    check(write_file(path, "", 0u) == 0, "read: empty file written", NULL);
    rc = sil_params_read(path, &out, err, sizeof err);
    check(rc == -1 && strstr(err, "no entries") != NULL, "read: empty file", err);
    (void)remove(path);
}

/* ---------------------------------------------------------------------------------------- */
/* Mutations.                                                                                */

static unsigned long g_lcg = 12345u;

static unsigned long lcg(void)
{
    g_lcg = (g_lcg * 1103515245ul + 12345ul) & 0x7FFFFFFFul;
    return g_lcg >> 8;
}

static char interesting_byte(void)
{
    static const char set[] = "0123456789 \t=#\n\r.eE+-_xnaifv,";
    unsigned long r = lcg() % 4u;
    if (r == 0u) {
        return (char)(unsigned char)(lcg() % 256u);
    }
    return set[lcg() % (sizeof set - 1u)];
}

static char g_mut[20000];

static void test_mutations(void)
{
    static result_t res;
    render_t r = plain();
    size_t base_len = render(g_text, sizeof g_text, &r);
    long iter;
    long bad = 0;
    long parsed = 0;
    long first_bad = -1;
    char detail[ERR_SIZE + 64];
    detail[0] = '\0';
    for (iter = 0; iter < 20000; ++iter) {
        size_t len = base_len;
        unsigned long nmut = 1u + lcg() % 4u;
        unsigned long k;
        int ok;
        memcpy(g_mut, g_text, base_len);
        for (k = 0u; k < nmut; ++k) {
            unsigned long op = lcg() % 4u;
            size_t pos = len > 0u ? (size_t)(lcg() % len) : 0u;
            if (op == 0u && len > 0u) {                   /* flip a byte */
                g_mut[pos] = interesting_byte();
            } else if (op == 1u && len + 1u < sizeof g_mut) { /* insert */
                memmove(g_mut + pos + 1u, g_mut + pos, len - pos);
                g_mut[pos] = interesting_byte();
                ++len;
            } else if (op == 2u && len > 0u) {            /* delete */
                memmove(g_mut + pos, g_mut + pos + 1u, len - pos - 1u);
                --len;
            } else if (len > 0u) {                         /* cut */
                len = pos;
            }
        }
        run(g_mut, len, ERR_SIZE, &res);
        if (res.rc == 0) {
            const char *what = NULL;
            int j;
            int inside = 1;
            ++parsed;
            for (j = 0; j < FBM_NB; ++j) {
                inside = inside && res.out.initial_deflection[j] < res.out.plant.max_deflection &&
                         res.out.initial_deflection[j] > -res.out.plant.max_deflection;
            }
            ok = res.terminated && res.err[0] == '\0' && ctl_params_check(&res.out.ctl, &what) == CTL_OK &&
                 inside && res.out.rest >= 0.0 && res.out.rest <= 1e4 && res.out.plant.max_rate > 0.0;
        } else {
            ok = res.rc == -1 && res.untouched && res.canary_ok && res.terminated && res.one_line &&
                 res.err[0] != '\0';
        }
        if (!ok) {
            if (first_bad < 0) {
                first_bad = iter;
                (void)snprintf(detail, sizeof detail, "iteration %ld: rc=%d msg=[%s]", iter, res.rc,
                               res.terminated ? res.err : "?");
            }
            ++bad;
        }
    }
    printf("     mutations: %ld parsed, %ld refused\n", parsed, 20000L - parsed);
    check(bad == 0, "20000 random mutations: success or a one-line message, table untouched on failure",
          bad == 0 ? NULL : detail);
}

int main(void)
{
    init_valid();
    test_valid();
    test_empty();
    test_null_args();
    test_small_err();
    test_missing();
    test_unknown_duplicate();
    test_syntax();
    test_numbers();
    test_counts();
    test_types();
    test_ranges();
    test_model();
    test_truncation();
    test_read();
    test_mutations();
    printf("%d passed, %d failed\n", g_passed, g_failed);
    return g_failed == 0 ? 0 : 1;
}
