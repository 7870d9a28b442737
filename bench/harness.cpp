// The benchmark harness of one model: the generated C (called through its header, static work
// arrays checked against <model>_work()), the Pinocchio baseline (baseline.cpp), CasADi's virtual
// machine (vm.cpp), the C runtime's RK4 plant and closed loop (libfbm_ctl.a) and MuJoCo's RK4
// step (mujoco_rk4.c), timed in one process.
//
// usage: bench_harness CONFIG OUT.json [--repeats N] [--target-ms T] [--loop-steps S] [--only G,...]
//
// Every comparison is a group of members timed in the same process. Each member is calibrated
// to batches of about T ms (a sample = the mean time per call over one batch, cycling through the
// input states), warmed up, and then sampled N times in rounds: every round samples every member
// of every group once, the members of a group in a rotated order, so that a change of the
// machine's load affects all members alike. Short batches (0.25 ms by default) against the
// scheduler's slices of a few ms make most samples clean on a loaded machine, and the median
// discards the others. Before timing, every pair is checked to compute the same numbers
// (maximum norm-wise relative difference over the states) and every member is checked not to
// allocate (malloc is counted).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "baseline.hpp"
#include "config.hpp"
#include "vm.hpp"

extern "C" {
#include "fbm_model.h"
#include "ctl.h"
#include "params.h"
#include "plant.h"
}

#ifdef BENCH_WITH_MUJOCO
#include "mujoco_rk4.h"
#endif

// ---- malloc counter: every allocation of the process goes through here -------------------
extern "C" void *__libc_malloc(size_t);
static unsigned long g_mallocs = 0;
extern "C" void *malloc(size_t n)
{
    ++g_mallocs;
    return __libc_malloc(n);
}

namespace {

constexpr int NV = FBM_NV, NB = FBM_NB, NA = FBM_NA, NM = FBM_NMOM, NG = FBM_NGAIN;
constexpr int NREF = FBM_NREF;
constexpr int NOUT = FBM_LAW_OUT_TOTAL;  // the laws' outputs, one after the other (FBM_LAW_OUT_*)
const int OUT_SIZES[FBM_LAW_N_OUT] = FBM_LAW_OUT_SIZES, OUT_OFFSETS[FBM_LAW_N_OUT] = FBM_LAW_OUT_OFFSETS;

double now_ns()
{
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return 1e9 * (double)ts.tv_sec + (double)ts.tv_nsec;
}

// ---- the generated functions ---------------------------------------------------------------
typedef int (*eval_t)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *, int);
typedef int (*work_t)(casadi_int *, casadi_int *, casadi_int *, casadi_int *);
struct Gen {
    eval_t eval;
    work_t work;
    const char *name;
};
#define GEN(term) Gen{FBM_FN(term), FBM_FN(term##_work), #term}

const casadi_real *g_arg[FBM_ATLEAST1(FBM_SZ_ARG)];
casadi_real *g_res[FBM_ATLEAST1(FBM_SZ_RES)];
casadi_int g_iw[FBM_ATLEAST1(FBM_SZ_IW)];
casadi_real g_w[FBM_ATLEAST1(FBM_SZ_W)];

void check_work(const Gen &g)
{
    casadi_int a = 0, r = 0, i = 0, w = 0;
    if (g.work(&a, &r, &i, &w) != 0 || a > FBM_ATLEAST1(FBM_SZ_ARG) || r > FBM_ATLEAST1(FBM_SZ_RES) ||
        i > FBM_ATLEAST1(FBM_SZ_IW) || w > FBM_ATLEAST1(FBM_SZ_W))
        throw std::runtime_error(std::string("work arrays too small for ") + g.name);
}

inline int gen_call(const Gen &g, std::initializer_list<const double *> in, std::initializer_list<double *> out)
{
    int k = 0;
    for (const double *p : in) g_arg[k++] = p;
    k = 0;
    for (double *p : out) g_res[k++] = p;
    return g.eval(g_arg, g_res, g_iw, g_w, 0);
}

