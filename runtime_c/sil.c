/* Software-in-the-loop run: the controller of ctl.c against the plant of plant.c, through the
 * sensor and actuator models of sensors.c (off unless the parameter file sets them).
 *
 * usage: fbm_sil [--allow-large-log] PARAMS OUT_PREFIX
 *        fbm_sil --check PARAMS     validate PARAMS only: "ok: N steps, at most R rows, a log of
 *                                   at most B bytes"
 *        fbm_sil --describe         what this executable was built from: its model, the input
 *                                   hash of the model's files and the digest of the generated code
 *
 * Reads and validates PARAMS (params.h), runs the scenario at the fixed step, and writes
 * OUT_PREFIX.csv (every log_every-th control step and the last) and OUT_PREFIX.json (metrics). A
 * run whose log could exceed SIL_LOG_MAX bytes (an upper bound from the rows and the columns) is refused
 * unless --allow-large-log is given. Both logs are written under a .partial name, closed, and
 * renamed when complete: a failed or interrupted run leaves no half-written log under the final
 * names. The JSON names its CSV, its size and its CRC-32, so a pair mixed by a kill between the
 * two renames is detected by the reader (codegen/logs.py). SIGINT, SIGTERM, SIGHUP and SIGPIPE
 * (the reader of the progress lines is gone) stop the run at the next step: the partial files
 * are removed and the process ends by the same signal; SIGXFSZ is ignored, so a file-size limit
 * is a write error like a full disk. A breakdown of the plant is a result: the
 * run stops, the logs are written with the time and the reason, and the exit status is 0.
 * Exit status: 0 run done, 2 usage or parameter error, 3 I/O error, 4 controller set-up error. */
#define _POSIX_C_SOURCE 199309L /* clock_gettime, sigaction: this executable is the host side */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "ctl.h"
#include "genfn.h"
#include "params.h"
#include "plant.h"
#include "sensors.h"

enum { EXIT_DONE = 0, EXIT_USAGE = 2, EXIT_IO = 3, EXIT_SETUP = 4, RUN_STOPPED = -1 };
enum { PATH_MAX_LEN = 4096 };

/* The largest log written without --allow-large-log (bytes, estimated from above). */
#define SIL_LOG_MAX 1e9
/* The most characters of one logged value with its separator: "%.17g" of a negative double with
 * a three-digit exponent, "-1.2345678901234567e-308", and a comma or the line's end. */
#define SIL_VALUE_MAX 25.0

/* The signal that asked the run to stop, 0 if none. */
static volatile sig_atomic_t g_signal = 0;

static void on_signal(int sig) { g_signal = sig; }

static void catch_signals(void)
{
    static const int SIGNALS[] = {SIGINT, SIGTERM, SIGHUP, SIGPIPE};
    struct sigaction sa;
    size_t i;
    (void)memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    (void)sigemptyset(&sa.sa_mask);
    for (i = 0u; i < sizeof SIGNALS / sizeof SIGNALS[0]; ++i) {
        (void)sigaction(SIGNALS[i], &sa, NULL);
    }
    (void)signal(SIGXFSZ, SIG_IGN); /* a file-size limit is a write error (exit 3), not a crash */
}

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

static int n_columns(void)
{
    int g, n = 0;
    for (g = 0; g < N_COLUMN_GROUPS; ++g) {
        n += COLUMNS[g].count == 0 ? 1 : COLUMNS[g].count;
    }
    return n;
}

/* The control steps after t = 0 (the parser bounds (duration + rest) / dt by FBM_MAX_STEPS). */
static unsigned long n_steps(const sil_params_t *p)
{
    return (unsigned long)floor((p->ctl.duration + p->rest) / p->ctl.dt + 0.5);
}

/* The rows of the CSV, at most: every log_every-th step and the last (none with log_every = 0). */
static double n_rows(const sil_params_t *p)
{
    return p->log_every > 0 ? floor((double)n_steps(p) / (double)p->log_every) + 2.0 : 0.0;
}

