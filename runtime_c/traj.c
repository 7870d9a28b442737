/* Quintic straight-line trajectory: see traj.h. */
#include <stddef.h>

#include "traj.h"

static void set_quintic(traj_t *traj, double s, double sdot, double sddot)
{
    const double T = traj->T;
    const double h = 1.0 - s;
    traj->c[0] = s;
    traj->c[1] = sdot;
    traj->c[2] = 0.5 * sddot;
    traj->c[3] = (20.0 * h - 12.0 * sdot * T - 3.0 * sddot * T * T) / (2.0 * T * T * T);
    traj->c[4] = (-30.0 * h + 16.0 * sdot * T + 3.0 * sddot * T * T) / (2.0 * T * T * T * T);
    traj->c[5] = (12.0 * h - 6.0 * sdot * T - sddot * T * T) / (2.0 * T * T * T * T * T);
}

void traj_init(traj_t *traj, const double p0[3], const double R0[9], const double dir[3],
               double length, double T)
{
    int i;
    if (traj == NULL || p0 == NULL || R0 == NULL || dir == NULL) {
        return;
    }
    for (i = 0; i < 3; ++i) {
        traj->p0[i] = p0[i];
        traj->dir[i] = dir[i];
    }
    for (i = 0; i < 9; ++i) {
        traj->R0[i] = R0[i];
    }
    traj->length = length;
    traj->t0 = 0.0;
    traj->T = T;
    set_quintic(traj, 0.0, 0.0, 0.0);
}

void traj_replan(traj_t *traj, double t, double s, double sdot, double sddot, double T)
{
    if (traj == NULL) {
        return;
    }
    traj->t0 = t;
    traj->T = T;
    set_quintic(traj, s, sdot, sddot);
}

void traj_time_law(const traj_t *traj, double t, double *s, double *sdot, double *sddot)
{
    const double *c;
    double tau;
    if (traj == NULL || s == NULL || sdot == NULL || sddot == NULL) {
        return;
    }
    c = traj->c;
    tau = t - traj->t0;
    if (tau < 0.0) {
        tau = 0.0;
    }
    if (tau >= traj->T) {
        *s = 1.0;
        *sdot = 0.0;
        *sddot = 0.0;
        return;
    }
    *s = c[0] + tau * (c[1] + tau * (c[2] + tau * (c[3] + tau * (c[4] + tau * c[5]))));
    *sdot = c[1] + tau * (2.0 * c[2] + tau * (3.0 * c[3] + tau * (4.0 * c[4] + tau * 5.0 * c[5])));
    *sddot = 2.0 * c[2] + tau * (6.0 * c[3] + tau * (12.0 * c[4] + tau * 20.0 * c[5]));
}

void traj_reference(const traj_t *traj, double s, double sdot, double sddot, double ref[FBM_NREF])
{
    int i;
    if (traj == NULL || ref == NULL) {
        return;
    }
    for (i = 0; i < 3; ++i) { /* the layout FBM_REF_* (codegen/contract.py) */
        ref[FBM_REF_P_D + i] = traj->p0[i] + s * traj->length * traj->dir[i];
        ref[FBM_REF_V_D + i] = sdot * traj->length * traj->dir[i];
        ref[FBM_REF_V_D + 3 + i] = 0.0;
        ref[FBM_REF_VDOT_D + i] = sddot * traj->length * traj->dir[i];
        ref[FBM_REF_VDOT_D + 3 + i] = 0.0;
    }
    for (i = 0; i < 9; ++i) {
        ref[FBM_REF_R_D + i] = traj->R0[i];
    }
}

double traj_project(const traj_t *traj, const double p[3])
{
    double s = 0.0;
    int i;
    if (traj == NULL || p == NULL) {
        return 0.0;
    }
    for (i = 0; i < 3; ++i) {
        s += (p[i] - traj->p0[i]) * traj->dir[i];
    }
    s /= traj->length;
    return s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
}
