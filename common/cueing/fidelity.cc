#include "common/cueing/fidelity.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "common/math/rotation.h"

namespace stewart {
namespace {

// A correlation of sums of squares at the level of rounding is no correlation: the series
// does not vary.
constexpr double kNoVariance = 1e-12;

}  // namespace

FeltMotionStream::FeltMotionStream(double dt, const Eigen::Vector3d& pilot_P, double gravity,
                                   Out out)
    : dt_(dt), gravity_(gravity), pilot_P_(pilot_P), out_(std::move(out)) {}

void FeltMotionStream::Add(const Vector6d& pose) {
  const auto slot = static_cast<std::size_t>(n_ % 3);
  pose_[slot] = pose;
  pilot_[slot] = PositionOf(pose) + CalcRotation(AnglesOf(pose)) * pilot_P_;
  ++n_;
  if (n_ < 3) return;
  const long long k = n_ - 2;  // the middle of the last three
  Differences(k);
  if (k == 1) Emit(0);  // one-sided at the start
  Emit(k);
}

void FeltMotionStream::Finish() {
  if (n_ < 3) throw std::invalid_argument("CalcFeltMotion needs at least three poses");
  Emit(n_ - 1);  // one-sided at the end: the differences centred on n − 2
}

void FeltMotionStream::Differences(long long k) {
  acc_ = (Pilot(k + 1) - 2.0 * Pilot(k) + Pilot(k - 1)) / (dt_ * dt_);
  rpy_dot_ = (AnglesOf(Pose(k + 1)) - AnglesOf(Pose(k - 1))) / (2.0 * dt_);
}

void FeltMotionStream::Emit(long long i) {
  const Eigen::Vector3d flip(1.0, -1.0, -1.0);
  const EulerTrig trig = EulerTrig::Of(AnglesOf(Pose(i)));
  const Eigen::Matrix3d r = CalcRotation(trig);
  const Eigen::Vector3d f_P = r.transpose() * (acc_ - Eigen::Vector3d(0.0, 0.0, -gravity_));
  const Eigen::Vector3d w_P = CalcEulerRateToBodyOmega(trig) * rpy_dot_;
  VehicleMotionSample felt;
  felt.specific_force = f_P.cwiseProduct(flip);
  felt.angular_velocity = w_P.cwiseProduct(flip);
  out_(felt);
}

std::vector<VehicleMotionSample> CalcFeltMotion(const std::vector<Vector6d>& poses, double dt,
                                                const Eigen::Vector3d& pilot_P, double gravity) {
  if (poses.size() < 3) throw std::invalid_argument("CalcFeltMotion needs at least three poses");
  std::vector<VehicleMotionSample> out;
  out.reserve(poses.size());
  FeltMotionStream stream(dt, pilot_P, gravity,
                          [&out](const VehicleMotionSample& f) { out.push_back(f); });
  for (const Vector6d& pose : poses) stream.Add(pose);
  stream.Finish();
  return out;
}

CueComparer::CueComparer(double dt, const FidelityParams& p)
    : dt_(dt), max_lag_(static_cast<std::size_t>(p.max_delay / dt)), one_g_(0.0, 0.0, -p.gravity) {
  for (std::size_t k = 0; k < axes_.size(); ++k) {
    Axis& a = axes_[k];
    a.threshold = k < 3 ? p.force_threshold : p.rate_threshold;
    a.recent_a.assign(max_lag_ + 1, 0.0);
    a.first_b.reserve(max_lag_);
    a.sab.assign(max_lag_ + 1, 0.0);
  }
}

void CueComparer::Add(const VehicleMotionSample& demanded, const VehicleMotionSample& felt) {
  for (int axis = 0; axis < 3; ++axis) {
    const auto k = static_cast<std::size_t>(axis);
    AddAxis(&axes_[k], demanded.specific_force[axis] - one_g_[axis],
            felt.specific_force[axis] - one_g_[axis]);
    AddAxis(&axes_[k + 3], demanded.angular_velocity[axis], felt.angular_velocity[axis]);
  }
  ++n_;
}

void CueComparer::AddAxis(Axis* a, double d, double f) {
  a->sd += d * d;
  a->sf += f * f;
  a->se += (f - d) * (f - d);
  const bool opposite =
      std::abs(d) > a->threshold && std::abs(f) > a->threshold && (d > 0) != (f > 0);
  if (opposite) {
    ++a->false_cue_samples;
    if (!a->in_false) ++a->false_cues;
  }
  a->in_false = opposite;
  if (n_ == 0) {
    a->d0 = d;
    a->f0 = f;
  }
  const double av = d - a->d0, bv = f - a->f0;
  a->sa += av;
  a->saa += av * av;
  a->sb += bv;
  a->sbb += bv * bv;
  const std::size_t ring = max_lag_ + 1;
  const auto j = static_cast<std::size_t>(n_);
  const std::size_t at = j % ring;
  a->recent_a[at] = av;
  if (a->first_b.size() < max_lag_) a->first_b.push_back(bv);
  // Σ a[j − lag] b[j] for every lag the run has reached: the ring from `at` down, then from its
  // top.
  const std::size_t lags = std::min(j, max_lag_);
  for (std::size_t lag = 0; lag <= std::min(lags, at); ++lag) {
    a->sab[lag] += a->recent_a[at - lag] * bv;
  }
  for (std::size_t lag = at + 1; lag <= lags; ++lag) {
    a->sab[lag] += a->recent_a[at + ring - lag] * bv;
  }
}

FidelityAxis CueComparer::FinishAxis(const Axis& a) const {
  FidelityAxis out;
  const auto n = static_cast<double>(n_);
  out.demanded_rms = std::sqrt(a.sd / n);
  out.felt_rms = std::sqrt(a.sf / n);
  out.rms_error = std::sqrt(a.se / n);
  out.false_cue_samples = a.false_cue_samples;
  out.false_cues = a.false_cues;
  // Pearson's correlation of a[0, n − lag) with b[lag, n): the totals less a's last `lag`
  // values and b's first `lag`.
  const auto count = static_cast<std::size_t>(n_);
  const std::size_t max_lag = std::min(count / 2, max_lag_), ring = max_lag_ + 1;
  double tail_a = 0, tail_aa = 0, head_b = 0, head_bb = 0;
  for (std::size_t lag = 0; lag <= max_lag; ++lag) {
    if (lag > 0) {
      const double x = a.recent_a[(count - lag) % ring], y = a.first_b[lag - 1];
      tail_a += x;
      tail_aa += x * x;
      head_b += y;
      head_bb += y * y;
    }
    const std::size_t m = count - lag;
    double c = 0.0;
    if (m >= 2) {
      const auto mm = static_cast<double>(m);
      const double s_a = a.sa - tail_a, s_aa = a.saa - tail_aa;
      const double s_b = a.sb - head_b, s_bb = a.sbb - head_bb;
      const double var_a = s_aa - s_a * s_a / mm, var_b = s_bb - s_b * s_b / mm;
      if (var_a > kNoVariance * s_aa && var_b > kNoVariance * s_bb) {
        c = std::clamp((a.sab[lag] - s_a * s_b / mm) / std::sqrt(var_a * var_b), -1.0, 1.0);
      }
    }
    if (lag == 0) {
      out.correlation = out.best_correlation = c;
    } else if (c > out.best_correlation) {
      out.best_correlation = c;
      out.delay = static_cast<double>(lag) * dt_;
    }
  }
  return out;
}

FidelityReport CueComparer::Finish() const {
  if (n_ < 2)
    throw std::invalid_argument("CompareCues needs two equally long series of >= 2 samples");
  FidelityReport r;
  r.samples = n_;
  for (std::size_t k = 0; k < 3; ++k) {
    r.specific_force[k] = FinishAxis(axes_[k]);
    r.angular_velocity[k] = FinishAxis(axes_[k + 3]);
  }
  return r;
}

FidelityReport CompareCues(const std::vector<VehicleMotionSample>& demanded,
                           const std::vector<VehicleMotionSample>& felt, double dt,
                           const FidelityParams& p) {
  if (demanded.size() != felt.size() || demanded.size() < 2) {
    throw std::invalid_argument("CompareCues needs two equally long series of >= 2 samples");
  }
  CueComparer comparer(dt, p);
  for (std::size_t i = 0; i < demanded.size(); ++i) comparer.Add(demanded[i], felt[i]);
  return comparer.Finish();
}

}  // namespace stewart
