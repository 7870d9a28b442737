/* Software-in-the-loop run: the controller of ctl.c against the plant of plant.c, through the
 * sensor and actuator models of sensors.c (off unless the parameter file sets them).
 *
 * usage: fbm_sil PARAMS OUT_PREFIX
 *
 * Reads and validates PARAMS (params.h), runs the scenario at the fixed step, and writes
 * OUT_PREFIX.csv (one row per control step) and OUT_PREFIX.json (metrics). Both are written
 * under a .partial name and renamed when complete: a failed or interrupted run leaves no
 * half-written log under the final names. A breakdown of the plant is a result: the run stops,
 * the logs are written with the time and the reason, and the exit status is 0.
 * Exit status: 0 run done, 2 usage or parameter error, 3 I/O error, 4 controller set-up error. */
#define _POSIX_C_SOURCE 199309L /* clock_gettime: this executable is the host side, not flight code */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "ctl.h"
#include "genfn.h"
#include "params.h"
#include "plant.h"
#include "sensors.h"

enum { EXIT_DONE = 0, EXIT_USAGE = 2, EXIT_IO = 3, EXIT_SETUP = 4 };
enum { PATH_MAX_LEN = 4096 };

static const double Q_REST[FBM_NV] = FBM_Q_REST;
static const genfn_t TIP = GENFN(tip);
static genfn_work_mem_t g_sil_work;

typedef struct {
    double max_deflection[FBM_NB];
    double max_tip_error;        /* norm of the position error, m */
    double max_torque_ratio;     /* largest |tau_i| / limit_i over the run */
    double max_tip_error_axis[3];
    double final_tip_error;
    double t_in, t_out;
    int entries;
    double final_time;
    unsigned long steps;
    int breakdown;
    const char *reason;
    ctl_health_t health;
} metrics_t;

static int tip_position(const double q[FBM_NV], double p[3])
{
    double R[9];
    const double *in[1];
    double *out[2];
    in[0] = q;
    out[0] = p;
    out[1] = R;
    return genfn_call(&TIP, &g_sil_work, in, 1, out, 2);
}

/* The log's columns, in order: a name and how many numbered entries (0 for a single column).
 * The JSON lists the resulting names, so a reader needs no other description of the CSV. */
typedef struct {
    const char *name;
    int count;
} column_t;

static const column_t COLUMNS[] = {
    {"t", 0}, {"mode", 0}, {"status", 0}, {"q", FBM_NV}, {"v", FBM_NV}, {"tau", FBM_NA},
    {"detA", 0}, {"margin", 0}, {"tip", 3}, {"tip_ref", 3}, {"vdot_b", FBM_NB},
    {"momentum", FBM_NMOM}, {"mom_hold", FBM_NMOM}, {"kl", 0}, {"ref", FBM_NREF}, {"s", 0},
    {"health", 0}};
enum { N_COLUMN_GROUPS = (int)(sizeof COLUMNS / sizeof COLUMNS[0]) };

static void write_names(FILE *f, const char *first, const char *sep, const char *quote)
{
    int g, i;
    fputs(first, f);
    for (g = 0; g < N_COLUMN_GROUPS; ++g) {
        if (COLUMNS[g].count == 0) {
            fprintf(f, "%s%s%s%s", g ? sep : "", quote, COLUMNS[g].name, quote);
        }
        for (i = 0; i < COLUMNS[g].count; ++i) {
            fprintf(f, "%s%s%s_%d%s", g || i ? sep : "", quote, COLUMNS[g].name, i, quote);
        }
    }
}

static void write_header(FILE *f)
{
    write_names(f, "", ",", "");
    fputc('\n', f);
}

static void write_numbers(FILE *f, const double *x, int n)
{
    int i;
    for (i = 0; i < n; ++i) fprintf(f, ",%.12g", x[i]);
}

