#pragma once

// The clocks, read only by the services' nodes and tools: the pure code in common/ is given
// times, it never reads them.

#include <time.h>

#include <cerrno>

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

// Sleeps until CLOCK_MONOTONIC reaches t_ns (a signal does not cut the sleep short).
inline void SleepUntilMonotonicNs(std::int64_t t_ns) {
  timespec ts{};
  ts.tv_sec = t_ns / 1000000000;
  ts.tv_nsec = t_ns % 1000000000;
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

// A periodic loop's pacing, as ros2_control's read -> update -> write loop is paced: Wait()
// sleeps until the tick, the last spin_ns of it polling the clock (the kernel's wake-up latency
// is taken off the tick at the cost of spin_ns of CPU per period); Next() moves to the next
// tick. A Wait() called after its tick counts an overrun (the work ended late); one more than a
// period late resynchronises to now (after a stall, no burst of catch-up ticks).
class PeriodicTicker {
 public:
  PeriodicTicker(std::int64_t period_ns, std::int64_t spin_ns)
      : period_ns_(period_ns), spin_ns_(spin_ns), tick_ns_(MonotonicNs() + period_ns) {}

  void Wait() {
    const std::int64_t now = MonotonicNs();
    if (now > tick_ns_) {
      ++overruns_;
      if (now > tick_ns_ + period_ns_) tick_ns_ = now;
    }
    SleepUntilMonotonicNs(tick_ns_ - spin_ns_);
    while (spin_ns_ > 0 && MonotonicNs() < tick_ns_) {
    }
  }
  void Next() { tick_ns_ += period_ns_; }

  std::int64_t tick_ns() const { return tick_ns_; }  // the tick waited for
  std::int64_t overruns() const { return overruns_; }

 private:
  std::int64_t period_ns_, spin_ns_, tick_ns_;
  std::int64_t overruns_ = 0;
};

}  // namespace stewart