const Gen G_MASS = GEN(mass), G_BIAS = GEN(bias), G_JE = GEN(Je), G_DETA = GEN(detA), G_FD = GEN(fd);
const Gen G_CTRL[3] = {GEN(ctrl_vs), GEN(ctrl_vs_off), GEN(ctrl_mc)};
const char *MODE_NAMES[3] = {"vs", "vs_off", "mc"};

// ---- inputs --------------------------------------------------------------------------------
struct State {
    double q[NV], v[NV], ref[NREF], mom[NM], gains[NG], vdb[NB], tau[NA];
};
std::vector<State> g_states;

void read_states(const std::string &path)
{
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open " + path);
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream s(line);
        State st;
        auto rd = [&](double *x, int n) {
            for (int i = 0; i < n; ++i)
                if (!(s >> x[i])) throw std::runtime_error("short line in " + path);
        };
        rd(st.q, NV), rd(st.v, NV), rd(st.ref, NREF), rd(st.mom, NM), rd(st.gains, NG), rd(st.vdb, NB),
            rd(st.tau, NA);
        g_states.push_back(st);
    }
    if (g_states.empty()) throw std::runtime_error("no states in " + path);
}

// ---- timing --------------------------------------------------------------------------------
typedef std::function<double(long)> Sampler;  // runs `iters` calls, returns ns per call

template <class F>
Sampler over_states(F f)
{
    return [f](long iters) mutable {
        const size_t n = g_states.size();
        size_t s = 0;
        const double t0 = now_ns();
        for (long i = 0; i < iters; ++i) {
            f(g_states[s]);
            if (++s == n) s = 0;
        }
        return (now_ns() - t0) / (double)iters;
    };
}

volatile uint64_t g_sink;

// 64 dependent register-register integer adds per iteration: one cycle each (latency 1), so
// cycles/s = 64 / (s per iteration). Register operands: recent x86 cores (Golden Cove) fold
// dependent adds of an immediate at rename, which would make such a chain look faster than 1/cycle.
Sampler clock_sampler()
{
    return [](long iters) {
        uint64_t x = 0, one = 1;
        const double t0 = now_ns();
        for (long i = 0; i < iters; ++i) asm volatile(".rept 64\n\taddq %1, %0\n\t.endr" : "+r"(x) : "r"(one));
        const double dt = now_ns() - t0;
        g_sink = x;
        return dt / (double)iters;
    };
}

struct Member {
    std::string name;
    Sampler run;
    long iters = 0;
    std::vector<double> samples;
    double allocs_per_call = 0.0;
};

struct Group {
    std::string name;
    std::vector<Member> members;
};