/* An upper bound of the CSV's size: every row at its longest, and the header (shorter than one). */
static double log_bytes_max(const sil_params_t *p)
{
    return (n_rows(p) + 1.0) * (double)n_columns() * SIL_VALUE_MAX;
}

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
    for (i = 0; i < n; ++i) fprintf(f, ",%.17g", x[i]);
}

static void write_row(FILE *f, double t, int status, const double q[FBM_NV], const double v[FBM_NV],
                      const double tau[FBM_NA], const double tip[3], const ctl_telemetry_t *tel)
{
    /* in the order of COLUMNS */
    fprintf(f, "%.17g,%d,%d", t, tel->mode, status);
    write_numbers(f, q, FBM_NV);
    write_numbers(f, v, FBM_NV);
    write_numbers(f, tau, FBM_NA);
    fprintf(f, ",%.17g,%.17g", tel->det_a, tel->margin);
    write_numbers(f, tip, 3);
    write_numbers(f, tel->ref + FBM_REF_P_D, 3);
    write_numbers(f, tel->vdot_b, FBM_NB);
    write_numbers(f, tel->momentum, FBM_NMOM);
    write_numbers(f, tel->mom_hold, FBM_NMOM);
    write_numbers(f, &tel->kl, 1);
    write_numbers(f, tel->ref, FBM_NREF);
    fprintf(f, ",%.17g,%u\n", tel->s, tel->health.flags);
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
    for (i = 0; i < n; ++i) fprintf(f, "%s%.17g", i ? ", " : "", x[i]);
    fputs("],\n", f);
}

/* The CSV as written: its size and CRC-32 (the reflected polynomial 0xEDB88320 of zlib and
 * Python's zlib.crc32), read back from the closed file. */
typedef struct {
    unsigned long bytes;
    unsigned long crc32;
} csv_sum_t;

static int sum_file(const char *path, csv_sum_t *sum)
{
    static unsigned char buf[65536];
    static unsigned long table[256];
    unsigned long crc = 0xFFFFFFFFul;
    size_t n, i;
    int k, ok;
    FILE *f;
    for (i = 0u; i < 256u; ++i) {
        unsigned long c = (unsigned long)i;
        for (k = 0; k < 8; ++k) {
            c = (c & 1ul) ? 0xEDB88320ul ^ (c >> 1) : c >> 1;
        }
        table[i] = c;
    }
    f = fopen(path, "rb");
    if (f == NULL) {
        return 0;
    }
    sum->bytes = 0ul;
    while ((n = fread(buf, 1u, sizeof buf, f)) > 0u) {
        for (i = 0u; i < n; ++i) {
            crc = table[(crc ^ buf[i]) & 0xFFul] ^ (crc >> 8);
        }
        sum->bytes += (unsigned long)n;
    }
    ok = !ferror(f);
    ok = (fclose(f) == 0) && ok;
    sum->crc32 = (crc ^ 0xFFFFFFFFul) & 0xFFFFFFFFul;
    return ok;
}

