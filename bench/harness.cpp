// The benchmark harness of one model and one build (generic or tuned): the generated C, the
// plain code generation and the expert Pinocchio baseline, all compiled with the build's flags
// (bench/columns.hpp), CasADi's virtual machine (vm.cpp), MuJoCo's RK4 step (mujoco_rk4.c) and
// the C runtime's closed loop (libfbm_ctl.a), timed in one process.
//
// usage: bench_harness CONFIG OUT.json [--rounds N] [--target-ms T] [--cold-ticks C]
//                      [--loop-steps S] [--cpu K] [--only G,...]
//
// Every call is timed on its own (timing.hpp). Hot: the members of a group (the same function
// in each implementation) are calibrated to batches of about T ms of consecutive calls
// (cycling through the input states), warmed up, then timed in N rounds, each round one batch
// of every member of every group, the members of a group in a rotated order, so that a change
// of the machine's load affects all alike. Cold: C simulated ticks, each one call of every
// member (rotated) after evicting the caches. Before timing, every pair is checked to compute
// the same numbers (maximum norm-wise relative difference over the states) and every member
// is checked not to allocate (malloc is counted).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "columns.hpp"
#include "config.hpp"
#include "expert.hpp"
#include "timing.hpp"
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

using bench::Column;
using bench::LawInputs;
namespace timing = bench::timing;

constexpr int NV = FBM_NV, NB = FBM_NB, NA = FBM_NA, NM = FBM_NMOM, NG = FBM_NGAIN;
constexpr int NREF = FBM_NREF;
constexpr int NOUT = FBM_LAW_OUT_TOTAL;
const int OUT_SIZES[FBM_LAW_N_OUT] = FBM_LAW_OUT_SIZES, OUT_OFFSETS[FBM_LAW_N_OUT] = FBM_LAW_OUT_OFFSETS;
// the modes of the generated header, in mode order (FBM_MODES: codegen/contract.py)
#define BENCH_MODE_NAME(mode, term, name) name,
const char *MODE_NAMES[FBM_N_MODES] = {FBM_MODES(BENCH_MODE_NAME)};
#undef BENCH_MODE_NAME
const Column *COLUMNS[3] = {&bench::GENERATED, &bench::PLAIN, &bench::EXPERT};

struct Options {
    int rounds = 51, cold_ticks = 21, cpu = -1;
    double target_ms = 0.25;
    long loop_steps = -1;
    std::string only;  // comma-separated group names to time; all if empty
};

