/* The software-in-the-loop parameter file: a line-oriented `key = value...` parser (params.h).
 *
 * Two passes over the text, no heap, no recursion, every loop bounded by the length of the
 * text, a line or a token:
 *   1. a pre-scan for the first well-formed `model = <name>` line, so that a file written for
 *      another model is reported as such rather than as a wrong number of values;
 *   2. the main pass: every line is checked (characters, length, `key = value` shape, known
 *      key, not seen before, number and type of values, range) into a local copy of the table;
 *      then the cross-key checks (missing keys in the order of params.h, t_out > t_in,
 *      |initial_deflection| < plant_max_deflection) and ctl_params_check.
 * The first error stops the parse; only then is the copy given to the caller. */
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "params.h"

#define PARAMS_LINE_MAX 1024u          /* bytes per line, without the line ending */
#define PARAMS_NUMBER_MAX 64u          /* characters of one number */
#define PARAMS_INT_DIGITS 9u           /* significant digits of an integer (fits in a long) */
#define PARAMS_ECHO_MAX 40u            /* characters of the file quoted in a message */
#define PARAMS_FILE_MAX 65536u         /* bytes of a file read by sil_params_read */

/* ---------------------------------------------------------------------------------------- */
/* Messages: a bounded, always NUL-terminated builder (no varargs, truncates silently).      */

typedef struct {
    char *buf;
    size_t size;                       /* > 0 */
    size_t len;                        /* < size */
} msg_t;

static void msg_begin(msg_t *m, char *buf, size_t size)
{
    m->buf = buf;
    m->size = size;
    m->len = 0u;
    m->buf[0] = '\0';
}

static void msg_char(msg_t *m, char c)
{
    if (m->len + 1u < m->size) {
        m->buf[m->len] = c;
        m->len += 1u;
        m->buf[m->len] = '\0';
    }
}

static void msg_str(msg_t *m, const char *s)
{
    size_t i;
    if (s == NULL) {
        return;
    }
    for (i = 0u; s[i] != '\0' && m->len + 1u < m->size; ++i) {
        msg_char(m, s[i]);
    }
}

static void msg_size(msg_t *m, size_t v)
{
    char digits[24];
    size_t n = 0u;
    size_t x = v;
    size_t i;
    for (i = 0u; i < sizeof digits; ++i) {
        digits[n] = "0123456789"[x % 10u];
        n += 1u;
        x /= 10u;
        if (x == 0u) {
            break;
        }
    }
    for (i = n; i > 0u; --i) {
        msg_char(m, digits[i - 1u]);
    }
}

/* Text of the file, quoted: printable ASCII kept, anything else shown as '?', long text cut. */
static void msg_quote(msg_t *m, const char *s, size_t n)
{
    size_t i;
    msg_char(m, '\'');
    for (i = 0u; i < n && i < PARAMS_ECHO_MAX; ++i) {
        unsigned char c = (unsigned char)s[i];
        msg_char(m, (c >= 0x20u && c < 0x7Fu) ? (char)c : '?');
    }
    if (n > PARAMS_ECHO_MAX) {
        msg_str(m, "...");
    }
    msg_char(m, '\'');
}

static void msg_line(msg_t *m, size_t line)
{
    msg_str(m, "line ");
    msg_size(m, line);
    msg_str(m, ": ");
}

/* ---------------------------------------------------------------------------------------- */
/* Spans and tokens.                                                                         */

typedef struct {
    const char *p;
    size_t n;
} span_t;

static int is_blank(char c) { return c == ' ' || c == '\t'; }
static int is_digit(char c) { return c >= '0' && c <= '9'; }

static int is_key_char(char c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || is_digit(c) || c == '_';
}

static span_t span_trim(span_t s)
{
    size_t b = 0u;
    size_t e = s.n;
    span_t r;
    while (b < e && is_blank(s.p[b])) {
        ++b;
    }
    while (e > b && is_blank(s.p[e - 1u])) {
        --e;
    }
    r.p = s.p + b;
    r.n = e - b;
    return r;
}

static int span_is(span_t s, const char *word)
{
    size_t n = strlen(word);
    return s.n == n && memcmp(s.p, word, n) == 0;
}

/* The next blank-separated token of `s` at or after *pos; 0 when there is none. */
static int next_token(span_t s, size_t *pos, span_t *tok)
{
    size_t b = *pos;
    size_t e;
    while (b < s.n && is_blank(s.p[b])) {
        ++b;
    }
    if (b >= s.n) {
        *pos = s.n;
        return 0;
    }
    e = b;
    while (e < s.n && !is_blank(s.p[e])) {
        ++e;
    }
    tok->p = s.p + b;
    tok->n = e - b;
    *pos = e;
    return 1;
}

static size_t count_tokens(span_t s)
{
    size_t pos = 0u;
    size_t count = 0u;
    span_t tok;
    size_t i;
    for (i = 0u; i < s.n; ++i) {       /* at most one token per two bytes; bound only */
        if (!next_token(s, &pos, &tok)) {
            break;
        }
        count += 1u;
    }
    return count;
}

/* Token `index` (from 0) of `s`; an empty span when there are fewer tokens. */
static span_t nth_token(span_t s, size_t index)
{
    size_t pos = 0u;
    size_t i;
    span_t tok;
    span_t none;
    none.p = s.p;
    none.n = 0u;
    for (i = 0u; i <= index; ++i) {
        if (!next_token(s, &pos, &tok)) {
            return none;
        }
    }
    return tok;
}

