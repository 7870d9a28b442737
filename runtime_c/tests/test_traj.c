/* The trajectory (traj.c) against its closed forms: the quintic's boundary conditions and known
 * values, the re-plan's continuity of s, sdot and sddot at the re-plan and at the goal, the
 * derivatives it reports against differences of s, the reference built from a path point, and
 * the projection onto the path. Prints one line per check and "N passed, M failed"; exit status
 * 0 when all pass. */
#include <math.h>
#include <stdio.h>

#include "check.h"
#include "traj.h"

static const double P0[3] = {0.3, 0.1, -0.2};
static const double R0[9] = {0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0};
static const double LENGTH = 0.55;
static const double T = 3.5;

static void unit_direction(double dir[3])
{
    const double d[3] = {-2.0, 1.0, 2.0};
    int i;
    for (i = 0; i < 3; ++i) {
        dir[i] = d[i] / 3.0;
    }
}

/* |(s, sdot, sddot)(t) - (s, sd, sdd)| relative to the scales 1, 1/T and 1/T^2 of the law. */
static double law_error(const traj_t *traj, double t, double s, double sd, double sdd, double scale)
{
    double a, b, c;
    traj_time_law(traj, t, &a, &b, &c);
    return fmax(fabs(a - s), fmax(fabs(b - sd) * scale, fabs(c - sdd) * scale * scale));
}

/* The nominal law in closed form, in u = t / T (derivatives per unit u). */
static double nominal_s(double u) { return u * u * u * (10.0 - 15.0 * u + 6.0 * u * u); }
static double nominal_sdot(double u) { return 30.0 * u * u * (1.0 - u) * (1.0 - u); }
static double nominal_sddot(double u) { return 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u); }

static void test_nominal_quintic(void)
{
    traj_t traj;
    double dir[3];
    unit_direction(dir);
    traj_init(&traj, P0, R0, dir, LENGTH, T);
    check(law_error(&traj, 0.0, 0.0, 0.0, 0.0, T) <= 0.0, "s, sdot, sddot = 0, 0, 0 at t = 0 exactly");
    check(law_error(&traj, -1.0, 0.0, 0.0, 0.0, T) <= 0.0, "before the start: s = 0 at rest");
    check(law_error(&traj, T, 1.0, 0.0, 0.0, T) <= 0.0 && law_error(&traj, T + 5.0, 1.0, 0.0, 0.0, T) <= 0.0,
          "at and after T: s = 1 at rest");
    check(law_error(&traj, T * (1.0 - 1e-3), nominal_s(1.0 - 1e-3), nominal_sdot(1.0 - 1e-3) / T,
                    nominal_sddot(1.0 - 1e-3) / (T * T), T) <= 1e-13,
          "just before T (u = 1 - 1e-3): the closed form, continuous into s = 1 at rest");
    check(law_error(&traj, 0.5 * T, 0.5, 1.875 / T, 0.0, T) <= 1e-13, "u = 1/2: s = 1/2, sdot = 15 / (8T), sddot = 0");
    check(law_error(&traj, 0.25 * T, 106.0 / 1024.0, 270.0 / 256.0 / T, 5.625 / (T * T), T) <= 1e-13,
          "u = 1/4: s = 106/1024, sdot = 270 / (256 T), sddot = 45 / (8 T^2)");
}

/* The derivatives reported against central differences of s and sdot at interior times. */
static double derivative_error(const traj_t *traj, double t0, double duration)
{
    const double h = 1e-4 * duration;
    double worst = 0.0;
    int k;
    for (k = 1; k < 10; ++k) {
        const double t = t0 + 0.1 * (double)k * duration;
        double s[3], sd[3], sdd[3];
        traj_time_law(traj, t - h, &s[0], &sd[0], &sdd[0]);
        traj_time_law(traj, t, &s[1], &sd[1], &sdd[1]);
        traj_time_law(traj, t + h, &s[2], &sd[2], &sdd[2]);
        worst = fmax(worst, fabs((s[2] - s[0]) / (2.0 * h) - sd[1]) * duration);
        worst = fmax(worst, fabs((sd[2] - sd[0]) / (2.0 * h) - sdd[1]) * duration * duration);
    }
    return worst;
}