static void write_row(FILE *f, double t, int status, const double q[FBM_NV], const double v[FBM_NV],
                      const double tau[FBM_NA], const double tip[3], const ctl_telemetry_t *tel)
{
    /* in the order of COLUMNS */
    fprintf(f, "%.12g,%d,%d", t, tel->mode, status);
    write_numbers(f, q, FBM_NV);
    write_numbers(f, v, FBM_NV);
    write_numbers(f, tau, FBM_NA);
    fprintf(f, ",%.12g,%.12g", tel->det_a, tel->margin);
    write_numbers(f, tip, 3);
    write_numbers(f, tel->ref + FBM_REF_P_D, 3);
    write_numbers(f, tel->vdot_b, FBM_NB);
    write_numbers(f, tel->momentum, FBM_NMOM);
    write_numbers(f, tel->mom_hold, FBM_NMOM);
    write_numbers(f, &tel->kl, 1);
    write_numbers(f, tel->ref, FBM_NREF);
    fprintf(f, ",%.12g,%u\n", tel->s, tel->health.flags);
}

static void update_metrics(metrics_t *m, const double q[FBM_NV], const double tip[3], const double tau[FBM_NA],
                           const ctl_telemetry_t *tel)
{
    static const double limit[FBM_NA] = FBM_TORQUE_LIMIT;
    double norm2 = 0.0;
    int i;
    for (i = 0; i < FBM_NA; ++i) {
        const double r = fabs(tau[i]) / limit[i];
        if (r > m->max_torque_ratio) m->max_torque_ratio = r;
    }
    for (i = 0; i < FBM_NB; ++i) {
        const double d = fabs(q[i] - Q_REST[i]);
        if (d > m->max_deflection[i]) m->max_deflection[i] = d;
    }
    for (i = 0; i < 3; ++i) {
        const double e = fabs(tip[i] - tel->ref[i]);
        if (e > m->max_tip_error_axis[i]) m->max_tip_error_axis[i] = e;
        norm2 += e * e;
    }
    if (sqrt(norm2) > m->max_tip_error) m->max_tip_error = sqrt(norm2);
    m->final_tip_error = sqrt(norm2);
    m->t_in = tel->t_in;
    m->t_out = tel->t_out;
    m->entries = tel->entries;
    m->health = tel->health;
}

static void write_list(FILE *f, const char *key, const double *x, int n)
{
    int i;
    fprintf(f, "  \"%s\": [", key);
    for (i = 0; i < n; ++i) fprintf(f, "%s%.12g", i ? ", " : "", x[i]);
    fputs("],\n", f);
}

static void write_json(FILE *f, const metrics_t *m, const sil_params_t *p, double wall, const char *csv,
                       long csv_bytes)
{
    fputs("{\n", f);
    fprintf(f, "  \"model\": \"%s\",\n", FBM_MODEL_NAME);
    fprintf(f, "  \"input_hash\": \"%s\",\n", FBM_INPUT_HASH);
    fprintf(f, "  \"code_digest\": \"%s\",\n", FBM_CODE_DIGEST);
    fprintf(f, "  \"csv\": \"%s\",\n", csv);
    fprintf(f, "  \"csv_bytes\": %ld,\n", csv_bytes);
    write_names(f, "  \"columns\": [", ", ", "\"");
    fputs("],\n", f);
    fprintf(f, "  \"status\": \"%s\",\n", m->breakdown ? "breakdown" : "completed");
    fprintf(f, "  \"reason\": \"%s\",\n", m->reason);
    fprintf(f, "  \"final_time\": %.12g,\n", m->final_time);
    fprintf(f, "  \"planned_time\": %.12g,\n", p->ctl.duration + p->rest);
    fprintf(f, "  \"steps\": %lu,\n", m->steps);
    fprintf(f, "  \"dt\": %.12g,\n", p->ctl.dt);
    write_list(f, "max_base_deflection", m->max_deflection, FBM_NB);
    fprintf(f, "  \"max_tip_error\": %.12g,\n", m->max_tip_error);
    fprintf(f, "  \"max_torque_ratio\": %.12g,\n", m->max_torque_ratio);
    fprintf(f, "  \"log_every\": %d,\n", p->log_every);
    write_list(f, "max_tip_error_axis", m->max_tip_error_axis, 3);
    fprintf(f, "  \"final_tip_error\": %.12g,\n", m->final_tip_error);
    fprintf(f, "  \"t_in\": %.12g,\n", m->t_in);
    fprintf(f, "  \"t_out\": %.12g,\n", m->t_out);
    fprintf(f, "  \"entries\": %d,\n", m->entries);
    fprintf(f, "  \"saturations\": %lu,\n", m->health.saturations);
    fprintf(f, "  \"input_faults\": %lu,\n", m->health.input_faults);
    fprintf(f, "  \"output_faults\": %lu,\n", m->health.output_faults);
    fprintf(f, "  \"mode_switches\": %lu,\n", m->health.mode_switches);
    fprintf(f, "  \"wall_time\": %.6f\n", wall);
    fputs("}\n", f);
}

