/* MuJoCo's RK4 step on the model's URDF, for the benchmark (bench/mujoco_rk4.c). */
#ifndef BENCH_MUJOCO_RK4_H
#define BENCH_MUJOCO_RK4_H

#ifdef __cplusplus
extern "C" {
#endif

/* Load the URDF with mj_loadXML and make it the plant of runtime_c/plant.c: RK4 at dt,
 * the given gravity, a spring (stiffness, rest) and a damper on every degree of freedom,
 * joint limits and contacts disabled. joint_names (nv entries) must be MuJoCo's joint order.
 * Returns 0, or -1 with a message in err. */
int mjb_init(const char *urdf, int nv, const char *const *joint_names, const double *stiffness,
             const double *rest, const double *damping, const double gravity[3], double dt,
             char *err, int err_size);

/* One mj_step from (q, v) with the generalised force tau_all (nv, qfrc_applied) held. */
void mjb_step(const double *q, const double *v, const double *tau_all, double *q_out, double *v_out);

/* The joint-space inertia at q (nv x nv, column-major), to check the model is the same. */
void mjb_mass(const double *q, double *M);

/* MuJoCo's version string. */
const char *mjb_version(void);

void mjb_free(void);

#ifdef __cplusplus
}
#endif

#endif
