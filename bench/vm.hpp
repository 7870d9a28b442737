// A saved casadi::Function evaluated by CasADi's virtual machine, called with raw pointers
// (bench/vm.cpp, linked against the casadi wheel's libcasadi.so).
#ifndef BENCH_VM_HPP
#define BENCH_VM_HPP

#include <string>

namespace bench {
namespace vm {

struct Handle;

// Load a function saved with casadi.Function.save(path); throws std::runtime_error.
Handle *load(const std::string &path);
// Evaluate: arg (n_in pointers), res (n_out pointers). Returns CasADi's status (0 on success).
int call(Handle *h, const double *const *arg, double *const *res);
long long n_instructions(Handle *h);
std::string version();

} // namespace vm
} // namespace bench

#endif