// ---- inputs --------------------------------------------------------------------------------
struct State {
    double q[NV], v[NV], ref[NREF], mom[NM], gains[NG], vdb[NB], tau[NA];
    LawInputs law() const { return {q, v, ref, mom, gains, vdb}; }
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

// ---- the same numbers ------------------------------------------------------------------------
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

// the change of the state over one step (the state itself hides it)
typedef std::function<void(double *q, double *v, const State &s)> Stepper;
std::array<double, 2 * NV> step_change(const Stepper &step, const State &s)
{
    double q[NV], v[NV];
    std::memcpy(q, s.q, sizeof q), std::memcpy(v, s.v, sizeof v);
    step(q, v, s);
    std::array<double, 2 * NV> x;
    for (int i = 0; i < NV; ++i) x[i] = q[i] - s.q[i], x[NV + i] = v[i] - s.v[i];
    return x;
}

plant_limits_t g_no_limits = {1e300, 1e300};
double g_dt = 0.0;
bench::vm::Handle *g_vm[FBM_N_MODES] = {};

Stepper rk4_of(const Column &c)
{
    return [&c](double *q, double *v, const State &s) { c.rk4(q, v, s.tau, g_dt); };
}

void vm_ctrl(int mode, const State &s, double *out)
{
    const double *in[FBM_LAW_N_IN] = {s.q, s.v, s.ref, s.mom, s.gains, s.vdb};
    double *res[FBM_LAW_N_OUT];
    for (int b = 0; b < FBM_LAW_N_OUT; ++b) res[b] = out + OUT_OFFSETS[b];
    if (bench::vm::call(g_vm[mode], in, res) != 0) throw std::runtime_error("VM call failed");
}

// "<what>_generated_vs_<other>": the worst over the states; the generated C is the reference
// of every comparison.
std::map<std::string, double> same_numbers(std::vector<std::vector<double>> ctrl_outputs[FBM_N_MODES])
{
    std::map<std::string, double> worst;
    auto keep = [&](const std::string &key, double d) { worst[key] = std::max(worst[key], d); };
    const Stepper runtime = [](double *q, double *v, const State &s) {
        if (plant_rk4(q, v, s.tau, g_dt, &g_no_limits, nullptr) != PLANT_OK) throw std::runtime_error("plant_rk4");
    };
    for (const State &s : g_states) {
        double gen[NOUT], other[NOUT], vd1[NV], vd2[NV];
        bench::GENERATED.fd(s.q, s.v, s.tau, vd1);
        const auto gen_step = step_change(rk4_of(bench::GENERATED), s);
        keep("rk4_step_generated_vs_runtime", rel_diff(gen_step.data(), step_change(runtime, s).data(), 2 * NV));
        for (const Column *c : {&bench::PLAIN, &bench::EXPERT}) {
            c->fd(s.q, s.v, s.tau, vd2);
            keep(std::string("fd_generated_vs_") + c->name, rel_diff(vd1, vd2, NV));
            keep(std::string("rk4_step_generated_vs_") + c->name,
                 rel_diff(gen_step.data(), step_change(rk4_of(*c), s).data(), 2 * NV));
        }
        for (int m = 0; m < FBM_N_MODES; ++m) {
            const std::string law = std::string("ctrl_") + MODE_NAMES[m];
            bench::GENERATED.ctrl(m, s.law(), gen);
            ctrl_outputs[m].emplace_back(gen, gen + NOUT);
            for (const Column *c : {&bench::PLAIN, &bench::EXPERT}) {
                c->ctrl(m, s.law(), other);
                keep(law + "_generated_vs_" + c->name, rel_diff_outputs(gen, other));
            }
            vm_ctrl(m, s, other);
            keep(law + "_generated_vs_casadi_vm", rel_diff_outputs(gen, other));
        }
    }
    return worst;
}

// ---- timing --------------------------------------------------------------------------------
typedef std::function<void(size_t state)> Call;

struct Member {
    std::string name;
    Call call;
    long batch = 0;
    std::vector<float> ns;
    double allocs_per_call = 0.0;
};

struct Group {
    std::string name;
    std::vector<Member> members;
};

double g_ticks_per_ns = 1.0;

float timed(const Call &call, size_t state)
{
    const uint64_t t0 = timing::ticks();
    call(state);
    const uint64_t t1 = timing::ticks();
    return (float)((double)(t1 - t0) / g_ticks_per_ns);
}

void calibrate(Member &m, double target_ns, size_t &cursor)
{
    const size_t n = g_states.size();
    const unsigned long before = g_mallocs;
    const int probe = 16;
    double spent = 0.0;
    for (int i = 0; i < probe; ++i) spent += timed(m.call, cursor++ % n);
    m.allocs_per_call = (double)(g_mallocs - before) / probe;
    m.batch = std::max(4L, (long)(target_ns / std::max(spent / probe, 1.0)));
    for (long i = 0; i < m.batch; ++i) m.call(cursor++ % n);  // warm-up
}

// Hot: batches of consecutive calls, the members of a group in a rotated order each round.
void run_hot(std::vector<Group> &groups, int rounds, double target_ns)
{
    const size_t n = g_states.size();
    size_t cursor = 0;
    for (auto &g : groups)
        for (auto &m : g.members) calibrate(m, target_ns, cursor);
    for (int r = 0; r < rounds; ++r)
        for (auto &g : groups) {
            const size_t k = g.members.size();
            for (size_t j = 0; j < k; ++j) {
                Member &m = g.members[(j + (size_t)r) % k];
                for (long i = 0; i < m.batch; ++i) m.ns.push_back(timed(m.call, cursor++ % n));
            }
        }
}

// Cold: one call per simulated tick and member, after evicting the caches.
void run_cold(std::vector<Group> &groups, int ticks, timing::Evictor &evictor)
{
    for (int t = 0; t < ticks; ++t)
        for (auto &g : groups) {
            const size_t k = g.members.size();
            for (size_t j = 0; j < k; ++j) {
                Member &m = g.members[(j + (size_t)t) % k];
                evictor.evict();
                m.ns.push_back(timed(m.call, (size_t)t % g_states.size()));
            }
        }
}

// 64 dependent register-register integer adds, 64 times: 4096 cycles at one add per cycle
// (register operands: recent x86 cores fold dependent adds of an immediate at rename).
constexpr double CLOCK_CYCLES = 4096.0;
volatile uint64_t g_sink;
void dependent_adds(size_t)
{
    uint64_t x = 0, one = 1;
    for (int i = 0; i < 64; ++i) asm volatile(".rept 64\n\taddq %1, %0\n\t.endr" : "+r"(x) : "r"(one));
    g_sink = x;
}

// The members of the fd, RK4 and control groups: the three columns (and CasADi's VM and MuJoCo
// where given: the hot groups).
std::vector<Group> function_groups(bool with_others)
{
    static double vdot[NV], out[NOUT], q[NV], v[NV];
    std::vector<Group> groups;
    Group fd{"fd", {}}, rk4{"rk4", {}};
    for (const Column *c : COLUMNS) {
        fd.members.push_back({c->name, [c](size_t k) {
                                  const State &s = g_states[k];
                                  c->fd(s.q, s.v, s.tau, vdot);
                              }});
        rk4.members.push_back({c->name, [c](size_t k) {
                                   const State &s = g_states[k];
                                   std::memcpy(q, s.q, sizeof q), std::memcpy(v, s.v, sizeof v);
                                   c->rk4(q, v, s.tau, g_dt);
                               }});
    }
    groups.push_back(fd);
    groups.push_back(rk4);
    for (int m = 0; m < FBM_N_MODES; ++m) {
        Group g{std::string("ctrl_") + MODE_NAMES[m], {}};
        for (const Column *c : COLUMNS)
            g.members.push_back({c->name, [c, m](size_t k) { c->ctrl(m, g_states[k].law(), out); }});
        if (with_others) g.members.push_back({"casadi_vm", [m](size_t k) { vm_ctrl(m, g_states[k], out); }});
        groups.push_back(g);
    }
    return groups;
}

// ---- the closed loop ---------------------------------------------------------------------------
// ctl_step + plant_rk4 of the scenario, one call = one 1 ms step; the run goes on from call to
// call, restarted from the scenario's initial state after loop_steps steps.
struct Loop {
    sil_params_t sil;
    long steps = 0, scenario_steps = 0, k = -1, faults = 0, run = 0;
    double q[NV], v[NV], vdot[NV], tau[NA];