static void test_replan(void)
{
    /* from points of the nominal law, and from states it never has (moving back, decelerating) */
    const double t1[4] = {1.2, 2.0, 2.6, 1.0};
    const double extra[4][3] = {{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, {0.4, -0.3, -0.5}};
    const double T2[4] = {2.3, 3.0, 0.9, 1.7};
    double dir[3];
    char what[200];
    int j;
    unit_direction(dir);
    for (j = 0; j < 4; ++j) {
        traj_t traj;
        double s, sd, sdd;
        traj_init(&traj, P0, R0, dir, LENGTH, T);
        traj_time_law(&traj, t1[j], &s, &sd, &sdd);
        if (j == 3) {
            s = extra[j][0];
            sd = extra[j][1];
            sdd = extra[j][2];
        }
        traj_replan(&traj, t1[j], s, sd, sdd, T2[j]);
        (void)snprintf(what, sizeof what,
                       "re-plan at %g s from (%g, %g, %g) over %g s: s, sdot, sddot continuous at the re-plan",
                       t1[j], s, sd, sdd, T2[j]);
        check(law_error(&traj, t1[j], s, sd, sdd, T2[j]) <= 1e-15, what);
        {
            /* towards the goal the error vanishes linearly (sddot with a finite jerk) */
            const double near = law_error(&traj, t1[j] + T2[j] * (1.0 - 1e-8), 1.0, 0.0, 0.0, T2[j]);
            const double far = law_error(&traj, t1[j] + T2[j] * (1.0 - 1e-6), 1.0, 0.0, 0.0, T2[j]);
            (void)snprintf(what, sizeof what,
                           "  and at the goal: (1, 0, 0) from t1 + T2 on, approached linearly (%.3g, %.3g at 1e-6, 1e-8 before)",
                           far, near);
            check(law_error(&traj, t1[j] + 1.5 * T2[j], 1.0, 0.0, 0.0, T2[j]) <= 0.0 && near <= 1e-6 &&
                      fabs(far / near - 100.0) <= 1.0,
                  what);
        }
        (void)snprintf(what, sizeof what, "  sdot and sddot are the derivatives of s and sdot (%.2g)",
                       derivative_error(&traj, t1[j], T2[j]));
        check(derivative_error(&traj, t1[j], T2[j]) <= 1e-6, what);
    }
}

static void test_reference_and_projection(void)
{
    traj_t traj;
    double dir[3], ref[FBM_NREF], p[3], worst = 0.0;
    const double normal[3] = {1.0 / 3.0, 2.0 / 3.0, 0.0}; /* orthogonal to dir: (-2 + 2 + 0) / 9 */
    int i;
    unit_direction(dir);
    traj_init(&traj, P0, R0, dir, LENGTH, T);
    traj_reference(&traj, 0.4, 0.7, -1.1, ref);
    for (i = 0; i < 3; ++i) {
        worst = fmax(worst, fabs(ref[FBM_REF_P_D + i] - (P0[i] + 0.4 * LENGTH * dir[i])));
        worst = fmax(worst, fabs(ref[FBM_REF_V_D + i] - 0.7 * LENGTH * dir[i]));
        worst = fmax(worst, fabs(ref[FBM_REF_VDOT_D + i] + 1.1 * LENGTH * dir[i]));
        worst = fmax(worst, fabs(ref[FBM_REF_V_D + 3 + i]) + fabs(ref[FBM_REF_VDOT_D + 3 + i]));
    }
    for (i = 0; i < 9; ++i) {
        worst = fmax(worst, fabs(ref[FBM_REF_R_D + i] - R0[i]));
    }
    check(worst <= 1e-16, "the reference of s, sdot, sddot: p0 + s L d, sdot L d, sddot L d, R0, no rotation");
    for (i = 0; i < 3; ++i) {
        p[i] = P0[i] + 0.37 * LENGTH * dir[i] + 0.05 * normal[i];
    }
    check(fabs(traj_project(&traj, p) - 0.37) <= 1e-15, "a point off the path projects to the s of its foot");
    for (i = 0; i < 3; ++i) {
        p[i] = P0[i] - 0.1 * dir[i];
    }
    check(same(traj_project(&traj, p), 0.0), "a point before the start projects to s = 0");
    for (i = 0; i < 3; ++i) {
        p[i] = P0[i] + 1.2 * LENGTH * dir[i];
    }
    check(same(traj_project(&traj, p), 1.0), "a point past the goal projects to s = 1");
}

int main(void)
{
    test_nominal_quintic();
    test_replan();
    test_reference_and_projection();
    return check_summary();
}
