// How the harness times a call: the time-stamp counter read around each call (fenced, so the
// call has finished before the second read), converted to ns with the counter's rate measured
// against CLOCK_MONOTONIC; distributions of such per-call times; cache eviction for the
// cold-cache ticks; pinning the process to one CPU.
#ifndef BENCH_TIMING_HPP
#define BENCH_TIMING_HPP

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <x86intrin.h>

namespace bench {
namespace timing {

// The time-stamp counter, fenced on both sides.
inline uint64_t ticks()
{
    _mm_lfence();
    const uint64_t t = __rdtsc();
    _mm_lfence();
    return t;
}

// Counter ticks per ns, measured over about 50 ms against CLOCK_MONOTONIC.
double ticks_per_ns();

// Summary of a set of per-call times (ns): nearest-rank percentiles.
struct Distribution {
    double p50 = 0, p90 = 0, p99 = 0, max = 0, min = 0, mean = 0;
    size_t count = 0;
};
Distribution distribution(std::vector<float> ns);

// Evicts the data and instruction caches of this core and the shared last level: reads a
// buffer of 1.5 times the last-level cache plus the core's level 2 (one load per line), then
// runs 128 KiB of straight-line code. Branch predictors are not reset.
class Evictor {
public:
    Evictor();
    void evict();
    size_t bytes() const { return buffer_.size(); }

private:
    std::vector<char> buffer_;
};

// Pins the calling process to `cpu`; returns an empty string, or why it could not.
std::string pin_to_cpu(int cpu);

} // namespace timing
} // namespace bench

#endif
