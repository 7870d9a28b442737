/* The simulated plant: RK4 on the generated forward dynamics (see plant.h). */
#include <math.h>
#include <stddef.h>

#include "genfn.h"
#include "plant.h"

static const genfn_t FD = GENFN(fd);
static const genfn_t FD_PARAM = GENFN(fd_param);
static const double Q_REST[FBM_NV] = FBM_Q_REST;
static const double PLANT_NOMINAL[FBM_NPLANT] = FBM_PLANT_NOMINAL;
static genfn_work_mem_t g_plant_work;
static double g_plant_params[FBM_NPLANT] = FBM_PLANT_NOMINAL;
static int g_plant_param = 0;            /* 1: fd_param with g_plant_params */

plant_status_t plant_init(void)
{
    return genfn_check(&FD) == GENFN_OK && genfn_check(&FD_PARAM) == GENFN_OK ? PLANT_OK : PLANT_ERR_WORK;
}

plant_status_t plant_set_params(const double plant[FBM_NPLANT])
{
    int i;
    g_plant_param = 0;
    for (i = 0; i < FBM_NPLANT; ++i) {
        const double x = plant != NULL ? plant[i] : PLANT_NOMINAL[i];
        g_plant_params[i] = x;
        if (x < PLANT_NOMINAL[i] || x > PLANT_NOMINAL[i]) {
            g_plant_param = 1;
        }
    }
    return PLANT_OK;
}

plant_status_t plant_fd(const double q[FBM_NV], const double v[FBM_NV], const double tau[FBM_NA],
                        double vdot[FBM_NV])
{
    const double *in[4];
    double *out[1];
    if (q == NULL || v == NULL || tau == NULL || vdot == NULL) {
        return PLANT_ERR_NULL;
    }
    in[0] = q;
    in[1] = v;
    in[2] = tau;
    in[3] = g_plant_params;
    out[0] = vdot;
    if (g_plant_param) {
        return genfn_call(&FD_PARAM, &g_plant_work, in, 4, out, 1) == 0 ? PLANT_OK : PLANT_ERR_WORK;
    }
    return genfn_call(&FD, &g_plant_work, in, 3, out, 1) == 0 ? PLANT_OK : PLANT_ERR_WORK;
}

static plant_status_t classify(const double q[FBM_NV], const double v[FBM_NV],
                               const plant_limits_t *limits)
{
    int i;
    for (i = 0; i < FBM_NV; ++i) {
        if (!isfinite(q[i]) || !isfinite(v[i])) {
            return PLANT_NONFINITE;
        }
    }
    for (i = 0; i < FBM_NB; ++i) {
        if (fabs(q[i] - Q_REST[i]) > limits->max_deflection) {
            return PLANT_DEFLECTION;
        }
    }
    for (i = 0; i < FBM_NV; ++i) {
        if (fabs(v[i]) > limits->max_rate) {
            return PLANT_RATE;
        }
    }
    return PLANT_OK;
}

plant_status_t plant_rk4(double q[FBM_NV], double v[FBM_NV], const double tau[FBM_NA], double dt,
                         const plant_limits_t *limits, double vdot[FBM_NV])
{
    static const double weight[4] = {1.0, 2.0, 2.0, 1.0};
    static const double offset[4] = {0.0, 0.5, 0.5, 1.0};
    double dq[4][FBM_NV], dv[4][FBM_NV], qs[FBM_NV], vs[FBM_NV];
    int stage, i;
    if (q == NULL || v == NULL || tau == NULL || limits == NULL) {
        return PLANT_ERR_NULL;
    }
    for (stage = 0; stage < 4; ++stage) {
        for (i = 0; i < FBM_NV; ++i) {
            const double h = stage == 0 ? 0.0 : offset[stage] * dt;
            qs[i] = q[i] + (stage == 0 ? 0.0 : h * dq[stage - 1][i]);
            vs[i] = v[i] + (stage == 0 ? 0.0 : h * dv[stage - 1][i]);
        }
        for (i = 0; i < FBM_NV; ++i) {
            dq[stage][i] = vs[i];
        }
        if (plant_fd(qs, vs, tau, dv[stage]) != PLANT_OK) {
            return PLANT_ERR_WORK;
        }
    }
    for (i = 0; i < FBM_NV; ++i) {
        double sq = 0.0, sv = 0.0;
        for (stage = 0; stage < 4; ++stage) {
            sq += weight[stage] * dq[stage][i];
            sv += weight[stage] * dv[stage][i];
        }
        if (vdot != NULL) {
            vdot[i] = dv[0][i];
        }
        q[i] += dt / 6.0 * sq;
        v[i] += dt / 6.0 * sv;
    }
    return classify(q, v, limits);
}

const char *plant_status_name(plant_status_t status)
{
    switch (status) {
    case PLANT_OK: return "ok";
    case PLANT_NONFINITE: return "non-finite state";
    case PLANT_DEFLECTION: return "base deflection beyond the breakdown bound";
    case PLANT_RATE: return "generalised velocity beyond the breakdown bound";
    case PLANT_ERR_WORK: return "forward dynamics failed (work memory)";
    case PLANT_ERR_NULL: return "null pointer argument";
    default: return "unknown status";
    }
}
