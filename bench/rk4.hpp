// One RK4 step of length dt with tau held, the same stages and the same arithmetic as the
// runtime's plant_rk4 (runtime_c/plant.c), on any forward dynamics fd(q, v, tau, vdot): the
// bench's RK4 step of every column (generated, plain, expert), compiled with the column's flags.
#ifndef BENCH_RK4_HPP
#define BENCH_RK4_HPP

namespace bench {

template <int NV, class Fd>
void rk4_step(Fd &&fd, double *q, double *v, const double *tau, double dt)
{
    static const double weight[4] = {1.0, 2.0, 2.0, 1.0};
    static const double offset[4] = {0.0, 0.5, 0.5, 1.0};
    double dq[4][NV], dv[4][NV], qs[NV], vs[NV];
    for (int stage = 0; stage < 4; ++stage) {
        for (int i = 0; i < NV; ++i) {
            const double h = stage == 0 ? 0.0 : offset[stage] * dt;
            qs[i] = q[i] + (stage == 0 ? 0.0 : h * dq[stage - 1][i]);
            vs[i] = v[i] + (stage == 0 ? 0.0 : h * dv[stage - 1][i]);
        }
        for (int i = 0; i < NV; ++i) dq[stage][i] = vs[i];
        fd(qs, vs, tau, dv[stage]);
    }
    for (int i = 0; i < NV; ++i) {
        double sq = 0.0, sv = 0.0;
        for (int stage = 0; stage < 4; ++stage) {
            sq += weight[stage] * dq[stage][i];
            sv += weight[stage] * dv[stage][i];
        }
        q[i] += dt / 6.0 * sq;
        v[i] += dt / 6.0 * sv;
    }
}

} // namespace bench

#endif
