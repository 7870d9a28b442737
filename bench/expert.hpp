// The expert Pinocchio baseline of the benchmark: the forward dynamics, one RK4 step and the
// control law of every mode of codegen/derive/control.py written as a Pinocchio expert would,
// compiled header-only with the flags of the build it is timed in (bench/expert.cpp; the
// choices are explained in bench/notes.md). Compiled per model: the dimensions and the laws' layout come
// from the generated <model>_model.h (FBM_NV, FBM_NB, FBM_NA, FBM_NT, FBM_NMOM, FBM_LAW_*,
// FBM_GAIN_*, FBM_REF_*).
#ifndef BENCH_EXPERT_HPP
#define BENCH_EXPERT_HPP

#include <string>

#include "config.hpp"

namespace bench {
namespace expert {

// Build the model (bench/pin_model.hpp) and read the law's options; throws std::runtime_error
// on an option or a structure the baseline does not implement.
void init(const Config &config);

// A one-line description of the Pinocchio calls each function makes (for the report).
std::string describe();

void fd(const double *q, const double *v, const double *tau, double *vdot);
// One RK4 step of length dt with tau held (bench/rk4.hpp).
void rk4(double *q, double *v, const double *tau, double dt);
// One control law: mode FBM_MODE_* of the generated header; out: the laws' outputs one after
// the other (FBM_LAW_OUT_OFFSETS).
void ctrl(int mode, const double *q, const double *v, const double *ref, const double *mom_hold,
          const double *gains, const double *vdot_b_meas, double *out);

} // namespace expert
} // namespace bench

#endif
