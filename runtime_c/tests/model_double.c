/* A test double of a model's generated functions: see model_double.h. */
#include <stddef.h>

#include "model_double.h"

double_law_out_t g_double_out;
double_law_in_t g_double_in = {-1, 0L, {0.0}, 0.0};
double g_double_w2[FBM_NV];
double g_double_c[FBM_NV];

static const double Q_REST[FBM_NV] = FBM_Q_REST;
static const int LAW_IN[FBM_LAW_N_IN] = FBM_LAW_IN_SIZES;
static const int LAW_OUT[FBM_LAW_N_OUT] = FBM_LAW_OUT_SIZES;
static const int TIP_IN[1] = {FBM_NV};
static const int TIP_OUT[2] = {3, 9};
static const int FD_IN[3] = {FBM_NV, FBM_NV, FBM_NA};
static const int FD_OUT[1] = {FBM_NV};
static const int FD_PARAM_IN[4] = {FBM_NV, FBM_NV, FBM_NA, FBM_NPLANT};

/* CasADi's pattern of a dense column of sizes[i] entries: nrow, ncol, 1 (dense). */
static const casadi_int *dense(casadi_int store[][3], const int *sizes, int n, casadi_int i)
{
    if (i < 0 || i >= (casadi_int)n) {
        return NULL;
    }
    store[i][0] = (casadi_int)sizes[i];
    store[i][1] = 1;
    store[i][2] = 1;
    return store[i];
}

static int no_work(int n_in, int n_out, casadi_int *sz_arg, casadi_int *sz_res, casadi_int *sz_iw,
                   casadi_int *sz_w)
{
    if (sz_arg != NULL) *sz_arg = (casadi_int)n_in;
    if (sz_res != NULL) *sz_res = (casadi_int)n_out;
    if (sz_iw != NULL) *sz_iw = 0;
    if (sz_w != NULL) *sz_w = 0;
    return 0;
}

static void put(casadi_real *res, const double *x, int n)
{
    int i;
    if (res == NULL) {
        return;
    }
    for (i = 0; i < n; ++i) {
        res[i] = x == NULL ? 0.0 : x[i];
    }
}

static int law(int mode, const casadi_real **arg, casadi_real **res)
{
    int i;
    g_double_in.mode = mode;
    g_double_in.calls++;
    for (i = 0; i < FBM_NMOM; ++i) {
        g_double_in.mom_hold[i] = arg[FBM_LAW_IN_MOM_HOLD][i];
    }
    g_double_in.kl = arg[FBM_LAW_IN_GAINS][FBM_GAIN_KL];
    put(res[FBM_LAW_OUT_TAU], g_double_out.tau, FBM_NA);
    put(res[FBM_LAW_OUT_QDDOT_R], NULL, FBM_NA);
    put(res[FBM_LAW_OUT_VDOT_B], g_double_out.vdot_b, FBM_NB);
    put(res[FBM_LAW_OUT_DETA], &g_double_out.det_a, 1);
    put(res[FBM_LAW_OUT_MARGIN], &g_double_out.margin, 1);
    put(res[FBM_LAW_OUT_MOMENTUM], g_double_out.momentum, FBM_NMOM);
    return 0;
}

static int tip(const casadi_real **arg, casadi_real **res)
{
    static const double ORIGIN[3] = {0.0, 0.0, 0.0};
    static const double IDENTITY[9] = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
    (void)arg;
    put(res[0], ORIGIN, 3);
    put(res[1], IDENTITY, 9);
    return 0;
}

static int fd(const casadi_real **arg, casadi_real **res)
{
    const casadi_real *q = arg[0], *v = arg[1], *tau = arg[2];
    int i;
    for (i = 0; i < FBM_NV; ++i) {
        res[0][i] = -g_double_w2[i] * (q[i] - Q_REST[i]) - g_double_c[i] * v[i] +
                    (i >= FBM_NB ? tau[i - FBM_NB] : 0.0);
    }
    return 0;
}

/* Every entry point of one generated function: FBM_FN(term) and its _work, _sparsity_in,
 * _sparsity_out, _n_in, _n_out (the ones the runtime's GENFN descriptors name). */
#define DOUBLE_FUNCTION(term, eval, n_in, in_sizes, n_out, out_sizes)                             \
    int FBM_FN(term)(const casadi_real **arg, casadi_real **res, casadi_int *iw, casadi_real *w,  \
                     int mem)                                                                    \
    {                                                                                            \
        (void)iw;                                                                                \
        (void)w;                                                                                 \
        (void)mem;                                                                               \
        return eval;                                                                             \
    }                                                                                            \
    int FBM_FN(term##_work)(casadi_int *sz_arg, casadi_int *sz_res, casadi_int *sz_iw,           \
                            casadi_int *sz_w)                                                    \
    {                                                                                            \
        return no_work(n_in, n_out, sz_arg, sz_res, sz_iw, sz_w);                                \
    }                                                                                            \
    const casadi_int *FBM_FN(term##_sparsity_in)(casadi_int i)                                   \
    {                                                                                            \
        static casadi_int store[n_in][3];                                                        \
        return dense(store, in_sizes, n_in, i);                                                  \
    }                                                                                            \
    const casadi_int *FBM_FN(term##_sparsity_out)(casadi_int i)                                  \
    {                                                                                            \
        static casadi_int store[n_out][3];                                                       \
        return dense(store, out_sizes, n_out, i);                                                \
    }                                                                                            \
    casadi_int FBM_FN(term##_n_in)(void) { return n_in; }                                        \
    casadi_int FBM_FN(term##_n_out)(void) { return n_out; }

#define DOUBLE_LAW(mode, term, name) \
    DOUBLE_FUNCTION(term, law(FBM_MODE_##mode, arg, res), FBM_LAW_N_IN, LAW_IN, FBM_LAW_N_OUT, LAW_OUT)
FBM_MODES(DOUBLE_LAW)
DOUBLE_FUNCTION(tip, tip(arg, res), 1, TIP_IN, 2, TIP_OUT)
DOUBLE_FUNCTION(fd, fd(arg, res), 3, FD_IN, 1, FD_OUT)
DOUBLE_FUNCTION(fd_param, fd(arg, res), 4, FD_PARAM_IN, 1, FD_OUT)