/* Decimal number: [+-] (digits [. digits*] | . digits) [(e|E) [+-] digits]. This excludes
 * nan, inf, hex floats and anything strtod would accept beyond plain decimal notation. */
static int is_decimal(span_t t)
{
    size_t i = 0u;
    size_t mant = 0u;
    if (i < t.n && (t.p[i] == '+' || t.p[i] == '-')) {
        ++i;
    }
    while (i < t.n && is_digit(t.p[i])) {
        ++i;
        ++mant;
    }
    if (i < t.n && t.p[i] == '.') {
        ++i;
        while (i < t.n && is_digit(t.p[i])) {
            ++i;
            ++mant;
        }
    }
    if (mant == 0u) {
        return 0;
    }
    if (i < t.n && (t.p[i] == 'e' || t.p[i] == 'E')) {
        size_t exp_digits = 0u;
        ++i;
        if (i < t.n && (t.p[i] == '+' || t.p[i] == '-')) {
            ++i;
        }
        while (i < t.n && is_digit(t.p[i])) {
            ++i;
            ++exp_digits;
        }
        if (exp_digits == 0u) {
            return 0;
        }
    }
    return i == t.n;
}

typedef enum { NUM_OK = 0, NUM_SYNTAX, NUM_TOO_LONG, NUM_RANGE } num_status_t;

static num_status_t parse_real(span_t t, double *value)
{
    char buf[PARAMS_NUMBER_MAX + 1u];
    char *end = NULL;
    double x;
    if (!is_decimal(t)) {
        return NUM_SYNTAX;
    }
    if (t.n > PARAMS_NUMBER_MAX) {
        return NUM_TOO_LONG;
    }
    (void)memcpy(buf, t.p, t.n);
    buf[t.n] = '\0';
    errno = 0;
    x = strtod(buf, &end);
    if (errno != 0) {
        return NUM_RANGE;              /* ERANGE: overflow, or underflow to a subnormal or 0 */
    }
    if (end != buf + t.n) {
        return NUM_SYNTAX;             /* e.g. a locale whose decimal point is not '.' */
    }
    if (!isfinite(x)) {
        return NUM_RANGE;
    }
    *value = x;
    return NUM_OK;
}

/* Integer: [+-] digits, at most PARAMS_INT_DIGITS significant digits. */
static num_status_t parse_int(span_t t, long *value)
{
    size_t i = 0u;
    size_t significant = 0u;
    int negative = 0;
    long v = 0;
    if (i < t.n && (t.p[i] == '+' || t.p[i] == '-')) {
        negative = t.p[i] == '-';
        ++i;
    }
    if (i >= t.n) {
        return NUM_SYNTAX;
    }
    for (; i < t.n; ++i) {
        if (!is_digit(t.p[i])) {
            return NUM_SYNTAX;
        }
        if (v != 0 || t.p[i] != '0') {
            significant += 1u;
        }
        if (significant > PARAMS_INT_DIGITS) {
            return NUM_RANGE;
        }
        v = v * 10 + (long)(t.p[i] - '0');
    }
    *value = negative ? -v : v;
    return NUM_OK;
}

/* ---------------------------------------------------------------------------------------- */
/* The keys, in the order of params.h (the order in which missing keys are reported).       */

typedef enum {
    K_MODEL = 0, K_DT, K_DURATION, K_REST, K_KP, K_KD, K_KVS, K_KMC, K_INSIDE_MODE, K_ENTER,
    K_EXIT, K_A_MAX, K_D_MAX, K_T_IN, K_T_OUT, K_REPARAMETERIZE, K_REPLAN, K_MAX_DEFLECTION,
    K_MAX_RATE, K_MAX_HOLD_STEPS, K_PLANT_MAX_DEFLECTION, K_PLANT_MAX_RATE,
    K_INITIAL_DEFLECTION, K_MAX_ENTRIES, K_KL, K_SELF_MOTION_DAMPING, K_MARGIN_IN,
    K_MARGIN_OUT, K_OUTSIDE_MODE, K_SR_EPS, K_SR_LAMBDA, K_SR_H, K_RETIME,
    K_RETIME_MARGIN, K_RETIME_MIN_RATE, K_RETIME_TIME, K_PATH_DIRECTION, K_PATH_LENGTH, K_INITIAL_ARM,
    K_LOG_EVERY,
    K_PLANT_MASS_SCALE, K_PLANT_COM_OFFSET, K_PLANT_INERTIA_SCALE, K_PLANT_PAYLOAD,
    K_PLANT_STIFFNESS_SCALE, K_PLANT_DAMPING_SCALE, K_PLANT_JOINT_DAMPING_SCALE, K_SENSOR_SEED,
    K_SENSOR_BASE_QUANTUM, K_SENSOR_BASE_NOISE, K_SENSOR_BASE_RATE_QUANTUM, K_SENSOR_BASE_RATE_NOISE,
    K_SENSOR_RATE_QUANTUM, K_SENSOR_RATE_NOISE, K_SENSOR_BASE_DELAY, K_TORQUE_QUANTUM, K_TORQUE_BIAS,
    K_COUNT
} key_id_t;

typedef enum { T_NAME, T_REAL, T_INT, T_ENUM } key_type_t;

typedef struct {
    const char *name;
    int value;
} enum_name_t;

typedef struct {
    const char *name;
    key_type_t type;
    size_t count;                      /* number of values */
    ctl_range_t range;                 /* T_REAL, T_INT: the generated header's FBM_RANGE_<KEY>;
                                          its text is what a value must be, for the messages */
    const enum_name_t *names;          /* T_ENUM */
    size_t n_names;
} key_def_t;

