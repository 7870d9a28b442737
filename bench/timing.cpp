// See timing.hpp.
#include "timing.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <numeric>

#include <sched.h>
#include <unistd.h>

namespace bench {
namespace timing {
namespace {

double monotonic_ns()
{
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return 1e9 * (double)ts.tv_sec + (double)ts.tv_nsec;
}

// sysconf's cache size, else the kernel's (sysfs), else `fallback`
size_t cache_bytes(int name, const char *index, size_t fallback)
{
    const long n = sysconf(name);
    if (n > 0) return (size_t)n;
    std::ifstream in(std::string("/sys/devices/system/cpu/cpu0/cache/") + index + "/size");
    size_t kib = 0;
    return in >> kib ? kib * 1024 : fallback;
}

// 128 KiB of one-byte instructions: more than the level 1 instruction and micro-op caches
__attribute__((noinline)) void run_straight_line_code()
{
    asm volatile(".rept 131072\n\tnop\n\t.endr");
}

volatile unsigned char g_sink;

} // namespace

double ticks_per_ns()
{
    const double t0 = monotonic_ns();
    const uint64_t c0 = ticks();
    while (monotonic_ns() - t0 < 5e7) {
    }
    const uint64_t c1 = ticks();
    return (double)(c1 - c0) / (monotonic_ns() - t0);
}

Distribution distribution(std::vector<float> ns)
{
    Distribution d;
    d.count = ns.size();
    if (ns.empty()) return d;
    std::sort(ns.begin(), ns.end());
    auto rank = [&](double q) { return (double)ns[(size_t)std::max(0.0, std::ceil(q * (double)ns.size()) - 1.0)]; };
    d.p50 = rank(0.50), d.p90 = rank(0.90), d.p99 = rank(0.99);
    d.min = ns.front(), d.max = ns.back();
    d.mean = std::accumulate(ns.begin(), ns.end(), 0.0) / (double)ns.size();
    return d;
}

Evictor::Evictor()
: buffer_(cache_bytes(_SC_LEVEL3_CACHE_SIZE, "index3", 64u << 20) * 3 / 2
          + cache_bytes(_SC_LEVEL2_CACHE_SIZE, "index2", 2u << 20), 1)
{
}

void Evictor::evict()
{
    unsigned char acc = 0;
    const volatile char *p = buffer_.data();
    for (size_t i = 0; i < buffer_.size(); i += 64) acc = (unsigned char)(acc + p[i]);
    g_sink = acc;
    run_straight_line_code();
}

std::string pin_to_cpu(int cpu)
{
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    if (sched_setaffinity(0, sizeof set, &set) != 0) return std::strerror(errno);
    return "";
}

} // namespace timing
} // namespace bench
