#include "common/sim/tracking_metrics.h"

#include <algorithm>
#include <cmath>

namespace stewart {

void TrackingMetrics::Add(double t, const Vector6d& error, const Vector6d& sliding,
                          const Vector6d& leg_forces, const Vector6d& leg_lengths, bool saturated) {
  if (s_.steps == 0) {
    s_.leg_length_min = leg_lengths.minCoeff();
    s_.leg_length_max = leg_lengths.maxCoeff();
  } else {
    s_.leg_length_min = std::min(s_.leg_length_min, leg_lengths.minCoeff());
    s_.leg_length_max = std::max(s_.leg_length_max, leg_lengths.maxCoeff());
  }
  ++s_.steps;
  s_.peak_leg_force = std::max(s_.peak_leg_force, leg_forces.cwiseAbs().maxCoeff());
  if (saturated) ++s_.saturated_steps;
  if (t + 1e-12 < window_start_) return;

  if (s_.window_samples == 0) first_window_t_ = t;
  last_window_t_ = t;
  ++s_.window_samples;
  sum_sq_ += error.cwiseAbs2();
  s_.max_error = s_.max_error.cwiseMax(error.cwiseAbs());
  s_.max_abs_sliding = s_.max_abs_sliding.cwiseMax(sliding.cwiseAbs());
  if (have_last_forces_) s_.force_total_variation += (leg_forces - last_forces_).cwiseAbs().sum();
  last_forces_ = leg_forces;
  have_last_forces_ = true;
}

TrackingSummary TrackingMetrics::Summary() const {
  TrackingSummary out = s_;
  if (s_.window_samples > 0) {
    out.rms_error = (sum_sq_ / static_cast<double>(s_.window_samples)).cwiseSqrt();
    out.window_duration = last_window_t_ - first_window_t_;
  }
  return out;
}

}  // namespace stewart
