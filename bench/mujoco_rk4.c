/* MuJoCo's RK4 step on the same URDF as the generated plant (see mujoco_rk4.h). */
#include "mujoco_rk4.h"

#ifdef BENCH_WITH_MUJOCO /* built without MuJoCo, this file is empty */

#include <stdio.h>
#include <string.h>

#include <mujoco/mujoco.h>

static mjModel *g_m = NULL;
static mjData *g_d = NULL;

int mjb_init(const char *urdf, int nv, const char *const *joint_names, const double *stiffness,
             const double *rest, const double *damping, const double gravity[3], double dt,
             char *err, int err_size)
{
    char load_err[1000] = "";
    int j;
    g_m = mj_loadXML(urdf, NULL, load_err, (int)sizeof load_err);
    if (g_m == NULL) {
        snprintf(err, (size_t)err_size, "mj_loadXML(%s): %s", urdf, load_err);
        return -1;
    }
    if (g_m->nq != nv || g_m->nv != nv || g_m->njnt != nv) {
        snprintf(err, (size_t)err_size, "MuJoCo model has nq %d nv %d njnt %d, expected %d", (int)g_m->nq,
                 (int)g_m->nv, (int)g_m->njnt, nv);
        return -1;
    }
    for (j = 0; j < nv; ++j) {
        const char *name = mj_id2name(g_m, mjOBJ_JOINT, j);
        if (name == NULL || strcmp(name, joint_names[j]) != 0 || g_m->jnt_dofadr[j] != j ||
            g_m->jnt_qposadr[j] != j) {
            snprintf(err, (size_t)err_size, "MuJoCo joint %d is %s, expected %s", j,
                     name ? name : "(unnamed)", joint_names[j]);
            return -1;
        }
        g_m->jnt_stiffness[j] = stiffness[j];
        g_m->qpos_spring[j] = rest[j];
        g_m->dof_damping[j] = damping[j];
        g_m->dof_armature[j] = 0.0;
        g_m->dof_frictionloss[j] = 0.0;
    }
    g_m->opt.integrator = mjINT_RK4;
    g_m->opt.timestep = dt;
    for (j = 0; j < 3; ++j) g_m->opt.gravity[j] = gravity[j];
    g_m->opt.disableflags |= mjDSBL_LIMIT | mjDSBL_CONTACT;
    g_d = mj_makeData(g_m);
    if (g_d == NULL) {
        snprintf(err, (size_t)err_size, "mj_makeData failed");
        return -1;
    }
    return 0;
}

void mjb_step(const double *q, const double *v, const double *tau_all, double *q_out, double *v_out)
{
    const int nv = (int)g_m->nv;
    memcpy(g_d->qpos, q, sizeof(double) * (size_t)nv);
    memcpy(g_d->qvel, v, sizeof(double) * (size_t)nv);
    memcpy(g_d->qfrc_applied, tau_all, sizeof(double) * (size_t)nv);
    g_d->time = 0.0;
    mj_step(g_m, g_d);
    memcpy(q_out, g_d->qpos, sizeof(double) * (size_t)nv);
    memcpy(v_out, g_d->qvel, sizeof(double) * (size_t)nv);
}

void mjb_mass(const double *q, double *M)
{
    memcpy(g_d->qpos, q, sizeof(double) * (size_t)g_m->nv);
    mj_forward(g_m, g_d);
    mj_fullM(g_m, g_d, M); /* row-major; symmetric, so also column-major */
}

const char *mjb_version(void) { return mj_versionString(); }

void mjb_free(void)
{
    if (g_d) mj_deleteData(g_d);
    if (g_m) mj_deleteModel(g_m);
    g_d = NULL;
    g_m = NULL;
}

#else
typedef int bench_mujoco_rk4_unavailable; /* ISO C: a translation unit is not empty */
#endif