#define MODE_NAME_ITEM(mode, term, name) {name, FBM_MODE_##mode},
static const enum_name_t MODE_NAMES[] = {FBM_MODES(MODE_NAME_ITEM)};
#undef MODE_NAME_ITEM
#define CHOICE_ITEM(prefix, name, text) {text, prefix##name},
#define ENTER_ITEM(name, text) CHOICE_ITEM(CTL_ENTER_, name, text)
#define EXIT_ITEM(name, text) CHOICE_ITEM(CTL_EXIT_, name, text)
#define DAMP_ITEM(name, text) CHOICE_ITEM(CTL_DAMP_, name, text)
static const enum_name_t ENTER_NAMES[] = {FBM_ENTER(ENTER_ITEM)};
static const enum_name_t EXIT_NAMES[] = {FBM_EXIT(EXIT_ITEM)};
static const enum_name_t DAMPING_NAMES[] = {FBM_DAMPING(DAMP_ITEM)};
#undef CHOICE_ITEM
#undef ENTER_ITEM
#undef EXIT_ITEM
#undef DAMP_ITEM

#define NNAMES(a) (sizeof(a) / sizeof((a)[0]))
/* A key of cnt numbers in the range FBM_RANGE_<RANGE> of the generated header (codegen/contract.py,
 * PARAMETER_RANGES, which the Python validator reads too). */
#define REAL(nm, cnt, RANGE) {nm, T_REAL, cnt, FBM_RANGE_##RANGE, NULL, 0u}
#define INT(nm, RANGE) {nm, T_INT, 1u, FBM_RANGE_##RANGE, NULL, 0u}
#define NO_RANGE(text) {FBM_BOUND_NONE, 0.0, FBM_BOUND_NONE, 0.0, text}
#define ENUM(nm, tab) {nm, T_ENUM, 1u, NO_RANGE(NULL), tab, NNAMES(tab)}

static const key_def_t KEYS[] = {
    {"model", T_NAME, 1u, NO_RANGE(FBM_MODEL_NAME), NULL, 0u},
    REAL("dt", 1u, DT),
    REAL("duration", 1u, DURATION),
    REAL("rest", 1u, REST),
    REAL("kp", 6u, KP),
    REAL("kd", 6u, KD),
    REAL("kvs", (size_t)FBM_NB, KVS),
    REAL("kmc", (size_t)FBM_NMOM, KMC),
    ENUM("inside_mode", MODE_NAMES),
    ENUM("enter", ENTER_NAMES),
    ENUM("exit", EXIT_NAMES),
    REAL("a_max", 1u, A_MAX),
    REAL("d_max", 1u, D_MAX),
    REAL("t_in", 1u, T_IN),
    REAL("t_out", 1u, T_OUT), /* checked after all keys */
    INT("reparameterize", REPARAMETERIZE),
    INT("replan", REPLAN),
    REAL("max_deflection", 1u, MAX_DEFLECTION),
    REAL("max_rate", 1u, MAX_RATE),
    INT("max_hold_steps", MAX_HOLD_STEPS),
    REAL("plant_max_deflection", 1u, PLANT_MAX_DEFLECTION),
    REAL("plant_max_rate", 1u, PLANT_MAX_RATE),
    REAL("initial_deflection", (size_t)FBM_NB, INITIAL_DEFLECTION), /* checked after all keys */
    INT("max_entries", MAX_ENTRIES),
    REAL("kl", 1u, KL),
    ENUM("self_motion_damping", DAMPING_NAMES),
    REAL("margin_in", 1u, MARGIN_IN),
    REAL("margin_out", 1u, MARGIN_OUT), /* checked after all keys */
    ENUM("outside_mode", MODE_NAMES),
    REAL("sr_eps", 1u, SR_EPS),
    REAL("sr_lambda", 1u, SR_LAMBDA),
    REAL("sr_h", 1u, SR_H),
    INT("retime", RETIME),
    REAL("retime_margin", 1u, RETIME_MARGIN),
    REAL("retime_min_rate", 1u, RETIME_MIN_RATE),
    REAL("retime_time", 1u, RETIME_TIME),
    REAL("path_direction", 3u, PATH_DIRECTION),
    REAL("path_length", 1u, PATH_LENGTH),
    REAL("initial_arm", (size_t)FBM_NA, INITIAL_ARM),
    INT("log_every", LOG_EVERY),
    /* the plant and the sensors (plant.h, sensors.h) */
    REAL("plant_mass_scale", (size_t)FBM_NV, PLANT_MASS_SCALE),
    REAL("plant_com_offset", (size_t)(3 * FBM_NV), PLANT_COM_OFFSET),
    REAL("plant_inertia_scale", (size_t)FBM_NV, PLANT_INERTIA_SCALE),
    REAL("plant_payload", 1u, PLANT_PAYLOAD),
    REAL("plant_stiffness_scale", (size_t)FBM_NB, PLANT_STIFFNESS_SCALE),
    REAL("plant_damping_scale", (size_t)FBM_NB, PLANT_DAMPING_SCALE),
    REAL("plant_joint_damping_scale", (size_t)FBM_NA, PLANT_JOINT_DAMPING_SCALE),
    INT("sensor_seed", SENSOR_SEED),
    REAL("sensor_base_quantum", 1u, SENSOR_BASE_QUANTUM),
    REAL("sensor_base_noise", 1u, SENSOR_BASE_NOISE),
    REAL("sensor_base_rate_quantum", 1u, SENSOR_BASE_RATE_QUANTUM),
    REAL("sensor_base_rate_noise", 1u, SENSOR_BASE_RATE_NOISE),
    REAL("sensor_rate_quantum", 1u, SENSOR_RATE_QUANTUM),
    REAL("sensor_rate_noise", 1u, SENSOR_RATE_NOISE),
    INT("sensor_base_delay", SENSOR_BASE_DELAY),
    REAL("torque_quantum", 1u, TORQUE_QUANTUM),
    REAL("torque_bias", (size_t)FBM_NA, TORQUE_BIAS),
};