double median(std::vector<double> x)
{
    std::sort(x.begin(), x.end());
    const size_t n = x.size();
    return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

// Calibrate every member (batch length about target_ns), warm it up, then take the samples in
// rounds: every round samples every member of every group once, the members of a group in a
// rotated order. A change of the machine's load therefore hits all members alike.
void run_groups(std::vector<Group> &groups, int repeats, double target_ns)
{
    for (auto &g : groups)
        for (auto &m : g.members) {
            const unsigned long before = g_mallocs;
            const long probe = 16;
            m.run(probe);
            m.allocs_per_call = (double)(g_mallocs - before) / (double)probe;
            long iters = 1;
            double t = 0.0;
            while (true) {
                t = m.run(iters) * (double)iters;
                if (t >= target_ns / 4 || iters > (1L << 40)) break;
                iters *= 2;
            }
            m.iters = std::max(1L, (long)((double)iters * target_ns / std::max(t, 1.0)));
            m.run(m.iters);  // warm-up
        }
    for (int r = 0; r < repeats; ++r)
        for (auto &g : groups) {
            const size_t n = g.members.size();
            for (size_t j = 0; j < n; ++j) {
                Member &m = g.members[(j + (size_t)r) % n];
                m.samples.push_back(m.run(m.iters));
            }
        }
}

// ---- checks --------------------------------------------------------------------------------
double rel_diff(const double *a, const double *e, int n)
{
    double num = 0.0, den = 0.0;
    for (int i = 0; i < n; ++i) {
        num += (a[i] - e[i]) * (a[i] - e[i]);
        den += e[i] * e[i];
    }
    return den > 0.0 ? std::sqrt(num / den) : std::sqrt(num);
}

// the law's outputs block by block (FBM_LAW_OUT_*)
double rel_diff_outputs(const double *a, const double *e)
{
    double worst = 0.0;
    for (int b = 0; b < FBM_LAW_N_OUT; ++b)
        worst = std::max(worst, rel_diff(a + OUT_OFFSETS[b], e + OUT_OFFSETS[b], OUT_SIZES[b]));
    return worst;
}

// pointers to each output block of a contiguous output array
std::array<double *, FBM_LAW_N_OUT> out_blocks(double *out)
{
    std::array<double *, FBM_LAW_N_OUT> res;
    for (int b = 0; b < FBM_LAW_N_OUT; ++b) res[b] = out + OUT_OFFSETS[b];
    return res;
}

void gen_ctrl(int mode, const State &s, double *out)
{
    const auto res = out_blocks(out);
    const double *in[FBM_LAW_N_IN] = {s.q, s.v, s.ref, s.mom, s.gains, s.vdb};
    for (int i = 0; i < FBM_LAW_N_IN; ++i) g_arg[i] = in[i];
    for (int i = 0; i < FBM_LAW_N_OUT; ++i) g_res[i] = res[i];
    const int rc = G_CTRL[mode].eval(g_arg, g_res, g_iw, g_w, 0);
    if (rc != 0) throw std::runtime_error("generated ctrl failed");
}

bench::vm::Handle *g_vm[3] = {nullptr, nullptr, nullptr};

void vm_ctrl(int mode, const State &s, double *out)
{
    const double *in[FBM_LAW_N_IN] = {s.q, s.v, s.ref, s.mom, s.gains, s.vdb};
    auto res = out_blocks(out);
    if (bench::vm::call(g_vm[mode], in, res.data()) != 0) throw std::runtime_error("VM call failed");
}

// ---- JSON ----------------------------------------------------------------------------------
std::string num(double x)
{
    if (!std::isfinite(x)) return "null";
    char buf[64];
    snprintf(buf, sizeof buf, "%.17g", x);
    return buf;
}
std::string quote(const std::string &s)
{
    std::string o = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') o += '\\';
        o += c;
    }
    return o + "\"";
}
std::string list(const std::vector<double> &x)
{
    std::string o = "[";
    for (size_t i = 0; i < x.size(); ++i) o += (i ? ", " : "") + num(x[i]);
    return o + "]";
}

plant_limits_t g_no_limits = {1e300, 1e300};

} // namespace

