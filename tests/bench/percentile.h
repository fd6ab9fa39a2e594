#pragma once

// The q-quantile (0..1) of a sample, the value at index floor(q * n) of the sorted sample
// (the largest for q = 1); 0 for an empty sample. The benchmark tools' one definition.

#include <algorithm>
#include <vector>

namespace stewart::bench {

inline double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

}  // namespace stewart::bench