#undef REAL
#undef INT
#undef ENUM

/* The table and the enum agree (a negative array size stops the build otherwise). */
typedef char params_keys_table_matches_enum[(NNAMES(KEYS) == (size_t)K_COUNT) ? 1 : -1];

/* The largest list (kp and kd have 6 values): the size of the value buffer. */
#define PARAMS_MAX2(a, b) ((a) > (b) ? (a) : (b))
#define PARAMS_LIST_MAX PARAMS_MAX2((size_t)6, PARAMS_MAX2((size_t)FBM_NA, PARAMS_MAX2((size_t)FBM_NB, \
    PARAMS_MAX2((size_t)FBM_NMOM, (size_t)(3 * FBM_NV)))))

static double *real_target(sil_params_t *p, key_id_t id)
{
    switch (id) {
    case K_DT: return &p->ctl.dt;
    case K_DURATION: return &p->ctl.duration;
    case K_REST: return &p->rest;
    case K_KP: return p->ctl.kp;
    case K_KD: return p->ctl.kd;
    case K_KVS: return p->ctl.kvs;
    case K_KMC: return p->ctl.kmc;
    case K_KL: return &p->ctl.kl;
    case K_MARGIN_IN: return &p->ctl.margin_in;
    case K_MARGIN_OUT: return &p->ctl.margin_out;
    case K_SR_EPS: return &p->ctl.sr_eps;
    case K_SR_LAMBDA: return &p->ctl.sr_lambda;
    case K_SR_H: return &p->ctl.sr_h;
    case K_RETIME_MARGIN: return &p->ctl.retime_margin;
    case K_RETIME_MIN_RATE: return &p->ctl.retime_min_rate;
    case K_RETIME_TIME: return &p->ctl.retime_time;
    case K_PATH_DIRECTION: return p->ctl.path_direction;
    case K_PATH_LENGTH: return &p->ctl.path_length;
    case K_INITIAL_ARM: return p->initial_arm;
    case K_A_MAX: return &p->ctl.a_max;
    case K_D_MAX: return &p->ctl.d_max;
    case K_T_IN: return &p->ctl.t_in;
    case K_T_OUT: return &p->ctl.t_out;
    case K_MAX_DEFLECTION: return &p->ctl.max_deflection;
    case K_MAX_RATE: return &p->ctl.max_rate;
    case K_PLANT_MAX_DEFLECTION: return &p->plant.max_deflection;
    case K_PLANT_MAX_RATE: return &p->plant.max_rate;
    case K_INITIAL_DEFLECTION: return p->initial_deflection;
    case K_PLANT_MASS_SCALE: return p->plant_params + FBM_PLANT_MASS_SCALE;
    case K_PLANT_COM_OFFSET: return p->plant_params + FBM_PLANT_COM_OFFSET;
    case K_PLANT_INERTIA_SCALE: return p->plant_params + FBM_PLANT_INERTIA_SCALE;
    case K_PLANT_PAYLOAD: return p->plant_params + FBM_PLANT_PAYLOAD;
    case K_PLANT_STIFFNESS_SCALE: return p->plant_params + FBM_PLANT_STIFFNESS_SCALE;
    case K_PLANT_DAMPING_SCALE: return p->plant_params + FBM_PLANT_DAMPING_SCALE;
    case K_PLANT_JOINT_DAMPING_SCALE: return p->plant_params + FBM_PLANT_JOINT_DAMPING_SCALE;
    case K_SENSOR_BASE_QUANTUM: return &p->sensors.base_quantum;
    case K_SENSOR_BASE_NOISE: return &p->sensors.base_noise;
    case K_SENSOR_BASE_RATE_QUANTUM: return &p->sensors.base_rate_quantum;
    case K_SENSOR_BASE_RATE_NOISE: return &p->sensors.base_rate_noise;
    case K_SENSOR_RATE_QUANTUM: return &p->sensors.rate_quantum;
    case K_SENSOR_RATE_NOISE: return &p->sensors.rate_noise;
    case K_TORQUE_QUANTUM: return &p->sensors.torque_quantum;
    case K_TORQUE_BIAS: return p->sensors.torque_bias;
    default: return NULL;
    }
}

static int *int_target(sil_params_t *p, key_id_t id)
{
    switch (id) {
    case K_INSIDE_MODE: return &p->ctl.inside_mode;
    case K_ENTER: return &p->ctl.enter;
    case K_EXIT: return &p->ctl.exit;
    case K_REPARAMETERIZE: return &p->ctl.reparameterize;
    case K_REPLAN: return &p->ctl.replan;
    case K_MAX_HOLD_STEPS: return &p->ctl.max_hold_steps;
    case K_MAX_ENTRIES: return &p->ctl.max_entries;
    case K_LOG_EVERY: return &p->log_every;
    case K_SELF_MOTION_DAMPING: return &p->ctl.self_motion_damping;
    case K_OUTSIDE_MODE: return &p->ctl.outside_mode;
    case K_RETIME: return &p->ctl.retime;
    case K_SENSOR_SEED: return &p->sensors.seed;
    case K_SENSOR_BASE_DELAY: return &p->sensors.base_delay;
    default: return NULL;
    }
}

