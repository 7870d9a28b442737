/* The simulated plant: the full nonlinear model of eq. 1 (the generated forward dynamics with
 * the base springs and dampers and D_m), integrated by RK4 at a fixed step with the torque held
 * over the step, and breakdown detection. The plant can differ from the model the controller was
 * generated from: plant_set_params gives it other masses, centres of mass, inertias, a payload,
 * stiffness and damping (the generated fd_param); at the nominal parameters it runs the generated
 * fd, exactly as before. */
#ifndef PLANT_H
#define PLANT_H

#include "fbm_model.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    PLANT_OK = 0,
    PLANT_NONFINITE = 1,         /* the state is not finite */
    PLANT_DEFLECTION = 2,        /* |q_b - q_rest| exceeds max_deflection */
    PLANT_RATE = 3,              /* |v_all| exceeds max_rate */
    PLANT_ERR_WORK = 4,          /* the forward dynamics needs more work memory than reserved */
    PLANT_ERR_NULL = 5           /* a required pointer argument is NULL */
} plant_status_t;

typedef struct {
    double max_deflection;       /* breakdown bound on |q_b - q_rest| (m or rad) */
    double max_rate;             /* breakdown bound on |v_all| (m/s or rad/s) */
} plant_limits_t;

/* Check the generated forward dynamics' work sizes (fd and fd_param). */
plant_status_t plant_init(void);

/* The plant's parameters, FBM_NPLANT entries in the layout of codegen/contract.py plant_layout
 * (FBM_PLANT_* offsets: mass and inertia scales, centre-of-mass offsets, payload, stiffness,
 * damping and joint damping scales). Values equal to FBM_PLANT_NOMINAL select the generated fd
 * (the model the controller has compiled in), anything else fd_param with these values. NULL
 * restores the nominal plant. Not validated here: the parameter file's ranges (params.c) are. */
plant_status_t plant_set_params(const double plant[FBM_NPLANT]);

/* One RK4 step of length dt with tau held.
 * \param[in,out] q     q_all (dim FBM_NV)
 * \param[in,out] v     v_all (dim FBM_NV)
 * \param[in]     tau   actuated torques (dim FBM_NA)
 * \param[in]     dt    step (s)
 * \param[in]     limits breakdown bounds
 * \param[out]    vdot  acceleration at the start of the step (dim FBM_NV); may be NULL
 * On a breakdown the state is the state after the step (for the log) and the status says why. */
plant_status_t plant_rk4(double q[FBM_NV], double v[FBM_NV], const double tau[FBM_NA], double dt,
                         const plant_limits_t *limits, double vdot[FBM_NV]);

/* The forward dynamics at one state. */
plant_status_t plant_fd(const double q[FBM_NV], const double v[FBM_NV], const double tau[FBM_NA],
                        double vdot[FBM_NV]);

/* A static, human-readable reason for a status. */
const char *plant_status_name(plant_status_t status);

#ifdef __cplusplus
}
#endif

#endif /* PLANT_H */
