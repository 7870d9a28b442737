// The columns of the benchmark's tables: the same functions in three implementations, each
// compiled with the flags of the build it is timed in (generic or tuned):
//   generated  the generated C (generated/<model>/, the shipped library in the generic build)
//   plain      CasADi's plain code generation of the same Pinocchio algorithms (bench/plain.py)
//   expert     the expert Pinocchio baseline (bench/expert.cpp)
// The generated and plain functions are called here (bench/columns.cpp) with static work
// arrays checked against their _work(); every RK4 step is bench/rk4.hpp on the column's fd.
#ifndef BENCH_COLUMNS_HPP
#define BENCH_COLUMNS_HPP

namespace bench {

// The laws' inputs, in the order of FBM_LAW_IN_*.
struct LawInputs {
    const double *q, *v, *ref, *mom_hold, *gains, *vdot_b_meas;
};

struct Column {
    const char *name;
    void (*fd)(const double *q, const double *v, const double *tau, double *vdot);
    void (*rk4)(double *q, double *v, const double *tau, double dt);
    // mode: FBM_MODE_*; out: the laws' outputs one after the other (FBM_LAW_OUT_OFFSETS)
    void (*ctrl)(int mode, const LawInputs &in, double *out);
};

// Throws std::runtime_error when a generated or plain function needs larger work arrays than
// columns.cpp has.
void check_work();

extern const Column GENERATED, PLAIN, EXPERT;

} // namespace bench

#endif