static int find_key(span_t key, key_id_t *id)
{
    size_t i;
    for (i = 0u; i < (size_t)K_COUNT; ++i) {
        if (span_is(key, KEYS[i].name)) {
            *id = (key_id_t)i;
            return 1;
        }
    }
    return 0;
}

/* ---------------------------------------------------------------------------------------- */
/* Lines.                                                                                    */

/* The line starting at `pos`: its content without the line ending (LF, CRLF, or a final CR
 * at the end of the text), and the position of the next line. */
static span_t line_at(const char *text, size_t length, size_t pos, size_t *next)
{
    span_t line;
    size_t e = pos;
    while (e < length && text[e] != '\n') {
        ++e;
    }
    *next = e < length ? e + 1u : length;
    if (e > pos && text[e - 1u] == '\r') {
        --e;
    }
    line.p = text + pos;
    line.n = e - pos;
    return line;
}

typedef enum {
    L_BLANK = 0,                       /* empty or comment only */
    L_ENTRY,                           /* key and value found, key well-formed */
    L_TOO_LONG,
    L_CONTROL,                         /* a control character (column in *col) */
    L_NO_EQUALS,
    L_NO_KEY,
    L_BAD_KEY
} line_kind_t;

/* Split a line into key and value (both trimmed, the value without its comment). */
static line_kind_t split_line(span_t line, span_t *key, span_t *value, span_t *content,
                              size_t *col)
{
    size_t i;
    size_t hash = line.n;
    size_t eq;
    span_t s;
    if (line.n > PARAMS_LINE_MAX) {
        return L_TOO_LONG;
    }
    for (i = 0u; i < line.n; ++i) {
        unsigned char c = (unsigned char)line.p[i];
        if ((c < 0x20u && c != (unsigned char)'\t') || c == 0x7Fu) {
            *col = i + 1u;
            return L_CONTROL;
        }
    }
    for (i = 0u; i < line.n; ++i) {
        if (line.p[i] == '#') {
            hash = i;
            break;
        }
    }
    s.p = line.p;
    s.n = hash;
    s = span_trim(s);
    *content = s;
    if (s.n == 0u) {
        return L_BLANK;
    }
    eq = s.n;
    for (i = 0u; i < s.n; ++i) {
        if (s.p[i] == '=') {
            eq = i;
            break;
        }
    }
    if (eq == s.n) {
        return L_NO_EQUALS;
    }
    key->p = s.p;
    key->n = eq;
    *key = span_trim(*key);
    value->p = s.p + eq + 1u;
    value->n = s.n - eq - 1u;
    *value = span_trim(*value);
    if (key->n == 0u) {
        return L_NO_KEY;
    }
    for (i = 0u; i < key->n; ++i) {
        if (!is_key_char(key->p[i])) {
            return L_BAD_KEY;
        }
    }
    return L_ENTRY;
}

/* ---------------------------------------------------------------------------------------- */
/* Messages of the value checks.                                                             */

static void msg_value_ref(msg_t *m, const key_def_t *k, size_t index)
{
    msg_str(m, k->name);
    if (k->count > 1u) {
        msg_str(m, " value ");
        msg_size(m, index + 1u);
    }
}

/* What a value of k must be: its text, or for a choice "one of <every name>" from its table (the
 * mode names come from the generated header, so the message follows the modes generated). */
static void msg_expectation(msg_t *m, const key_def_t *k)
{
    size_t i;
    if (k->type != T_ENUM) {
        msg_str(m, k->range.text);
        return;
    }
    msg_str(m, "one of ");
    for (i = 0u; i < k->n_names; ++i) {
        msg_str(m, i ? ", " : "");
        msg_str(m, k->names[i].name);
    }
}

static void msg_count(msg_t *m, size_t line, const key_def_t *k, size_t got)
{
    msg_line(m, line);
    msg_str(m, k->name);
    msg_str(m, " expects ");
    msg_size(m, k->count);
    msg_str(m, k->count == 1u ? " value, got " : " values, got ");
    msg_size(m, got);
}

/* `tok` by pointer: seven words of arguments would put one on the stack at every call on
 * x86-64, which -fstack-usage reports as a dynamic frame (docs/flight.md). */
static void msg_number(msg_t *m, size_t line, const key_def_t *k, size_t index, const span_t *tok,
                       num_status_t st)
{
    msg_line(m, line);
    msg_value_ref(m, k, index);
    if (st == NUM_TOO_LONG) {
        msg_str(m, " must be a number of at most ");
        msg_size(m, PARAMS_NUMBER_MAX);
        msg_str(m, " characters; got ");
    } else if (st == NUM_RANGE) {
        msg_str(m, k->type == T_INT ? " has too many digits, expected an integer, "
                                    : " is outside the range of a normal double, expected ");
        msg_str(m, k->range.text);
        msg_str(m, "; got ");
    } else if (k->type == T_INT) {
        msg_str(m, " must be an integer, ");
        msg_str(m, k->range.text);
        msg_str(m, " (digits only); got ");
    } else {
        msg_str(m, " must be a decimal number ");
        msg_str(m, k->range.text);
        msg_str(m, " (like 1.5e-3; nan, inf and hex are refused); got ");
    }
    msg_quote(m, tok->p, tok->n);
}

