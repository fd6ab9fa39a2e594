#pragma once

// Run statistics shared by stewart-sim, the distributed launcher and telemetry tools:
// tracking error per axis (RMS and max |e| over t ≥ window_start), leg force and length
// extremes, and leg-force total variation Σ_k Σ_i |Γ_i(k) − Γ_i(k−1)| as the chattering measure.

#include <array>
#include <cstdint>

#include "common/math/types.h"

namespace stewart {

struct TrackingSummary {
  Vector6d rms_error = Vector6d::Zero();  // m, rad
  Vector6d max_error = Vector6d::Zero();  // m, rad (max |e_i|)
  Vector6d max_abs_sliding = Vector6d::Zero();
  double peak_leg_force = 0.0;  // N, max |Γ_i| over the whole run
  double leg_length_min = 0.0;  // m, over the whole run
  double leg_length_max = 0.0;
  double force_total_variation = 0.0;  // N, over t ≥ window_start
  double window_duration = 0.0;        // s, length of the metrics window
  std::int64_t steps = 0;              // samples seen
  std::int64_t window_samples = 0;
  std::int64_t saturated_steps = 0;  // steps where any leg force hit its limit
};

class TrackingMetrics {
 public:
  explicit TrackingMetrics(double window_start) : window_start_(window_start) {}

  void Add(double t, const Vector6d& error, const Vector6d& sliding, const Vector6d& leg_forces,
           const Vector6d& leg_lengths, bool saturated);

  TrackingSummary Summary() const;

 private:
  double window_start_;
  double first_window_t_ = 0.0;
  double last_window_t_ = 0.0;
  Vector6d sum_sq_ = Vector6d::Zero();
  Vector6d last_forces_ = Vector6d::Zero();
  bool have_last_forces_ = false;
  TrackingSummary s_;
};

}  // namespace stewart
