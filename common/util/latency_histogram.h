#pragma once

// A fixed histogram of durations at 1 µs resolution up to `range_us` (beyond it: an overflow
// bin), for statistics kept inside real-time loops: Add never allocates, quantiles are read
// afterwards. The maximum is kept exactly.

#include <algorithm>
#include <cstdint>
#include <string_view>
#include <vector>

#include "common/util/json_writer.h"

namespace stewart {

class LatencyHistogram {
 public:
  explicit LatencyHistogram(int range_us = 50000)
      : bins_(static_cast<std::size_t>(range_us) + 1, 0) {}

  void Add(double us) {
    const double clamped = std::clamp(us, 0.0, static_cast<double>(bins_.size() - 1));
    ++bins_[static_cast<std::size_t>(clamped)];
    ++count_;
    max_ = std::max(max_, us);
  }

  // The smallest bin edge (µs) below which a fraction q of the samples lie; 0 when empty.
  double Quantile(double q) const {
    if (count_ == 0) return 0.0;
    const auto target = static_cast<std::uint64_t>(q * static_cast<double>(count_));
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < bins_.size(); ++i) {
      seen += bins_[i];
      if (seen > target) return static_cast<double>(i + 1);
    }
    return static_cast<double>(bins_.size());
  }

  double max() const { return max_; }
  std::uint64_t count() const { return count_; }

 private:
  std::vector<std::uint64_t> bins_;
  std::uint64_t count_ = 0;
  double max_ = 0.0;
};

// `h` as the statistics files give a latency: {"p50", "p99", "max", count_key} (µs).
inline void WriteLatencyJson(JsonWriter* w, const LatencyHistogram& h,
                             std::string_view count_key = "count") {
  w->BeginObject();
  w->Key("p50").Value(h.Quantile(0.50));
  w->Key("p99").Value(h.Quantile(0.99));
  w->Key("max").Value(h.max());
  w->Key(count_key).Value(static_cast<long long>(h.count()));
  w->EndObject();
}

}  // namespace stewart
