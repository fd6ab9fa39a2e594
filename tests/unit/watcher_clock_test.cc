// WatcherClock (common/util/watcher_clock.h): gaps up to max_gap pass as they are, a longer
// gap (the watcher's own stall) counts one period; on random, jittery, hostile read times the
// watcher's time never runs ahead of the monotonic clock, never goes back, and never stands
// still across a gap.

#include "common/util/watcher_clock.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace stewart {
namespace {

TEST(WatcherClockTest, ShortGapsPassAsTheyAreAndALongOneCountsOnePeriod) {
  // Binary fractions: every sum below is exact.
  WatcherClock c(0.125, 0.0009765625);
  EXPECT_EQ(c.Read(50.0), 0.0);  // the first read starts it
  EXPECT_EQ(c.Read(50.0625), 0.0625);
  EXPECT_EQ(c.Read(50.1875), 0.1875);  // a gap of exactly max_gap passes
  EXPECT_EQ(c.stalls(), 0u);
  EXPECT_EQ(c.Read(51.6875), 0.1884765625);  // 1.5 s stalled: one period
  EXPECT_EQ(c.stalls(), 1u);
  EXPECT_EQ(c.last_stall(), 1.5);
  EXPECT_EQ(c.longest_stall(), 1.5);
  EXPECT_EQ(c.Read(51.75), 0.2509765625);  // and on as before
}

TEST(WatcherClockTest, AReadBackInTimeOrNotANumberPassesNoTime) {
  WatcherClock c(0.125, 0.0009765625);
  c.Read(10.0);
  EXPECT_EQ(c.Read(10.0625), 0.0625);
  EXPECT_EQ(c.Read(9.0), 0.0625);    // back in time: nothing
  EXPECT_EQ(c.Read(10.125), 0.125);  // measured from the latest read, not from 9.0
  EXPECT_EQ(c.Read(std::numeric_limits<double>::quiet_NaN()), 0.125);
  EXPECT_EQ(c.Read(std::numeric_limits<double>::infinity()), 0.125);
  EXPECT_EQ(c.Read(10.25), 0.25);
  EXPECT_EQ(c.stalls(), 0u);
  // A non-finite first read does not start it (nor freeze it).
  WatcherClock d(0.125, 0.0009765625);
  EXPECT_EQ(d.Read(std::numeric_limits<double>::infinity()), 0.0);
  EXPECT_EQ(d.Read(3.0), 0.0);
  EXPECT_EQ(d.Read(3.0625), 0.0625);
}

// Property: over random read times (jitter, bursts of reads at one instant, stalls of up to
// 3 s), the watcher's time advances by exactly min(gap, max_gap)-or-period per read, so it is
// never ahead of the monotonic time elapsed, never decreases, and grows by at least
// min(gap, period) across every gap.
TEST(WatcherClockTest, RandomReadTimesKeepItsPromises) {
  std::mt19937_64 rng(20261218);
  for (int trial = 0; trial < 200; ++trial) {
    const double period = std::uniform_real_distribution<double>(1e-4, 1e-2)(rng);
    const double max_gap = period * std::uniform_real_distribution<double>(1.0, 200.0)(rng);
    WatcherClock c(max_gap, period);
    double now = std::uniform_real_distribution<double>(0.0, 1e6)(rng);
    const double start = now;
    double last = c.Read(now);
    std::uint64_t stalls = 0;
    for (int i = 0; i < 2000; ++i) {
      double gap = 0.0;
      switch (rng() % 4) {
        case 0:
          gap = 0.0;  // two reads at one instant
          break;
        case 1:
        case 2:
          gap = period * std::uniform_real_distribution<double>(0.2, 3.0)(rng);  // jitter
          break;
        default:
          gap = std::uniform_real_distribution<double>(0.0, 3.0)(rng);  // anything, stalls
      }
      const double next = now + gap;
      gap = next - now;  // the gap as the clock sees it (now is large: rounding)
      now = next;
      const double t = c.Read(now);
      ASSERT_GE(t, last);
      ASSERT_LE(t - last, std::max(gap, period) + 1e-9);
      ASSERT_GE(t - last, std::min(gap, period) - 1e-9);
      if (gap > max_gap) {
        ++stalls;
        ASSERT_NEAR(t - last, period, 1e-9);
      } else {
        ASSERT_NEAR(t - last, gap, 1e-9);
      }
      ASSERT_LE(t, now - start + 1e-6);
      last = t;
    }
    EXPECT_EQ(c.stalls(), stalls);
  }
}

}  // namespace
}  // namespace stewart
