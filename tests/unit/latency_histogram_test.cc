#include "common/util/latency_histogram.h"

#include <gtest/gtest.h>

#include "common/util/json_reader.h"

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

// The statistics files' form of a latency: its quantiles, maximum and count under their keys.
TEST(LatencyHistogramTest, WritesItsQuantilesMaximumAndCountAsJson) {
  LatencyHistogram h(100);
  for (int i = 0; i < 10; ++i) h.Add(10.0 * i + 0.5);  // 0.5 .. 90.5 µs
  JsonWriter w;
  WriteLatencyJson(&w, h, "ticks");
  const JsonValue v = JsonValue::Parse(w.str());
  EXPECT_EQ(v["p50"].number(), h.Quantile(0.5));
  EXPECT_EQ(v["p99"].number(), h.Quantile(0.99));
  EXPECT_EQ(v["max"].number(), 90.5);
  EXPECT_EQ(v["ticks"].number(), 10);
  EXPECT_FALSE(v.has("count"));
}

}  // namespace
}  // namespace stewart
