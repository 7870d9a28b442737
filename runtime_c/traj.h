/* The straight-line tip path with the quintic time law s(t) = 10u^3 - 15u^4 + 6u^5 (u = t/T),
 * orientation held; re-planning to rest from any (s, sdot, sddot); projection of a point. */
#ifndef TRAJ_H
#define TRAJ_H

#include "fbm_model.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    double p0[3];     /* start of the path, world frame (m) */
    double R0[9];     /* orientation held along the path, column-major */
    double dir[3];    /* unit direction of the path */
    double length;    /* m */
    double t0;        /* start time of the current time law (s) */
    double T;         /* its duration (s) */
    double c[6];      /* s(t0 + tau) = sum c[i] tau^i for 0 <= tau <= T; s = 1 afterwards */
} traj_t;

/* The nominal path: from p0 along dir for length, in time T from t = 0. */
void traj_init(traj_t *traj, const double p0[3], const double R0[9], const double dir[3],
               double length, double T);

/* A new quintic from (s, sdot, sddot) at time t to rest at s = 1 after duration T. */
void traj_replan(traj_t *traj, double t, double s, double sdot, double sddot, double T);

/* Path parameter and its derivatives at time t. */
void traj_time_law(const traj_t *traj, double t, double *s, double *sdot, double *sddot);

/* The reference (p_d, R_d column-major, V_d, Vdot_d: the layout FBM_REF_*) at a path point. */
void traj_reference(const traj_t *traj, double s, double sdot, double sddot, double ref[FBM_NREF]);

/* The path parameter of the point of the path nearest to p, clamped to [0, 1]. */
double traj_project(const traj_t *traj, const double p[3]);

#ifdef __cplusplus
}
#endif

#endif /* TRAJ_H */
