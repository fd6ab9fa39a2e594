#pragma once

// The clock a watcher judges others' silence by, not charged with the watcher's own stalls.
//
// The plant judges its controller by the age of the last accepted command (the command
// deadline), the cueing judges the flight-sim host by the age of the last demand (the demand
// timeout). Each reads this clock at least once per period. Time passes on it as on the
// monotonic clock, except across a gap between two reads longer than `max_gap` (well below
// the deadline, so that a pause just under the deadline is excused too): then the watcher
// itself did not run (descheduled, stopped, the machine paused) and nobody could have answered
// what it had not asked or been judged by it, so the gap counts as one `period`. A silence is
// still caught while the watcher is stalling: every gap costs at least min(gap, period), so a
// watcher that only ever runs late judges in its own periods (a dead controller faults the
// platform after command_deadline / period ticks however slowly the plant ticks).
//
// Pure: no clock of its own, the caller passes its monotonic time.

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace stewart {

class WatcherClock {
 public:
  // max_gap: s, the longest gap charged as it is (a threshold below the deadline the watcher
  // enforces; infinity: every gap is charged as it is); period: s, what a longer gap is
  // charged.
  WatcherClock(double max_gap, double period) : max_gap_(max_gap), period_(period) {}

  // The watcher's time (s) at monotonic time `now` (s). Reads must not go back in time; one
  // that does (a caller mixing clocks) is taken as no time passing, and a non-finite one is
  // ignored.
  double Read(double now) {
    if (!std::isfinite(now)) return time_;
    if (!started_) {
      started_ = true;
      last_ = now;
      return time_;
    }
    const double gap = now - last_;
    if (gap > max_gap_) {
      ++stalls_;
      last_stall_ = gap;
      longest_stall_ = std::max(longest_stall_, gap);
      time_ += period_;
    } else if (gap > 0.0) {
      time_ += gap;
    }
    last_ = std::max(last_, now);
    return time_;
  }

  // Gaps longer than max_gap so far, the last and the longest (s).
  std::uint64_t stalls() const { return stalls_; }
  double last_stall() const { return last_stall_; }
  double longest_stall() const { return longest_stall_; }

 private:
  double max_gap_;
  double period_;
  bool started_ = false;
  double last_ = 0.0;  // the monotonic time of the last read
  double time_ = 0.0;  // the watcher's time
  std::uint64_t stalls_ = 0;
  double last_stall_ = 0.0;
  double longest_stall_ = 0.0;
};

}  // namespace stewart
