// CasADi's virtual machine, with the work arrays allocated once (see vm.hpp).
#include "vm.hpp"

#include <stdexcept>
#include <vector>

#include <casadi/casadi.hpp>

namespace bench {
namespace vm {

struct Handle {
    casadi::Function f;
    std::vector<const double *> arg;
    std::vector<double *> res;
    std::vector<casadi_int> iw;
    std::vector<double> w;
    int mem = 0;
    size_t n_in = 0, n_out = 0;
};

Handle *load(const std::string &path)
{
    Handle *h = new Handle;
    h->f = casadi::Function::load(path);
    h->n_in = h->f.n_in();
    h->n_out = h->f.n_out();
    h->arg.resize(h->f.sz_arg());
    h->res.resize(h->f.sz_res());
    h->iw.resize(h->f.sz_iw() + 1);
    h->w.resize(h->f.sz_w() + 1);
    h->mem = h->f.checkout();
    return h;
}

int call(Handle *h, const double *const *arg, double *const *res)
{
    for (size_t i = 0; i < h->n_in; ++i) h->arg[i] = arg[i];
    for (size_t i = 0; i < h->n_out; ++i) h->res[i] = res[i];
    return h->f(h->arg.data(), h->res.data(), h->iw.data(), h->w.data(), h->mem);
}

long long n_instructions(Handle *h) { return (long long)h->f.n_instructions(); }

std::string version() { return casadi::CasadiMeta::version(); }

} // namespace vm
} // namespace bench