    void step()
    {
        static const double q_rest[NV] = FBM_Q_REST;
        if (k < 0 || k >= steps) {
            if (k >= 0) ctl_terminate();
            for (int i = 0; i < NV; ++i) {
                q[i] = q_rest[i] + (i < NB ? sil.initial_deflection[i] : 0.0);
                v[i] = vdot[i] = 0.0;
            }
            if (ctl_init(&sil.ctl, q) != CTL_OK) throw std::runtime_error("ctl_init failed");
            k = 0;
        }
        const double t = (double)k * sil.ctl.dt;
        if (ctl_step(t, q, v, vdot, tau, nullptr) >= CTL_ERR_FIRST) ++faults;
        if (plant_rk4(q, v, tau, sil.ctl.dt, &sil.plant, vdot) != PLANT_OK) ++faults;
        ++k, ++run;
    }
};
Loop g_loop;

void init_loop(const bench::Config &cfg, long loop_steps)
{
    char err[512];
    if (sil_params_read(cfg.str("sil_params").c_str(), &g_loop.sil, err, sizeof err) != 0)
        throw std::runtime_error(std::string("sil params: ") + err);
    g_loop.scenario_steps = (long)std::floor((g_loop.sil.ctl.duration + g_loop.sil.rest) / g_loop.sil.ctl.dt + 0.5);
    g_loop.steps = loop_steps <= 0 || loop_steps > g_loop.scenario_steps ? std::min(g_loop.scenario_steps, 2000L)
                                                                          : loop_steps;
}

// ---- MuJoCo ------------------------------------------------------------------------------------
struct Mujoco {
    std::string status = "not built with MuJoCo", version;
    bool ok = false;
    std::vector<double> tau_all;  // per state, nv
};
Mujoco g_mujoco;

#ifdef BENCH_WITH_MUJOCO
typedef int (*eval_t)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *, int);
void generated_mass(const double *q, double *M)
{
    static const casadi_real *arg[FBM_ATLEAST1(FBM_SZ_ARG)];
    static casadi_real *res[FBM_ATLEAST1(FBM_SZ_RES)], w[FBM_ATLEAST1(FBM_SZ_W)];
    static casadi_int iw[FBM_ATLEAST1(FBM_SZ_IW)];
    arg[0] = q, res[0] = M;
    if (FBM_FN(mass)(arg, res, iw, w, 0) != 0) throw std::runtime_error("generated mass failed");
}