/* Run the scenario, logging into csv. Fills m. */
static int run(const sil_params_t *p, FILE *csv, metrics_t *m)
{
    double q[FBM_NV], v[FBM_NV], vdot[FBM_NV], tau[FBM_NA], vdot_b_meas[FBM_NB], tip[3];
    double q_meas[FBM_NV], v_meas[FBM_NV], tau_applied[FBM_NA];
    ctl_telemetry_t tel;
    const double total = p->ctl.duration + p->rest;
    const unsigned long n_steps = (unsigned long)floor(total / p->ctl.dt + 0.5);
    double q_row[FBM_NV], v_row[FBM_NV];
    unsigned long step, next_report = 0ul;
    int i, logged;
    for (i = 0; i < FBM_NV; ++i) {
        q[i] = i < FBM_NB ? Q_REST[i] + p->initial_deflection[i] : p->initial_arm[i - FBM_NB];
        v[i] = 0.0;
        vdot[i] = 0.0;
    }
    if (ctl_init(&p->ctl, q) != CTL_OK || plant_init() != PLANT_OK ||
        plant_set_params(p->plant_params) != PLANT_OK) {
        return EXIT_SETUP;
    }
    sensors_init(&p->sensors);
    write_header(csv);
    m->reason = "motion completed";
    for (step = 0ul; step <= n_steps; ++step) {
        const double t = (double)step * p->ctl.dt;
        ctl_status_t cs;
        plant_status_t ps;
        for (i = 0; i < FBM_NB; ++i) vdot_b_meas[i] = vdot[i];
        sensors_measure(q, v, q_meas, v_meas);
        cs = ctl_step(t, q_meas, v_meas, vdot_b_meas, tau, &tel);
        if (tip_position(q, tip) != 0) {
            return EXIT_SETUP;
        }
        logged = p->log_every > 0 && (step % (unsigned long)p->log_every == 0ul || step == n_steps);
        if (logged) {
            write_row(csv, t, (int)cs, q, v, tau, tip, &tel);
        } else {
            memcpy(q_row, q, sizeof q_row); /* kept in case this is the last step */
            memcpy(v_row, v, sizeof v_row);
        }
        update_metrics(m, q, tip, tau, &tel);
        m->final_time = t;
        m->steps = step + 1ul;
        if (step >= next_report) {
            printf("progress %.3f\n", (double)step / (double)n_steps);
            fflush(stdout);
            next_report += n_steps / 100ul + 1ul;
        }
        if (step == n_steps) {
            break;
        }
        sensors_actuate(tau, tau_applied);
        ps = plant_rk4(q, v, tau_applied, p->ctl.dt, &p->plant, vdot);
        if (ps != PLANT_OK) {
            if (!logged && p->log_every > 0) {
                write_row(csv, t, (int)cs, q_row, v_row, tau, tip, &tel); /* a log ends at its last step */
            }
            m->breakdown = 1;
            m->reason = plant_status_name(ps);
            m->final_time = t + p->ctl.dt;
            break;
        }
    }
    (void)ctl_terminate();
    return EXIT_DONE;
}

