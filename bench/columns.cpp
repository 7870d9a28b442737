// See columns.hpp. Compiled per model and build, with the build's flags; the plain C's header
// is BENCH_PLAIN_HEADER (<model>_plain.h), its functions <model>_plain_<term>.
#include "columns.hpp"

#include <stdexcept>
#include <string>

#include "expert.hpp"
#include "rk4.hpp"

extern "C" {
#include "fbm_model.h"
#include BENCH_PLAIN_HEADER
}

namespace bench {
namespace {

typedef int (*eval_t)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *, int);
typedef int (*work_t)(casadi_int *, casadi_int *, casadi_int *, casadi_int *);

struct Fn {
    eval_t eval;
    work_t work;
    const char *name;
};
#define FN(term) Fn{FBM_FN(term), FBM_FN(term##_work), #term}

// Work arrays large enough for both codes (check_work).
constexpr int ARG = 16, RES = 16, IW = 64, W = 4096;
const casadi_real *g_arg[ARG];
casadi_real *g_res[RES];
casadi_int g_iw[IW];
casadi_real g_w[W];

const Fn GEN_FD = FN(fd), PLAIN_FD = FN(plain_fd);
// the law of every mode of the generated header, in mode order (FBM_MODES: codegen/contract.py)
#define GEN_LAW(mode, term, name) FN(term),
#define PLAIN_LAW(mode, term, name) FN(plain_##term),
const Fn GEN_CTRL[FBM_N_MODES] = {FBM_MODES(GEN_LAW)};
const Fn PLAIN_CTRL[FBM_N_MODES] = {FBM_MODES(PLAIN_LAW)};
#undef GEN_LAW
#undef PLAIN_LAW

void call(const Fn &f)
{
    if (f.eval(g_arg, g_res, g_iw, g_w, 0) != 0) throw std::runtime_error(std::string(f.name) + " failed");
}

void fd_of(const Fn &f, const double *q, const double *v, const double *tau, double *vdot)
{
    g_arg[0] = q, g_arg[1] = v, g_arg[2] = tau;
    g_res[0] = vdot;
    call(f);
}

void ctrl_of(const Fn &f, const LawInputs &in, double *out)
{
    static const int offsets[FBM_LAW_N_OUT] = FBM_LAW_OUT_OFFSETS;
    const double *args[FBM_LAW_N_IN] = {in.q, in.v, in.ref, in.mom_hold, in.gains, in.vdot_b_meas};
    for (int i = 0; i < FBM_LAW_N_IN; ++i) g_arg[i] = args[i];
    for (int i = 0; i < FBM_LAW_N_OUT; ++i) g_res[i] = out + offsets[i];
    call(f);
}

void generated_fd(const double *q, const double *v, const double *tau, double *vdot)
{
    fd_of(GEN_FD, q, v, tau, vdot);
}

void plain_fd(const double *q, const double *v, const double *tau, double *vdot)
{
    fd_of(PLAIN_FD, q, v, tau, vdot);
}

void generated_rk4(double *q, double *v, const double *tau, double dt)
{
    rk4_step<FBM_NV>(generated_fd, q, v, tau, dt);
}

void plain_rk4(double *q, double *v, const double *tau, double dt)
{
    rk4_step<FBM_NV>(plain_fd, q, v, tau, dt);
}

void generated_ctrl(int mode, const LawInputs &in, double *out)
{
    ctrl_of(GEN_CTRL[mode], in, out);
}

void plain_ctrl(int mode, const LawInputs &in, double *out)
{
    ctrl_of(PLAIN_CTRL[mode], in, out);
}

void expert_ctrl(int mode, const LawInputs &in, double *out)
{
    expert::ctrl(mode, in.q, in.v, in.ref, in.mom_hold, in.gains, in.vdot_b_meas, out);
}

void check(const Fn &f)
{
    casadi_int a = 0, r = 0, i = 0, w = 0;
    if (f.work(&a, &r, &i, &w) != 0 || a > ARG || r > RES || i > IW || w > W)
        throw std::runtime_error(std::string("work arrays too small for ") + f.name);
}

} // namespace

void check_work()
{
    check(GEN_FD);
    check(PLAIN_FD);
    for (int m = 0; m < FBM_N_MODES; ++m) check(GEN_CTRL[m]), check(PLAIN_CTRL[m]);
}

const Column GENERATED = {"generated", generated_fd, generated_rk4, generated_ctrl};
const Column PLAIN = {"plain", plain_fd, plain_rk4, plain_ctrl};
const Column EXPERT = {"expert", expert::fd, expert::rk4, expert_ctrl};

} // namespace bench