void init_mujoco(const bench::Config &cfg, std::map<std::string, double> &checks)
{
    const auto names = cfg.list("joint_names");
    std::vector<const char *> cnames;
    for (const auto &n : names) cnames.push_back(n.c_str());
    const auto kb = cfg.nums("base_stiffness"), db = cfg.nums("base_damping"), dm = cfg.nums("arm_damping"),
               qr = cfg.nums("q_rest"), g = cfg.nums("gravity");
    std::vector<double> stiff(NV, 0.0), damp(NV, 0.0);
    for (int i = 0; i < NB; ++i) stiff[i] = kb[i], damp[i] = db[i];
    for (int i = 0; i < NA; ++i) damp[NB + i] = dm[i];
    char err[1200];
    if ((int)cnames.size() != NV) {
        g_mujoco.status = "joint_names has the wrong length";
        return;
    }
    if (mjb_init(cfg.str("urdf").c_str(), NV, cnames.data(), stiff.data(), qr.data(), damp.data(), g.data(), g_dt,
                 err, (int)sizeof err) != 0) {
        g_mujoco.status = err;
        return;
    }
    g_mujoco.ok = true;
    g_mujoco.status = "ok";
    g_mujoco.version = mjb_version();
    g_mujoco.tau_all.assign(g_states.size() * NV, 0.0);
    double worst_m = 0.0, worst_s = 0.0, M1[NV * NV], M2[NV * NV];
    for (size_t k = 0; k < g_states.size(); ++k) {
        const State &s = g_states[k];
        double *ta = &g_mujoco.tau_all[k * NV];
        for (int i = 0; i < NA; ++i) ta[NB + i] = s.tau[i];
        mjb_mass(s.q, M1);
        generated_mass(s.q, M2);
        worst_m = std::max(worst_m, rel_diff(M1, M2, NV * NV));
        const Stepper mujoco = [ta](double *q, double *v, const State &st) { mjb_step(st.q, st.v, ta, q, v); };
        const auto x1 = step_change(rk4_of(bench::GENERATED), s), x2 = step_change(mujoco, s);
        worst_s = std::max(worst_s, rel_diff(x2.data(), x1.data(), 2 * NV));
    }
    checks["mass_mujoco_vs_generated"] = worst_m;
    checks["rk4_step_mujoco_vs_generated"] = worst_s;
}

void add_mujoco(std::vector<Group> &groups)
{
    if (!g_mujoco.ok) return;
    for (auto &g : groups)
        if (g.name == "rk4")
            g.members.push_back({"mujoco", [](size_t k) {
                                     static double q[NV], v[NV];
                                     const State &s = g_states[k];
                                     mjb_step(s.q, s.v, &g_mujoco.tau_all[k * NV], q, v);
                                 }});
}
#else
void init_mujoco(const bench::Config &, std::map<std::string, double> &) {}
void add_mujoco(std::vector<Group> &) {}
#endif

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

std::string groups_json(const std::vector<Group> &groups)
{
    std::ostringstream o;
    o << "{";
    for (size_t gi = 0; gi < groups.size(); ++gi) {
        const Group &g = groups[gi];
        o << (gi ? ",\n    " : "\n    ") << quote(g.name) << ": {";
        for (size_t mi = 0; mi < g.members.size(); ++mi) {
            const Member &m = g.members[mi];
            const timing::Distribution d = timing::distribution(m.ns);
            o << (mi ? ",\n      " : "\n      ") << quote(m.name) << ": {\"p50_ns\": " << num(d.p50)
              << ", \"p90_ns\": " << num(d.p90) << ", \"p99_ns\": " << num(d.p99) << ", \"max_ns\": " << num(d.max)
              << ", \"min_ns\": " << num(d.min) << ", \"mean_ns\": " << num(d.mean) << ", \"calls\": " << d.count
              << ", \"batch\": " << m.batch << ", \"allocs_per_call\": " << num(m.allocs_per_call) << "}";
        }
        o << "}";
    }
    return o.str() + "\n  }";
}

void keep_only(std::vector<Group> &groups, const std::string &only)
{
    if (only.empty()) return;
    std::vector<Group> kept;
    const std::string names = "," + only + ",";
    for (auto &g : groups)
        if (names.find("," + g.name + ",") != std::string::npos) kept.push_back(std::move(g));
    groups = std::move(kept);
}

Options parse(int argc, char **argv)
{
    Options o;
    for (int i = 3; i + 1 < argc; i += 2) {
        const std::string a = argv[i];
        if (a == "--rounds") o.rounds = std::atoi(argv[i + 1]);
        else if (a == "--target-ms") o.target_ms = std::atof(argv[i + 1]);
        else if (a == "--cold-ticks") o.cold_ticks = std::atoi(argv[i + 1]);
        else if (a == "--loop-steps") o.loop_steps = std::atol(argv[i + 1]);
        else if (a == "--cpu") o.cpu = std::atoi(argv[i + 1]);
        else if (a == "--only") o.only = argv[i + 1];
        else throw std::invalid_argument("unknown option " + a);
    }
    return o;
}