/* Close a file written under its .partial name; 0 and the file removed on any write error. */
static int close_partial(FILE *f, const char *partial)
{
    int ok = !ferror(f);
    ok = (fclose(f) == 0) && ok;
    if (!ok) {
        remove(partial);
        fprintf(stderr, "fbm_sil: cannot write %s\n", partial);
    }
    return ok;
}

/* The final name's last path component (the JSON names its CSV by it). */
static const char *base_name(const char *path)
{
    const char *slash = strrchr(path, '/');
    return slash != NULL ? slash + 1 : path;
}

int main(int argc, char **argv)
{
    static sil_params_t params;
    static metrics_t metrics;
    char err[512], csv_name[PATH_MAX_LEN], csv_part[PATH_MAX_LEN], json_name[PATH_MAX_LEN],
        json_part[PATH_MAX_LEN];
    FILE *csv, *json;
    struct timespec start, end;
    long csv_bytes;
    int rc;
    if (argc != 3) {
        fprintf(stderr, "usage: fbm_sil PARAMS OUT_PREFIX   (model %s)\n", FBM_MODEL_NAME);
        return EXIT_USAGE;
    }
    if (sil_params_read(argv[1], &params, err, sizeof err) != 0) {
        fprintf(stderr, "fbm_sil: %s: %s\n", argv[1], err);
        return EXIT_USAGE;
    }
    if (strlen(argv[2]) + 16 > PATH_MAX_LEN) {
        fprintf(stderr, "fbm_sil: output prefix too long\n");
        return EXIT_USAGE;
    }
    sprintf(csv_name, "%s.csv", argv[2]);
    sprintf(csv_part, "%s.csv.partial", argv[2]);
    sprintf(json_name, "%s.json", argv[2]);
    sprintf(json_part, "%s.json.partial", argv[2]);
    csv = fopen(csv_part, "w");
    if (csv == NULL) {
        fprintf(stderr, "fbm_sil: cannot open %s for writing\n", csv_part);
        return EXIT_IO;
    }
    clock_gettime(CLOCK_MONOTONIC, &start);
    rc = run(&params, csv, &metrics);
    clock_gettime(CLOCK_MONOTONIC, &end);
    if (rc != EXIT_DONE) {
        fclose(csv);
        remove(csv_part);
        fprintf(stderr, "fbm_sil: the controller or the plant could not be set up\n");
        return rc;
    }
    json = fopen(json_part, "w");
    if (json == NULL) {
        fclose(csv);
        remove(csv_part);
        fprintf(stderr, "fbm_sil: cannot open %s for writing\n", json_part);
        return EXIT_IO;
    }
    /* Both files are complete and closed under their .partial names before either is renamed,
     * so the old pair stays until the new one is whole; the JSON names its CSV and its size, so
     * a pair mixed by a kill between the two renames is detected by the reader. */
    fflush(csv);
    csv_bytes = ftell(csv);
    write_json(json, &metrics, &params,
               (double)(end.tv_sec - start.tv_sec) + 1e-9 * (double)(end.tv_nsec - start.tv_nsec),
               base_name(csv_name), csv_bytes);
    if (!close_partial(csv, csv_part)) {
        fclose(json);
        remove(json_part);
        return EXIT_IO;
    }
    if (!close_partial(json, json_part)) {
        remove(csv_part);
        return EXIT_IO;
    }
    if (rename(csv_part, csv_name) != 0 || rename(json_part, json_name) != 0) {
        remove(csv_part);
        remove(json_part);
        fprintf(stderr, "fbm_sil: cannot rename the logs into place at %s\n", argv[2]);
        return EXIT_IO;
    }
    printf("%s %s at t = %.3f s: %s\n", FBM_MODEL_NAME, metrics.breakdown ? "breakdown" : "completed",
           metrics.final_time, metrics.reason);
    return EXIT_DONE;
}