static void msg_range(msg_t *m, size_t line, const key_def_t *k, size_t index, span_t tok)
{
    msg_line(m, line);
    msg_value_ref(m, k, index);
    msg_str(m, " must be ");
    msg_str(m, k->range.text);
    msg_str(m, "; got ");
    msg_quote(m, tok.p, tok.n);
}

static int check_model_name(msg_t *m, size_t line, span_t name)
{
    if (span_is(name, FBM_MODEL_NAME)) {
        return 0;
    }
    msg_line(m, line);
    msg_str(m, "this binary is built for model '" FBM_MODEL_NAME "', the file is for ");
    msg_quote(m, name.p, name.n);
    return -1;
}

/* A key of the table without a field or with too many values: a bug of this file. */
static void msg_internal(msg_t *m, const key_def_t *k)
{
    msg_str(m, "internal error: no field for key ");
    msg_str(m, k->name);
}

/* Parse the values of one entry into `p`. Returns 0, or -1 with a message. */
static int parse_value(msg_t *m, size_t line, key_id_t id, span_t value, sil_params_t *p)
{
    const key_def_t *k = &KEYS[id];
    size_t got = count_tokens(value);
    size_t pos = 0u;
    size_t i;
    span_t tok;
    tok.p = value.p;
    tok.n = 0u;
    if (got != k->count) {
        msg_count(m, line, k, got);
        return -1;
    }
    if (k->type != T_REAL && !next_token(value, &pos, &tok)) {
        msg_count(m, line, k, 0u);     /* not reached: the count is 1 */
        return -1;
    }
    if (k->type == T_NAME) {
        return check_model_name(m, line, tok);
    }
    if (k->type == T_ENUM) {
        int *target = int_target(p, id);
        if (target == NULL) {
            msg_internal(m, k);
            return -1;
        }
        for (i = 0u; i < k->n_names; ++i) {
            if (span_is(tok, k->names[i].name)) {
                *target = k->names[i].value;
                return 0;
            }
        }
        msg_line(m, line);
        msg_str(m, k->name);
        msg_str(m, " must be ");
        msg_expectation(m, k);
        msg_str(m, "; got ");
        msg_quote(m, tok.p, tok.n);
        return -1;
    }
    if (k->type == T_INT) {
        int *target = int_target(p, id);
        long v = 0;
        num_status_t st = parse_int(tok, &v);
        if (st != NUM_OK) {
            msg_number(m, line, k, 0u, &tok, st);
            return -1;
        }
        if (!ctl_in_range(&k->range, (double)v)) {
            msg_range(m, line, k, 0u, tok);
            return -1;
        }
        if (target == NULL) {
            msg_internal(m, k);
            return -1;
        }
        *target = (int)v;
        return 0;
    }
    {
        double *target = real_target(p, id);
        double vals[PARAMS_LIST_MAX];
        if (target == NULL || k->count > PARAMS_LIST_MAX) {
            msg_internal(m, k);
            return -1;
        }
        for (i = 0u; i < k->count; ++i) {
            num_status_t st;
            if (!next_token(value, &pos, &tok)) {
                msg_count(m, line, k, i); /* not reached: the count was checked */
                return -1;
            }
            st = parse_real(tok, &vals[i]);
            if (st != NUM_OK) {
                msg_number(m, line, k, i, &tok, st);
                return -1;
            }
            if (!ctl_in_range(&k->range, vals[i])) {
                msg_range(m, line, k, i, tok);
                return -1;
            }
        }
        for (i = 0u; i < k->count; ++i) {
            target[i] = vals[i];
        }
        return 0;
    }
}

/* ---------------------------------------------------------------------------------------- */
/* The two passes.                                                                           */

/* Pass 1: the first well-formed `model = <one name>` line, if any, must name this model. */
static int check_model(msg_t *m, const char *text, size_t length)
{
    size_t pos = 0u;
    size_t line;
    for (line = 1u; pos < length; ++line) {
        span_t key = {NULL, 0u};
        span_t value = {NULL, 0u};
        span_t content = {NULL, 0u};
        size_t col = 0u;
        span_t l = line_at(text, length, pos, &pos);
        if (split_line(l, &key, &value, &content, &col) == L_ENTRY && span_is(key, "model") &&
            count_tokens(value) == 1u) {
            return check_model_name(m, line, nth_token(value, 0u));
        }
    }
    return 0;
}

static void msg_key_list(msg_t *m)
{
    size_t i;
    for (i = 0u; i < (size_t)K_COUNT; ++i) {
        msg_str(m, i == 0u ? "" : ", ");
        msg_str(m, KEYS[i].name);
    }
}

/* What pass 2 records: the line of each key (0: not seen), its value text, the entries (one
 * struct rather than three arguments: see msg_number). */
typedef struct {
    size_t seen[K_COUNT];
    span_t values[K_COUNT];
    size_t entries;
} parse_book_t;

