/* The supervisor of ctl.c driven step by step with scripted law outputs (tests/test_supervisor.py).
 *
 * Linked with the test double of the generated functions (model_double.h): every law returns
 * what this program is told, so det A, the reaction margin, the base acceleration and the
 * momentum can be scripted step by step, and the double records which law ran with which held
 * momentum and K_L. Reads commands from standard input, one per line:
 *   set NAME VALUE      an entry of the parameter table (the names of ctl_params_t)
 *   init                ctl_init with the table, at the rest configuration
 *   step T DET MARGIN VDOT_B... MOMENTUM...
 *                       one ctl_step at time T with the laws returning these outputs (FBM_NB base
 *                       accelerations, FBM_NMOM momentum rows), at rest
 * and prints "dims FBM_NB FBM_NMOM" first, then for every step
 *   row STATUS MODE LAW KL MOM_HOLD... T_IN T_OUT ENTRIES MODE_SWITCHES
 * (MODE from the telemetry, LAW the law the double saw called, KL and MOM_HOLD what that law was
 * given). Any other line, or a bad value, ends the program with exit status 2. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctl.h"
#include "model_double.h"

enum { LINE_MAX_LEN = 1024 };

static ctl_params_t g_params;

static int set_param(const char *name, const char *value)
{
    struct { const char *name; double *real; int *integer; } fields[] = {
        {"dt", &g_params.dt, NULL},
        {"duration", &g_params.duration, NULL},
        {"kl", &g_params.kl, NULL},
        {"a_max", &g_params.a_max, NULL},
        {"d_max", &g_params.d_max, NULL},
        {"margin_in", &g_params.margin_in, NULL},
        {"margin_out", &g_params.margin_out, NULL},
        {"t_in", &g_params.t_in, NULL},
        {"t_out", &g_params.t_out, NULL},
        {"self_motion_damping", NULL, &g_params.self_motion_damping},
        {"inside_mode", NULL, &g_params.inside_mode},
        {"enter", NULL, &g_params.enter},
        {"exit", NULL, &g_params.exit},
        {"replan", NULL, &g_params.replan},
        {"max_entries", NULL, &g_params.max_entries},
    };
    size_t i;
    char *end;
    for (i = 0; i < sizeof fields / sizeof fields[0]; ++i) {
        if (strcmp(fields[i].name, name) == 0) {
            if (fields[i].real != NULL) {
                *fields[i].real = strtod(value, &end);
            } else {
                *fields[i].integer = (int)strtol(value, &end, 10);
            }
            return end != value && *end == '\0';
        }
    }
    return 0;
}

/* The numbers of a step line into t and the double's outputs. */
static int read_step(char *rest, double *t)
{
    double x[4 + FBM_NB + FBM_NMOM];
    int n = 0, i;
    char *tok, *end;
    for (tok = strtok(rest, " \t\n"); tok != NULL; tok = strtok(NULL, " \t\n")) {
        if (n == (int)(sizeof x / sizeof x[0])) {
            return 0;
        }
        x[n++] = strtod(tok, &end);
        if (end == tok || *end != '\0') {
            return 0;
        }
    }
    if (n != 3 + FBM_NB + FBM_NMOM) {
        return 0;
    }
    *t = x[0];
    g_double_out.det_a = x[1];
    g_double_out.margin = x[2];
    for (i = 0; i < FBM_NB; ++i) {
        g_double_out.vdot_b[i] = x[3 + i];
    }
    for (i = 0; i < FBM_NMOM; ++i) {
        g_double_out.momentum[i] = x[3 + FBM_NB + i];
    }
    return 1;
}

static void print_row(ctl_status_t status, const ctl_telemetry_t *tel)
{
    int i;
    printf("row %d %d %d %.17g", (int)status, tel->mode, g_double_in.mode, g_double_in.kl);
    for (i = 0; i < FBM_NMOM; ++i) {
        printf(" %.17g", g_double_in.mom_hold[i]);
    }
    printf(" %.17g %.17g %d %lu\n", tel->t_in, tel->t_out, tel->entries, tel->health.mode_switches);
}

static int step(char *rest)
{
    static const double Q0[FBM_NV] = FBM_Q_REST;
    double v[FBM_NV] = {0.0}, tau[FBM_NA], t;
    ctl_telemetry_t tel;
    ctl_status_t status;
    if (!read_step(rest, &t)) {
        return 0;
    }
    g_double_in.mode = -1; /* so that a step that calls no law shows it */
    status = ctl_step(t, Q0, v, NULL, tau, &tel);
    print_row(status, &tel);
    return 1;
}

int main(void)
{
    static const double Q0[FBM_NV] = FBM_Q_REST;
    char line[LINE_MAX_LEN];
    ctl_params_default(&g_params);
    g_double_out.margin = 1.0; /* ctl_init scales sr_eps and sr_lambda by the margin at q0 */
    printf("dims %d %d\n", FBM_NB, FBM_NMOM);
    while (fgets(line, sizeof line, stdin) != NULL) {
        char name[64], value[64];
        int ok;
        if (strncmp(line, "step ", 5) == 0) {
            ok = step(line + 5);
        } else if (strcmp(line, "init\n") == 0) {
            ok = ctl_init(&g_params, Q0) == CTL_OK;
        } else {
            ok = sscanf(line, "set %63s %63s", name, value) == 2 && set_param(name, value);
        }
        if (!ok) {
            fprintf(stderr, "test_supervisor: cannot do: %s", line);
            return 2;
        }
    }
    return ctl_terminate() == CTL_OK ? 0 : 2;
}
