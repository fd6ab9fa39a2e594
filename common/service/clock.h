#pragma once

// The clocks, read only by the services' nodes and tools: the pure code in common/ is given
// times, it never reads them.

#include <time.h>

#include <cstdint>

namespace stewart {

// CLOCK_REALTIME in ns since the Unix epoch, the stamp_ns of every topic.
inline std::int64_t WallClockNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

// CLOCK_MONOTONIC in ns: loop deadlines, ages and timeouts inside one process.
inline std::int64_t MonotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

}  // namespace stewart