/* Pass 2. */
static int parse_lines(msg_t *m, const char *text, size_t length, sil_params_t *p,
                       parse_book_t *book)
{
    size_t pos = 0u;
    size_t line;
    book->entries = 0u;
    for (line = 1u; pos < length; ++line) {
        span_t key = {NULL, 0u};
        span_t value = {NULL, 0u};
        span_t content = {NULL, 0u};
        size_t col = 0u;
        key_id_t id = K_MODEL;
        span_t l = line_at(text, length, pos, &pos);
        line_kind_t kind;
        if (line == 1u && l.n >= 3u && (unsigned char)l.p[0] == 0xEFu &&
            (unsigned char)l.p[1] == 0xBBu && (unsigned char)l.p[2] == 0xBFu) {
            msg_line(m, line);
            msg_str(m, "the file starts with a UTF-8 byte-order mark; save it as plain ASCII");
            return -1;
        }
        kind = split_line(l, &key, &value, &content, &col);
        switch (kind) {
        case L_BLANK:
            continue;
        case L_TOO_LONG:
            msg_line(m, line);
            msg_str(m, "line is longer than ");
            msg_size(m, PARAMS_LINE_MAX);
            msg_str(m, " characters (");
            msg_size(m, l.n);
            msg_str(m, ")");
            return -1;
        case L_CONTROL:
            msg_line(m, line);
            msg_str(m, "control character at column ");
            msg_size(m, col);
            msg_str(m, "; expected printable text, spaces and tabs");
            return -1;
        case L_NO_EQUALS:
            msg_line(m, line);
            msg_str(m, "expected 'key = value', got ");
            msg_quote(m, content.p, content.n);
            return -1;
        case L_NO_KEY:
            msg_line(m, line);
            msg_str(m, "expected a key before '=', got ");
            msg_quote(m, content.p, content.n);
            return -1;
        case L_BAD_KEY:
            msg_line(m, line);
            msg_str(m, "malformed key ");
            msg_quote(m, key.p, key.n);
            msg_str(m, "; keys are letters, digits and '_'");
            return -1;
        case L_ENTRY:
        default:
            break;
        }
        if (!find_key(key, &id)) {
            msg_line(m, line);
            msg_str(m, "unknown key ");
            msg_quote(m, key.p, key.n);
            msg_str(m, "; the keys are ");
            msg_key_list(m);
            return -1;
        }
        if (book->seen[id] != 0u) {
            msg_line(m, line);
            msg_str(m, "duplicated key '");
            msg_str(m, KEYS[id].name);
            msg_str(m, "' (first at line ");
            msg_size(m, book->seen[id]);
            msg_str(m, ")");
            return -1;
        }
        if (parse_value(m, line, id, value, p) != 0) {
            return -1;
        }
        book->seen[id] = line;
        book->values[id] = value;
        book->entries += 1u;
    }
    return 0;
}

/* "missing key 'kp' (expected kp = 6 numbers, each >= 0)" */
static void msg_missing(msg_t *m, const key_def_t *k)
{
    msg_str(m, "missing key '");
    msg_str(m, k->name);
    msg_str(m, "' (expected ");
    msg_str(m, k->name);
    msg_str(m, " = ");
    if (k->type == T_REAL && k->count == 1u) {
        msg_str(m, "a number ");
    } else if (k->type == T_REAL) {
        msg_size(m, k->count);
        msg_str(m, " numbers, each ");
    } else if (k->type == T_INT) {
        msg_str(m, "an integer, ");
    } else {
        /* T_NAME, T_ENUM: the expectation says it all */
    }
    msg_expectation(m, k);
    msg_str(m, ")");
}

/* "<key> ('<its value>' at line M); got " */
static void msg_other_key(msg_t *m, const parse_book_t *book, key_id_t key)
{
    msg_str(m, KEYS[key].name);
    msg_str(m, " (");
    msg_quote(m, book->values[key].p, book->values[key].n);
    msg_str(m, " at line ");
    msg_size(m, book->seen[key]);
    msg_str(m, "); got ");
}

/* "line N: <hi> must be > <lo> ('<lo value>' at line M); got '<hi value>'" */
static void msg_order(msg_t *m, const parse_book_t *book, key_id_t hi, key_id_t lo, const char *relation)
{
    msg_line(m, book->seen[hi]);
    msg_str(m, KEYS[hi].name);
    msg_str(m, relation);
    msg_other_key(m, book, lo);
    msg_quote(m, book->values[hi].p, book->values[hi].n);
}

/* "line N: initial_deflection value i must satisfy |x| < <bound> ('<b>' at line M); got '<x>'" */
static int check_initial(msg_t *m, const sil_params_t *p, const parse_book_t *book, key_id_t bound_key,
                         double bound)
{
    size_t i;
    for (i = 0u; i < (size_t)FBM_NB; ++i) {
        double x = p->initial_deflection[i];
        if (!(x < bound && x > -bound)) {
            span_t tok = nth_token(book->values[K_INITIAL_DEFLECTION], i);
            msg_line(m, book->seen[K_INITIAL_DEFLECTION]);
            msg_value_ref(m, &KEYS[K_INITIAL_DEFLECTION], i);
            msg_str(m, " must satisfy |x| < ");
            msg_other_key(m, book, bound_key);
            msg_quote(m, tok.p, tok.n);
            return -1;
        }
    }
    return 0;
}

/* The length of the run: dt at most the motion, at most FBM_MAX_STEPS steps, t_in before the end. */
static int check_run_length(msg_t *m, const sil_params_t *p, const parse_book_t *book)
{
    const double end = p->ctl.duration + p->rest;
    if (!(p->ctl.dt <= p->ctl.duration)) {
        msg_order(m, book, K_DT, K_DURATION, " must be <= ");
        return -1;
    }
    if (!(end / p->ctl.dt <= FBM_MAX_STEPS)) {
        msg_line(m, book->seen[K_DT]);
        msg_str(m, "dt = ");
        msg_quote(m, book->values[K_DT].p, book->values[K_DT].n);
        msg_str(m, " gives more than " FBM_MAX_STEPS_TEXT " steps over duration + rest; expected (duration + rest) / dt <= "
                   FBM_MAX_STEPS_TEXT);
        return -1;
    }
    if (!(p->ctl.t_in < end)) {
        msg_line(m, book->seen[K_T_IN]);
        msg_str(m, "t_in must be before the end of the run (duration + rest); got ");
        msg_quote(m, book->values[K_T_IN].p, book->values[K_T_IN].n);
        return -1;
    }
    return 0;
}