const char *USAGE = "usage: bench_harness CONFIG OUT.json [--rounds N] [--target-ms T] [--cold-ticks C] "
                    "[--loop-steps S] [--cpu K] [--only G,...]\n";

} // namespace

int main(int argc, char **argv)
{
    if (argc < 3) {
        std::cerr << USAGE;
        return 2;
    }
    try {
        const Options opt = parse(argc, argv);
        const std::string pin_error = opt.cpu >= 0 ? timing::pin_to_cpu(opt.cpu) : "not requested";
        const bench::Config cfg = bench::Config::read(argv[1]);
        read_states(cfg.str("states"));
        g_dt = cfg.num("dt");
        bench::check_work();
        bench::expert::init(cfg);
        for (int m = 0; m < FBM_N_MODES; ++m) g_vm[m] = bench::vm::load(cfg.str(std::string("vm_ctrl_") + MODE_NAMES[m]));
        if (plant_init() != PLANT_OK) throw std::runtime_error("plant_init failed");
        init_loop(cfg, opt.loop_steps);
        g_ticks_per_ns = timing::ticks_per_ns();

        std::vector<std::vector<double>> ctrl_outputs[FBM_N_MODES];
        std::map<std::string, double> checks = same_numbers(ctrl_outputs);
        init_mujoco(cfg, checks);

        std::vector<Group> hot = function_groups(true);
        add_mujoco(hot);
        hot.push_back({"closed_loop", {{"generated", [](size_t) { g_loop.step(); }}}});
        hot.push_back({"clock", {{"dependent_adds_4096", dependent_adds}}});
        keep_only(hot, opt.only);
        run_hot(hot, opt.rounds, opt.target_ms * 1e6);
        std::vector<Group> cold = function_groups(false);
        keep_only(cold, opt.only);
        timing::Evictor evictor;
        run_cold(cold, opt.cold_ticks, evictor);

        std::ostringstream o;
        o << "{\n  \"model\": " << quote(FBM_MODEL_NAME) << ",\n";
        o << "  \"rounds\": " << opt.rounds << ",\n  \"target_ms\": " << num(opt.target_ms) << ",\n";
        o << "  \"cold_ticks\": " << opt.cold_ticks << ",\n  \"evicted_bytes\": " << evictor.bytes() << ",\n";
        o << "  \"states\": " << g_states.size() << ",\n  \"dt\": " << num(g_dt) << ",\n";
        o << "  \"cpu\": " << (pin_error.empty() ? std::to_string(opt.cpu) : "null") << ",\n";
        o << "  \"pin_error\": " << (pin_error.empty() ? "null" : quote(pin_error)) << ",\n";
        o << "  \"ticks_per_ns\": " << num(g_ticks_per_ns) << ",\n";
        o << "  \"clock_cycles_per_call\": " << num(CLOCK_CYCLES) << ",\n";
        o << "  \"expert_baseline\": " << quote(bench::expert::describe()) << ",\n";
        o << "  \"casadi_version\": " << quote(bench::vm::version()) << ",\n";
        o << "  \"mujoco\": {\"status\": " << quote(g_mujoco.status) << ", \"version\": "
          << (g_mujoco.version.empty() ? "null" : quote(g_mujoco.version)) << "},\n";
        o << "  \"closed_loop\": {\"steps\": " << g_loop.steps << ", \"scenario_steps\": " << g_loop.scenario_steps
          << ", \"steps_run\": " << g_loop.run << ", \"faults\": " << g_loop.faults << "},\n";
        o << "  \"checks\": {";
        bool first = true;
        for (const auto &kv : checks) {
            o << (first ? "\n    " : ",\n    ") << quote(kv.first) << ": " << num(kv.second);
            first = false;
        }
        o << "\n  },\n  \"hot\": " << groups_json(hot) << ",\n  \"cold\": " << groups_json(cold) << ",\n";
        o << "  \"ctrl_outputs\": {";
        for (int m = 0; m < FBM_N_MODES; ++m) {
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
    } catch (const std::invalid_argument &e) {
        std::cerr << "bench_harness: " << e.what() << "\n" << USAGE;
        return 2;
    } catch (const std::exception &e) {
        std::cerr << "bench_harness: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
