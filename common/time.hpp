#pragma once
// Time as a type: every measurement carries a MonotonicTime, algorithms are
// handed `now` instead of reading a clock. The epoch is the HAL clock's (boot
// time on linux, mission start on sim/mock); it is never wall-clock time.

#include <chrono>
#include <cstdint>

namespace forager {

// Tag clock for the HAL's monotonic time line. It has no now(): only a
// hal::Clock instance knows the time.
struct MonotonicClock {
    using rep = std::int64_t;
    using period = std::nano;
    using duration = std::chrono::nanoseconds;
    using time_point = std::chrono::time_point<MonotonicClock, duration>;
    static constexpr bool is_steady = true;
};

using Duration = std::chrono::nanoseconds;
using MonotonicTime = MonotonicClock::time_point;

constexpr double ToSeconds(Duration d) { return static_cast<double>(d.count()) * 1e-9; }
constexpr double ToSeconds(MonotonicTime t) { return ToSeconds(t.time_since_epoch()); }
constexpr Duration FromSeconds(double s) {
    return Duration(static_cast<std::int64_t>(s * 1e9 + (s >= 0 ? 0.5 : -0.5)));
}
constexpr MonotonicTime TimeFromSeconds(double s) { return MonotonicTime(FromSeconds(s)); }
constexpr MonotonicTime TimeFromNanoseconds(std::int64_t ns) { return MonotonicTime(Duration(ns)); }

}  // namespace forager