/* After all lines: missing keys, then the checks that involve two keys (params.h). */
static int check_all(msg_t *m, const sil_params_t *p, const parse_book_t *book)
{
    const size_t *seen = book->seen;
    size_t i;
    const char *what = NULL;
    if (book->entries == 0u) {
        msg_str(m, "the parameter file has no entries (empty or comments only); expected the keys ");
        msg_key_list(m);
        return -1;
    }
    for (i = 0u; i < (size_t)K_COUNT; ++i) {
        if (seen[i] == 0u) {
            msg_missing(m, &KEYS[i]);
            return -1;
        }
    }
    if (!(p->ctl.t_out > p->ctl.t_in)) {
        msg_order(m, book, K_T_OUT, K_T_IN, " must be > ");
        return -1;
    }
    if (!(p->ctl.margin_out >= p->ctl.margin_in)) {
        msg_order(m, book, K_MARGIN_OUT, K_MARGIN_IN, " must be >= ");
        return -1;
    }
    if (check_run_length(m, p, book) != 0 ||
        check_initial(m, p, book, K_PLANT_MAX_DEFLECTION, p->plant.max_deflection) != 0 ||
        check_initial(m, p, book, K_MAX_DEFLECTION, p->ctl.max_deflection) != 0) {
        return -1;
    }
    if (!(p->ctl.max_deflection >= p->plant.max_deflection)) {
        msg_order(m, book, K_MAX_DEFLECTION, K_PLANT_MAX_DEFLECTION, " must be >= ");
        return -1;
    }
    if (!(p->ctl.max_rate >= p->plant.max_rate)) {
        msg_order(m, book, K_MAX_RATE, K_PLANT_MAX_RATE, " must be >= ");
        return -1;
    }
    if (ctl_params_check(&p->ctl, &what) != CTL_OK) {
        msg_str(m, "the controller's table check failed: ");
        msg_str(m, what != NULL ? what : "(no reason given)");
        return -1;
    }
    return 0;
}

/* ---------------------------------------------------------------------------------------- */

int sil_params_parse(const char *text, size_t length, sil_params_t *out, char *err, size_t err_size)
{
    msg_t m;
    sil_params_t copy;
    parse_book_t book;
    size_t i;
    if (err == NULL || err_size == 0u) {
        return -1;                     /* nowhere to say why */
    }
    msg_begin(&m, err, err_size);
    if (text == NULL || out == NULL) {
        msg_str(&m, text == NULL ? "sil_params_parse: text is NULL" : "sil_params_parse: out is NULL");
        return -1;
    }
    (void)memset(&copy, 0, sizeof copy);
    book.entries = 0u;
    for (i = 0u; i < (size_t)K_COUNT; ++i) {
        book.seen[i] = 0u;
        book.values[i].p = text;
        book.values[i].n = 0u;
    }
    if (check_model(&m, text, length) != 0) {
        return -1;
    }
    if (parse_lines(&m, text, length, &copy, &book) != 0) {
        return -1;
    }
    if (check_all(&m, &copy, &book) != 0) {
        return -1;
    }
    *out = copy;
    err[0] = '\0';
    return 0;
}

int sil_params_read(const char *path, sil_params_t *out, char *err, size_t err_size)
{
    /* The file's bytes, one more than the limit to detect a larger file. Not reentrant. */
    static char s_file_buf[PARAMS_FILE_MAX + 1u];
    msg_t m;
    FILE *f;
    size_t n;
    int read_error;
    int close_error;
    int saved_errno;
    if (err == NULL || err_size == 0u) {
        return -1;
    }
    msg_begin(&m, err, err_size);
    if (path == NULL || out == NULL) {
        msg_str(&m, path == NULL ? "sil_params_read: path is NULL" : "sil_params_read: out is NULL");
        return -1;
    }
    errno = 0;
    f = fopen(path, "rb");
    if (f == NULL) {
        saved_errno = errno;
        msg_str(&m, "cannot open parameter file ");
        msg_quote(&m, path, strlen(path));
        msg_str(&m, ": ");
        msg_str(&m, saved_errno != 0 ? strerror(saved_errno) : "unknown error");
        return -1;
    }
    errno = 0;
    n = fread(s_file_buf, 1u, sizeof s_file_buf, f);
    read_error = ferror(f);
    saved_errno = errno;
    close_error = fclose(f);
    if (read_error != 0) {
        msg_str(&m, "cannot read parameter file ");
        msg_quote(&m, path, strlen(path));
        msg_str(&m, ": ");
        msg_str(&m, saved_errno != 0 ? strerror(saved_errno) : "read error");
        return -1;
    }
    if (close_error != 0) {
        msg_str(&m, "cannot close parameter file ");
        msg_quote(&m, path, strlen(path));
        return -1;
    }
    if (n > PARAMS_FILE_MAX) {
        msg_str(&m, "parameter file ");
        msg_quote(&m, path, strlen(path));
        msg_str(&m, " is larger than ");
        msg_size(&m, PARAMS_FILE_MAX);
        msg_str(&m, " bytes");
        return -1;
    }
    return sil_params_parse(s_file_buf, n, out, err, err_size);
}