static void write_json(FILE *f, const metrics_t *m, const sil_params_t *p, double wall, const char *csv,
                       const csv_sum_t *sum)
{
    fputs("{\n", f);
    fprintf(f, "  \"model\": \"%s\",\n", FBM_MODEL_NAME);
    fprintf(f, "  \"input_hash\": \"%s\",\n", FBM_INPUT_HASH);
    fprintf(f, "  \"code_digest\": \"%s\",\n", FBM_CODE_DIGEST);
    fprintf(f, "  \"csv\": \"%s\",\n", csv);
    fprintf(f, "  \"csv_bytes\": %lu,\n", sum->bytes);
    fprintf(f, "  \"csv_crc32\": %lu,\n", sum->crc32);
    write_names(f, "  \"columns\": [", ", ", "\"");
    fputs("],\n", f);
    fprintf(f, "  \"status\": \"%s\",\n", m->breakdown ? "breakdown" : "completed");
    fprintf(f, "  \"reason\": \"%s\",\n", m->reason);
    fprintf(f, "  \"final_time\": %.17g,\n", m->final_time);
    fprintf(f, "  \"planned_time\": %.17g,\n", p->ctl.duration + p->rest);
    fprintf(f, "  \"steps\": %lu,\n", m->steps);
    fprintf(f, "  \"dt\": %.17g,\n", p->ctl.dt);
    write_list(f, "max_base_deflection", m->max_deflection, FBM_NB);
    fprintf(f, "  \"max_tip_error\": %.17g,\n", m->max_tip_error);
    fprintf(f, "  \"max_torque_ratio\": %.17g,\n", m->max_torque_ratio);
    fprintf(f, "  \"log_every\": %d,\n", p->log_every);
    write_list(f, "max_tip_error_axis", m->max_tip_error_axis, 3);
    fprintf(f, "  \"final_tip_error\": %.17g,\n", m->final_tip_error);
    fprintf(f, "  \"t_in\": %.17g,\n", m->t_in);
    fprintf(f, "  \"t_out\": %.17g,\n", m->t_out);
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
    const unsigned long last = n_steps(p);
    double q_row[FBM_NV], v_row[FBM_NV];
    unsigned long step, next_report = 0ul;
    int i;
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
    for (step = 0ul; step <= last; ++step) {
        const double t = (double)step * p->ctl.dt;
        ctl_status_t cs;
        plant_status_t ps;
        int logged;
        if (g_signal != 0) {
            (void)ctl_terminate();
            return RUN_STOPPED;
        }
        for (i = 0; i < FBM_NB; ++i) vdot_b_meas[i] = vdot[i];
        sensors_measure(q, v, q_meas, v_meas);
        cs = ctl_step(t, q_meas, v_meas, vdot_b_meas, tau, &tel);
        if (tip_position(q, tip) != 0) {
            (void)ctl_terminate();
            return EXIT_SETUP;
        }
        logged = p->log_every > 0 && (step % (unsigned long)p->log_every == 0ul || step == last);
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
            printf("progress %.3f\n", last > 0ul ? (double)step / (double)last : 1.0);
            fflush(stdout);
            next_report += last / 100ul + 1ul;
        }
        if (step == last) {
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

static void usage(FILE *f)
{
    fprintf(f, "usage: fbm_sil [--allow-large-log] PARAMS OUT_PREFIX | --check PARAMS | --describe   "
               "(model %s; a log above %.0f bytes needs --allow-large-log)\n", FBM_MODEL_NAME, SIL_LOG_MAX);
}

/* The output prefix must name a file: not empty, not ending in '/', room for the suffixes. */
static int check_prefix(const char *prefix)
{
    if (strlen(prefix) + 16u > (size_t)PATH_MAX_LEN) {
        fprintf(stderr, "fbm_sil: output prefix too long\n");
        return 0;
    }
    if (base_name(prefix)[0] == '\0') {
        fprintf(stderr, "fbm_sil: output prefix '%s' has no file name (expected e.g. out/%s/run)\n", prefix,
                FBM_MODEL_NAME);
        return 0;
    }
    return 1;
}

static int read_params(const char *path, sil_params_t *params)
{
    char err[512];
    if (sil_params_read(path, params, err, sizeof err) != 0) {
        fprintf(stderr, "fbm_sil: %s: %s\n", path, err);
        return 0;
    }
    return 1;
}

/* Remove the partial logs of a run a signal stopped, say so, and end by that signal. */
static int stopped(const char *csv_part, const char *json_part)
{
    const int sig = (int)g_signal;
    remove(csv_part);
    remove(json_part);
    fprintf(stderr, "fbm_sil: stopped by signal %d; no log written\n", sig);
    (void)signal(sig, SIG_DFL);
    (void)raise(sig);
    return 128 + sig;
}

/* Write the JSON of a finished run beside the closed CSV, then rename both into place. */
static int finish(const metrics_t *metrics, const sil_params_t *params, double wall, const char *prefix)
{
    char csv_name[PATH_MAX_LEN], csv_part[PATH_MAX_LEN], json_name[PATH_MAX_LEN], json_part[PATH_MAX_LEN];
    csv_sum_t sum;
    FILE *json;
    sprintf(csv_name, "%s.csv", prefix);
    sprintf(csv_part, "%s.csv.partial", prefix);
    sprintf(json_name, "%s.json", prefix);
    sprintf(json_part, "%s.json.partial", prefix);
    if (!sum_file(csv_part, &sum)) {
        remove(csv_part);
        fprintf(stderr, "fbm_sil: cannot read back %s\n", csv_part);
        return EXIT_IO;
    }
    json = fopen(json_part, "w");
    if (json == NULL) {
        remove(csv_part);
        fprintf(stderr, "fbm_sil: cannot open %s for writing\n", json_part);
        return EXIT_IO;
    }
    write_json(json, metrics, params, wall, base_name(csv_name), &sum);
    if (!close_partial(json, json_part)) {
        remove(csv_part);
        return EXIT_IO;
    }
    if (g_signal != 0) {
        return stopped(csv_part, json_part);
    }
    /* Both files are complete and closed under their .partial names before either is renamed,
     * so the old pair stays until the new one is whole; a kill between the two renames leaves a
     * new CSV beside the old JSON, which names another size and CRC: the reader refuses it. */
    if (rename(csv_part, csv_name) != 0 || rename(json_part, json_name) != 0) {
        remove(csv_part);
        remove(json_part);
        fprintf(stderr, "fbm_sil: cannot rename the logs into place at %s\n", prefix);
        return EXIT_IO;
    }
    return EXIT_DONE;
}

int main(int argc, char **argv)
{
    static sil_params_t params;
    static metrics_t metrics;
    char csv_part[PATH_MAX_LEN], json_part[PATH_MAX_LEN];
    const char *params_path, *prefix;
    FILE *csv;
    struct timespec start, end;
    int rc, allow_large = 0;
    catch_signals();
    if (argc == 2 && strcmp(argv[1], "--describe") == 0) {
        printf("model %s\ninput_hash %s\ncode_digest %s\n", FBM_MODEL_NAME, FBM_INPUT_HASH, FBM_CODE_DIGEST);
        return EXIT_DONE;
    }
    if (argc == 2 && strcmp(argv[1], "--help") == 0) {
        usage(stdout);
        return EXIT_DONE;
    }
    if (argc == 3 && strcmp(argv[1], "--check") == 0) {
        if (!read_params(argv[2], &params)) {
            return EXIT_USAGE;
        }
        printf("ok: %lu steps, at most %.0f rows, a log of at most %.0f bytes\n", n_steps(&params) + 1ul,
               n_rows(&params), log_bytes_max(&params));
        return EXIT_DONE;
    }
    if (argc == 4 && strcmp(argv[1], "--allow-large-log") == 0) {
        allow_large = 1;
    }
    if (argc != 3 + allow_large || argv[1 + allow_large][0] == '-') {
        usage(stderr);
        return EXIT_USAGE;
    }
    params_path = argv[1 + allow_large];
    prefix = argv[2 + allow_large];
    if (!read_params(params_path, &params) || !check_prefix(prefix)) {
        return EXIT_USAGE;
    }
    if (!allow_large && log_bytes_max(&params) > SIL_LOG_MAX) {
        fprintf(stderr, "fbm_sil: %s: the log could take %.0f MB (%.0f rows of %d columns), more than the "
                        "%.0f MB allowed; shorten the run, raise dt or log_every, or pass --allow-large-log\n",
                params_path, log_bytes_max(&params) / 1e6, n_rows(&params), n_columns(), SIL_LOG_MAX / 1e6);
        return EXIT_USAGE;
    }
    sprintf(csv_part, "%s.csv.partial", prefix);
    sprintf(json_part, "%s.json.partial", prefix);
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
        if (rc == RUN_STOPPED) {
            return stopped(csv_part, json_part);
        }
        remove(csv_part);
        fprintf(stderr, "fbm_sil: the controller or the plant could not be set up\n");
        return rc;
    }
    if (!close_partial(csv, csv_part)) {
        return EXIT_IO;
    }
    rc = finish(&metrics, &params,
                (double)(end.tv_sec - start.tv_sec) + 1e-9 * (double)(end.tv_nsec - start.tv_nsec), prefix);
    if (rc != EXIT_DONE) {
        return rc;
    }
    printf("%s %s at t = %.3f s: %s\n", FBM_MODEL_NAME, metrics.breakdown ? "breakdown" : "completed",
           metrics.final_time, metrics.reason);
    return EXIT_DONE;
}
