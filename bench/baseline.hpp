// The Pinocchio baseline of the benchmark: the terms, the forward dynamics, one RK4 step and the
// three control laws of codegen/derive/control.py written with Pinocchio's numeric C++ API and
// fixed-size Eigen (a Data created once, nothing allocated per call). Compiled per model: the
// dimensions come from the generated <model>_model.h (FBM_NV, FBM_NB, FBM_NA, FBM_NT, FBM_NMOM).
#ifndef BENCH_BASELINE_HPP
#define BENCH_BASELINE_HPP

#include <string>

#include "config.hpp"

namespace bench {
namespace pin_baseline {

// Load the URDF and the model's parameters; throws std::runtime_error on an unsupported option.
void init(const Config &config);

// A one-line description of the Pinocchio calls each function makes (for the report).
std::string describe();

void mass(const double *q, double *M);                       // nv x nv, column-major, full
void bias(const double *q, const double *v, double *b);      // rnea(q, v, 0)
void je(const double *q, double *J);                         // m x n, column-major
double det_a(const double *q);
void fd(const double *q, const double *v, const double *tau, double *vdot);
// One RK4 step of length dt with tau held (the same stages as runtime_c/plant.c).
void rk4(double *q, double *v, const double *tau, double dt);
// One control law: mode 0 vs, 1 vs_off, 2 mc; out = [tau (n), qddot_r (n), vdot_b (k),
// detA (1), momentum (k_mom)].
void ctrl(int mode, const double *q, const double *v, const double *ref, const double *mom_hold,
          const double *gains, const double *vdot_b_meas, double *out);

} // namespace pin_baseline
} // namespace bench

#endif
