#pragma once

// Durations: the config and the models count seconds (double), the clocks, DDS and the wire
// count integer nanoseconds. One conversion each way, rounded to the nearest nanosecond
// (0.001 s is 1 000 000 ns, not 999 999 from a truncated 0.000999999...).

#include <chrono>
#include <cmath>
#include <cstdint>

namespace stewart {

inline std::int64_t SecondsToNs(double seconds) { return std::llround(seconds * 1e9); }

inline std::chrono::nanoseconds ToNanoseconds(double seconds) {
  return std::chrono::nanoseconds(SecondsToNs(seconds));
}

inline double NsToSeconds(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }

}  // namespace stewart
