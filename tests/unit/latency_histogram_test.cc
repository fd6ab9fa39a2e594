#include "common/util/latency_histogram.h"

#include <gtest/gtest.h>

namespace stewart {
namespace {

TEST(LatencyHistogramTest, QuantilesAtMicrosecondResolution) {
  LatencyHistogram h(1000);
  EXPECT_EQ(h.Quantile(0.5), 0.0);
  for (int i = 0; i < 100; ++i) h.Add(i + 0.5);  // 0.5, 1.5, ..., 99.5 µs
  EXPECT_EQ(h.count(), 100u);
  EXPECT_EQ(h.Quantile(0.5), 51.0);  // 51 samples lie below 51 µs
  EXPECT_EQ(h.Quantile(0.99), 100.0);
  EXPECT_EQ(h.max(), 99.5);
  h.Add(5000.0);  // beyond the range: the overflow bin, exact maximum
  EXPECT_EQ(h.max(), 5000.0);
  EXPECT_EQ(h.Quantile(1.0), 1001.0);
  h.Add(-3.0);  // a clock step backwards counts as 0
  EXPECT_EQ(h.count(), 102u);
}

}  // namespace
}  // namespace stewart
