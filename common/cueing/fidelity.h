#pragma once

// Motion-cueing fidelity: what the pilot actually feels on the platform against what the
// aircraft did. Felt specific force and angular velocity come from the platform's motion
// (poses sampled every dt), at the pilot's reference point, gravity included, in the
// aircraft body axes of the input (x forward, y right, z down); the comparison per axis gives
// the measures the motion-cueing literature reports: RMS error, correlation, delay (the lag
// that maximises the correlation) and false cues (felt and demanded of opposite sign, both
// beyond a threshold). Pure.

#include <array>
#include <cstddef>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "common/cueing/washout.h"
#include "common/math/types.h"

namespace stewart {

// Felt motion for each pose (central differences inside, one-sided at the ends).
// pilot_P: the pilot's reference point in the platform frame (m); poses in B (z up).
std::vector<VehicleMotionSample> CalcFeltMotion(const std::vector<Vector6d>& poses, double dt,
                                                const Eigen::Vector3d& pilot_P, double gravity);

// CalcFeltMotion one pose at a time, in constant memory, with the same values: pose i's felt
// motion goes out once pose i + 1 is in (the first two once the third is), the last one's at
// Finish.
class FeltMotionStream {
 public:
  using Out = std::function<void(const VehicleMotionSample&)>;
  FeltMotionStream(double dt, const Eigen::Vector3d& pilot_P, double gravity, Out out);
  void Add(const Vector6d& pose);
  // Throws std::invalid_argument when fewer than three poses came.
  void Finish();
  long long poses() const { return n_; }

 private:
  const Vector6d& Pose(long long i) const { return pose_[static_cast<std::size_t>(i % 3)]; }
  const Eigen::Vector3d& Pilot(long long i) const {
    return pilot_[static_cast<std::size_t>(i % 3)];
  }
  // The differences centred on pose k (k − 1, k and k + 1 are in), then pose i's felt motion.
  void Differences(long long k);
  void Emit(long long i);
  double dt_, gravity_;
  Eigen::Vector3d pilot_P_;
  Out out_;
  long long n_ = 0;
  std::array<Vector6d, 3> pose_;          // the last three, by index mod 3
  std::array<Eigen::Vector3d, 3> pilot_;  // their pilot points in B
  Eigen::Vector3d acc_ = Eigen::Vector3d::Zero(), rpy_dot_ = Eigen::Vector3d::Zero();
};

struct FidelityAxis {
  double demanded_rms = 0.0, felt_rms = 0.0;
  double rms_error = 0.0;    // of felt − demanded
  double correlation = 0.0;  // Pearson, at zero lag
  double delay = 0.0;        // s, the lag of felt behind demanded with the best correlation
  double best_correlation = 0.0;
  long long false_cue_samples = 0;  // samples of opposite sign, both beyond the threshold
  long long false_cues = 0;         // separate occurrences (runs of such samples)
};

struct FidelityReport {
  std::array<FidelityAxis, 3> specific_force;    // x y z, m/s²
  std::array<FidelityAxis, 3> angular_velocity;  // p q r, rad/s
  long long samples = 0;
};

struct FidelityParams {
  double force_threshold = 0.3;  // m/s²
  double rate_threshold = 0.02;  // rad/s (≈ 1.1 °/s)
  double max_delay = 0.5;        // s searched for the delay
  // Specific force is compared as the deviation from 1 g, so z measures the heave cue.
  double gravity = kStandardGravity;  // m/s²
};

// demanded[i] and felt[i] are simultaneous, dt apart. Needs at least two samples.
FidelityReport CompareCues(const std::vector<VehicleMotionSample>& demanded,
                           const std::vector<VehicleMotionSample>& felt, double dt,
                           const FidelityParams& params);

// CompareCues one pair at a time, in memory bounded by the lags searched (max_delay / dt):
// the RMS figures and false cues are CompareCues' own; the correlations come from running sums
// (of each series less its first value, so a constant stretch has exactly no variance) and agree
// with a two-pass computation to rounding. CompareCues is this.
class CueComparer {
 public:
  CueComparer(double dt, const FidelityParams& params);
  void Add(const VehicleMotionSample& demanded, const VehicleMotionSample& felt);
  // Throws std::invalid_argument when fewer than two pairs came.
  FidelityReport Finish() const;
  long long samples() const { return n_; }

 private:
  // One axis: demanded d against felt f.
  struct Axis {
    double threshold = 0.0;
    double sd = 0.0, sf = 0.0, se = 0.0;  // Σd², Σf², Σ(f − d)²
    long long false_cue_samples = 0, false_cues = 0;
    bool in_false = false;
    double d0 = 0.0, f0 = 0.0;     // the first values, taken off the sums below
    double sa = 0.0, saa = 0.0;    // Σa, Σa² of a = d − d0
    double sb = 0.0, sbb = 0.0;    // of b = f − f0
    std::vector<double> recent_a;  // the last max_lag + 1 values of a, by index mod size
    std::vector<double> first_b;   // the first max_lag values of b
    std::vector<double> sab;       // Σ a[i] b[i + lag], lag 0 ... max_lag
  };
  void AddAxis(Axis* a, double d, double f);
  FidelityAxis FinishAxis(const Axis& a) const;
  double dt_;
  std::size_t max_lag_;  // max_delay / dt; fewer at Finish for a short run
  long long n_ = 0;
  std::array<Axis, 6> axes_;  // specific force x y z (less 1 g), angular velocity p q r
  Eigen::Vector3d one_g_;
};

}  // namespace stewart