int main(int argc, char **argv)
{
    if (argc < 3) {
        std::cerr << "usage: bench_harness CONFIG OUT.json [--repeats N] [--target-ms T] [--loop-steps S] "
                     "[--only G,...]\n";
        return 2;
    }
    int repeats = 51;
    double target_ms = 0.25;
    long loop_steps = -1;
    std::string only;  // comma-separated group names to time (e.g. for a profile); all if empty
    for (int i = 3; i + 1 < argc; i += 2) {
        const std::string a = argv[i];
        if (a == "--repeats") repeats = std::atoi(argv[i + 1]);
        else if (a == "--target-ms") target_ms = std::atof(argv[i + 1]);
        else if (a == "--loop-steps") loop_steps = std::atol(argv[i + 1]);
        else if (a == "--only") only = argv[i + 1];
        else {
            std::cerr << "unknown option " << a << "\n";
            return 2;
        }
    }
    try {
        const bench::Config cfg = bench::Config::read(argv[1]);
        read_states(cfg.str("states"));
        const size_t ns = g_states.size();
        for (const Gen *g : {&G_MASS, &G_BIAS, &G_JE, &G_DETA, &G_FD, &G_CTRL[0], &G_CTRL[1], &G_CTRL[2]})
            check_work(*g);
        bench::pin_baseline::init(cfg);
        for (int m = 0; m < 3; ++m) g_vm[m] = bench::vm::load(cfg.str(std::string("vm_ctrl_") + MODE_NAMES[m]));
        if (plant_init() != PLANT_OK) throw std::runtime_error("plant_init failed");
        const double dt = cfg.num("dt");

        std::map<std::string, double> checks;
        std::vector<std::vector<double>> ctrl_outputs[3];
        // ---- correctness: the same numbers -------------------------------------------------
        {
            double worst[16] = {0};
            double M1[NV * NV], M2[NV * NV], b1[NV], b2[NV], J1[FBM_NT * NA], J2[FBM_NT * NA];
            double o1[NOUT], o2[NOUT], o3[NOUT];
            for (const State &s : g_states) {
                gen_call(G_MASS, {s.q}, {M1});
                bench::pin_baseline::mass(s.q, M2);
                worst[0] = std::max(worst[0], rel_diff(M1, M2, NV * NV));
                gen_call(G_BIAS, {s.q, s.v}, {b1});
                bench::pin_baseline::bias(s.q, s.v, b2);
                worst[1] = std::max(worst[1], rel_diff(b1, b2, NV));
                gen_call(G_JE, {s.q}, {J1});
                bench::pin_baseline::je(s.q, J2);
                worst[2] = std::max(worst[2], rel_diff(J1, J2, FBM_NT * NA));
                double d1 = 0.0;
                gen_call(G_DETA, {s.q}, {&d1});
                const double d2 = bench::pin_baseline::det_a(s.q);
                worst[3] = std::max(worst[3], rel_diff(&d1, &d2, 1));
                gen_call(G_FD, {s.q, s.v, s.tau}, {b1});
                bench::pin_baseline::fd(s.q, s.v, s.tau, b2);
                worst[4] = std::max(worst[4], rel_diff(b1, b2, NV));
                double q1[NV], v1[NV], q2[NV], v2[NV], x1[2 * NV], x2[2 * NV];
                std::memcpy(q1, s.q, sizeof q1), std::memcpy(v1, s.v, sizeof v1);
                std::memcpy(q2, s.q, sizeof q2), std::memcpy(v2, s.v, sizeof v2);
                plant_rk4(q1, v1, s.tau, dt, &g_no_limits, nullptr);
                bench::pin_baseline::rk4(q2, v2, s.tau, dt);
                // compare the change of the state over the step (the state itself hides it)
                for (int i = 0; i < NV; ++i) {
                    x1[i] = q1[i] - s.q[i], x1[NV + i] = v1[i] - s.v[i];
                    x2[i] = q2[i] - s.q[i], x2[NV + i] = v2[i] - s.v[i];
                }
                worst[5] = std::max(worst[5], rel_diff(x1, x2, 2 * NV));
                for (int m = 0; m < 3; ++m) {
                    gen_ctrl(m, s, o1);
                    bench::pin_baseline::ctrl(m, s.q, s.v, s.ref, s.mom, s.gains, s.vdb, o2);
                    vm_ctrl(m, s, o3);
                    worst[6 + m] = std::max(worst[6 + m], rel_diff_outputs(o1, o2));
                    worst[9 + m] = std::max(worst[9 + m], rel_diff_outputs(o1, o3));
                    ctrl_outputs[m].emplace_back(o1, o1 + NOUT);
                }
            }
            checks["mass_generated_vs_pinocchio"] = worst[0];
            checks["bias_generated_vs_pinocchio"] = worst[1];
            checks["Je_generated_vs_pinocchio"] = worst[2];
            checks["detA_generated_vs_pinocchio"] = worst[3];
            checks["fd_generated_vs_pinocchio"] = worst[4];
            checks["rk4_step_generated_vs_pinocchio"] = worst[5];
            for (int m = 0; m < 3; ++m) {
                checks[std::string("ctrl_") + MODE_NAMES[m] + "_generated_vs_pinocchio"] = worst[6 + m];
                checks[std::string("ctrl_") + MODE_NAMES[m] + "_generated_vs_casadi_vm"] = worst[9 + m];
            }
        }

        // ---- MuJoCo --------------------------------------------------------------------------
        std::string mujoco_status = "not built with MuJoCo";
        std::string mujoco_version;
        bool have_mujoco = false;
        std::vector<double> tau_all_store(ns * NV, 0.0);
#ifdef BENCH_WITH_MUJOCO
        {
            const auto names = cfg.list("joint_names");
            std::vector<const char *> cnames;
            for (const auto &n : names) cnames.push_back(n.c_str());
            const auto kb = cfg.nums("base_stiffness"), db = cfg.nums("base_damping"),
                       dm = cfg.nums("arm_damping"), qr = cfg.nums("q_rest"), g = cfg.nums("gravity");
            std::vector<double> stiff(NV, 0.0), damp(NV, 0.0);
            for (int i = 0; i < NB; ++i) stiff[i] = kb[i], damp[i] = db[i];
            for (int i = 0; i < NA; ++i) damp[NB + i] = dm[i];
            char err[1200];
            if ((int)cnames.size() != NV) {
                mujoco_status = "joint_names has the wrong length";
            } else if (mjb_init(cfg.str("urdf").c_str(), NV, cnames.data(), stiff.data(), qr.data(), damp.data(),
                                g.data(), dt, err, (int)sizeof err) != 0) {
                mujoco_status = err;
            } else {
                have_mujoco = true;
                mujoco_status = "ok";
                mujoco_version = mjb_version();
                double worst_m = 0.0, worst_s = 0.0, M1[NV * NV], M2[NV * NV];
                for (size_t k = 0; k < ns; ++k) {
                    const State &s = g_states[k];
                    double *ta = &tau_all_store[k * NV];
                    for (int i = 0; i < NA; ++i) ta[NB + i] = s.tau[i];
                    mjb_mass(s.q, M1);
                    gen_call(G_MASS, {s.q}, {M2});
                    worst_m = std::max(worst_m, rel_diff(M1, M2, NV * NV));
                    double q1[NV], v1[NV], q2[NV], v2[NV], x1[2 * NV], x2[2 * NV];
                    std::memcpy(q1, s.q, sizeof q1), std::memcpy(v1, s.v, sizeof v1);
                    plant_rk4(q1, v1, s.tau, dt, &g_no_limits, nullptr);
                    mjb_step(s.q, s.v, ta, q2, v2);
                    for (int i = 0; i < NV; ++i) {
                        x1[i] = q1[i] - s.q[i], x1[NV + i] = v1[i] - s.v[i];
                        x2[i] = q2[i] - s.q[i], x2[NV + i] = v2[i] - s.v[i];
                    }
                    worst_s = std::max(worst_s, rel_diff(x2, x1, 2 * NV));
                }
                checks["mass_mujoco_vs_generated"] = worst_m;
                checks["rk4_step_mujoco_vs_generated"] = worst_s;
            }
        }
#endif

        // ---- timing ------------------------------------------------------------------------
        const double target_ns = target_ms * 1e6;
        std::vector<Group> groups;
        auto add = [&](const std::string &name, std::vector<Member> members) {
            groups.push_back(Group{name, std::move(members)});
        };
        static double M[NV * NV], b[NV], J[FBM_NT * NA], d, out[NOUT];
        add("clock", {{"dependent_add_x64", clock_sampler()}});
        add("mass", {{"generated", over_states([](const State &s) { gen_call(G_MASS, {s.q}, {M}); })},
                     {"pinocchio", over_states([](const State &s) { bench::pin_baseline::mass(s.q, M); })}});
        add("bias", {{"generated", over_states([](const State &s) { gen_call(G_BIAS, {s.q, s.v}, {b}); })},
                     {"pinocchio", over_states([](const State &s) { bench::pin_baseline::bias(s.q, s.v, b); })}});
        add("Je", {{"generated", over_states([](const State &s) { gen_call(G_JE, {s.q}, {J}); })},
                   {"pinocchio", over_states([](const State &s) { bench::pin_baseline::je(s.q, J); })}});
        add("detA", {{"generated", over_states([](const State &s) { gen_call(G_DETA, {s.q}, {&d}); })},
                     {"pinocchio", over_states([](const State &s) { d = bench::pin_baseline::det_a(s.q); })}});
        add("fd", {{"generated", over_states([](const State &s) { gen_call(G_FD, {s.q, s.v, s.tau}, {b}); })},
                   {"pinocchio",
                    over_states([](const State &s) { bench::pin_baseline::fd(s.q, s.v, s.tau, b); })}});
        for (int m = 0; m < 3; ++m) {
            add(std::string("ctrl_") + MODE_NAMES[m],
                {{"generated", over_states([m](const State &s) { gen_ctrl(m, s, out); })},
                 {"pinocchio", over_states([m](const State &s) {
                      bench::pin_baseline::ctrl(m, s.q, s.v, s.ref, s.mom, s.gains, s.vdb, out);
                  })},
                 {"casadi_vm", over_states([m](const State &s) { vm_ctrl(m, s, out); })},
                 {"clock", clock_sampler()}});
        }
        {
            std::vector<Member> rk4 = {
                {"generated", over_states([dt](const State &s) {
                     double q[NV], v[NV];
                     std::memcpy(q, s.q, sizeof q), std::memcpy(v, s.v, sizeof v);
                     plant_rk4(q, v, s.tau, dt, &g_no_limits, nullptr);
                     b[0] = q[0];
                 })},
                {"pinocchio", over_states([dt](const State &s) {
                     double q[NV], v[NV];
                     std::memcpy(q, s.q, sizeof q), std::memcpy(v, s.v, sizeof v);
                     bench::pin_baseline::rk4(q, v, s.tau, dt);
                     b[0] = q[0];
                 })}};
#ifdef BENCH_WITH_MUJOCO
            if (have_mujoco) {
                const double *ta = tau_all_store.data();
                rk4.push_back({"mujoco", over_states([ta](const State &s) {
                                   const size_t k = (size_t)(&s - g_states.data());
                                   double q[NV], v[NV];
                                   mjb_step(s.q, s.v, ta + k * NV, q, v);
                                   b[0] = q[0];
                               })});
            }
#endif
            add("rk4", rk4);
        }
        // closed loop: ctl_step + plant_rk4 of the scenario, one call = one 1 ms step. The run
        // goes on from sample to sample (restarted from the scenario's initial state after
        // loop_steps steps), so the samples cover the first loop_steps steps of the scenario.
        static sil_params_t sil;
        char err[512];
        if (sil_params_read(cfg.str("sil_params").c_str(), &sil, err, sizeof err) != 0)
            throw std::runtime_error(std::string("sil params: ") + err);
        const long scenario_steps = (long)std::floor((sil.ctl.duration + sil.rest) / sil.ctl.dt + 0.5);
        if (loop_steps <= 0 || loop_steps > scenario_steps) loop_steps = std::min(scenario_steps, 2000L);
        static long loop_faults = 0, loop_k = -1, loop_limit = 0, loop_steps_run = 0;
        loop_limit = loop_steps;
        {
            static const double q_rest[NV] = FBM_Q_REST;
            static double q[NV], v[NV], vdot[NV], tau[NA];
            Member loop{"closed_loop", [](long steps) {
                            double el = 0.0;
                            long done = 0;
                            while (done < steps) {
                                if (loop_k < 0 || loop_k >= loop_limit) {
                                    if (loop_k >= 0) ctl_terminate();
                                    for (int i = 0; i < NV; ++i) {
                                        q[i] = q_rest[i] + (i < NB ? sil.initial_deflection[i] : 0.0);
                                        v[i] = vdot[i] = 0.0;
                                    }
                                    if (ctl_init(&sil.ctl, q) != CTL_OK) throw std::runtime_error("ctl_init failed");
                                    loop_k = 0;
                                }
                                const long chunk = std::min(steps - done, loop_limit - loop_k);
                                const double t0 = now_ns();
                                for (long k = 0; k < chunk; ++k, ++loop_k) {
                                    const double t = (double)loop_k * sil.ctl.dt;
                                    if (ctl_step(t, q, v, vdot, tau, nullptr) >= CTL_ERR_FIRST) ++loop_faults;
                                    if (plant_rk4(q, v, tau, sil.ctl.dt, &sil.plant, vdot) != PLANT_OK) ++loop_faults;
                                }
                                el += now_ns() - t0;
                                done += chunk;
                            }
                            loop_steps_run += steps;
                            return el / (double)steps;
                        }};
            add("closed_loop", {loop});
        }

        if (!only.empty()) {
            std::vector<Group> kept;
            const std::string list = "," + only + ",";
            for (auto &g : groups)
                if (list.find("," + g.name + ",") != std::string::npos) kept.push_back(std::move(g));
            groups = std::move(kept);
        }
        run_groups(groups, repeats, target_ns);

        // ---- report ------------------------------------------------------------------------
        std::ostringstream o;
        o << "{\n  \"model\": " << quote(FBM_MODEL_NAME) << ",\n";
        o << "  \"repeats\": " << repeats << ",\n  \"target_ms\": " << num(target_ms) << ",\n";
        o << "  \"states\": " << ns << ",\n  \"dt\": " << num(dt) << ",\n";
        o << "  \"pinocchio_baseline\": " << quote(bench::pin_baseline::describe()) << ",\n";
        o << "  \"casadi_version\": " << quote(bench::vm::version()) << ",\n";
        o << "  \"vm_n_instructions\": {";
        for (int m = 0; m < 3; ++m)
            o << (m ? ", " : "") << quote(std::string("ctrl_") + MODE_NAMES[m]) << ": "
              << bench::vm::n_instructions(g_vm[m]);
        o << "},\n";
        o << "  \"mujoco\": {\"status\": " << quote(mujoco_status) << ", \"version\": "
          << (mujoco_version.empty() ? "null" : quote(mujoco_version)) << "},\n";
        o << "  \"closed_loop\": {\"steps\": " << loop_steps << ", \"scenario_steps\": " << scenario_steps
          << ", \"steps_run\": " << loop_steps_run << ", \"faults\": " << loop_faults << "},\n";
        o << "  \"checks\": {";
        bool first = true;
        for (const auto &kv : checks) {
            o << (first ? "\n    " : ",\n    ") << quote(kv.first) << ": " << num(kv.second);
            first = false;
        }
        o << "\n  },\n  \"groups\": {";
        for (size_t gi = 0; gi < groups.size(); ++gi) {
            const Group &g = groups[gi];
            o << (gi ? ",\n    " : "\n    ") << quote(g.name) << ": {";
            for (size_t mi = 0; mi < g.members.size(); ++mi) {
                const Member &m = g.members[mi];
                o << (mi ? ",\n      " : "\n      ") << quote(m.name) << ": {\"median_ns\": " << num(median(m.samples))
                  << ", \"min_ns\": " << num(*std::min_element(m.samples.begin(), m.samples.end()))
                  << ", \"max_ns\": " << num(*std::max_element(m.samples.begin(), m.samples.end()))
                  << ", \"iters\": " << m.iters << ", \"allocs_per_call\": " << num(m.allocs_per_call)
                  << ", \"samples_ns\": " << list(m.samples) << "}";
            }
            o << "}";
        }
        o << "\n  },\n  \"ctrl_outputs\": {";
        for (int m = 0; m < 3; ++m) {
            o << (m ? ",\n    " : "\n    ") << quote(std::string("ctrl_") + MODE_NAMES[m]) << ": [";
            for (size_t k = 0; k < ctrl_outputs[m].size(); ++k) o << (k ? ", " : "") << list(ctrl_outputs[m][k]);
            o << "]";
        }
        o << "\n  }\n}\n";
        std::ofstream f(argv[2]);
        f << o.str();
        if (!f) throw std::runtime_error(std::string("cannot write ") + argv[2]);
#ifdef BENCH_WITH_MUJOCO
        mjb_free();
#endif
    } catch (const std::exception &e) {
        std::cerr << "bench_harness: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
