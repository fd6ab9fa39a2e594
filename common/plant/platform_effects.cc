#include "common/plant/platform_effects.h"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace stewart {
namespace {

[[noreturn]] void Fail(const std::ostringstream& os) {
  throw std::invalid_argument("platform effects: " + os.str());
}

void RequireNonNegative(double value, const char* name, const char* unit) {
  if (std::isfinite(value) && value >= 0.0) return;
  std::ostringstream os;
  os << name << " = " << value << ' ' << unit << " must be finite and >= 0 (0: off)";
  Fail(os);
}

}  // namespace

bool AnyEffect(const PlatformEffectsParams& p) {
  return p.actuator_bandwidth != 0.0 || p.delay_periods != 0 || p.encoder_resolution != 0.0 ||
         p.encoder_noise != 0.0 || p.encoder_rate_noise != 0.0;
}

void ValidatePlatformEffects(const PlatformEffectsParams& p) {
  RequireNonNegative(p.actuator_bandwidth, "actuator_bandwidth", "Hz");
  if (p.delay_periods < 0 || p.delay_periods > kMaxDelayPeriods) {
    std::ostringstream os;
    os << "delay_periods = " << p.delay_periods << " must be in [0, " << kMaxDelayPeriods << "]";
    Fail(os);
  }
  RequireNonNegative(p.encoder_resolution, "encoder_resolution", "m");
  RequireNonNegative(p.encoder_noise, "encoder_noise", "m");
  RequireNonNegative(p.encoder_rate_noise, "encoder_rate_noise", "m/s");
}

PlatformEffects::PlatformEffects(const PlatformEffectsParams& params, double dt)
    : params_(params), dt_(dt), rng_(params.noise_seed) {
  ValidatePlatformEffects(params_);
  if (!(std::isfinite(dt) && dt > 0.0)) {
    std::ostringstream os;
    os << "dt = " << dt << " s must be finite and > 0";
    Fail(os);
  }
  // 1 − e^{−dt/τ} with dt/τ = 2π·bandwidth·dt; expm1 keeps it accurate for small dt/τ.
  if (params_.actuator_bandwidth > 0.0) {
    lag_gain_ = -std::expm1(-2.0 * std::numbers::pi * params_.actuator_bandwidth * dt_);
  }
  sense_identity_ = params_.encoder_resolution == 0.0 && params_.encoder_noise == 0.0 &&
                    params_.encoder_rate_noise == 0.0;
  line_.resize(static_cast<std::size_t>(params_.delay_periods));
  Reset(Vector6d::Zero());
}

void PlatformEffects::Reset(const Vector6d& initial_force) {
  for (Vector6d& entry : line_) entry = initial_force;
  head_ = 0;
  force_ = initial_force;
}

LegMeasurement PlatformEffects::Sense(const LegMeasurement& exact) {
  if (sense_identity_) return exact;
  LegMeasurement m = exact;
  if (params_.encoder_noise > 0.0) {
    for (int i = 0; i < kNumLegs; ++i) m.length[i] += params_.encoder_noise * normal_(rng_);
  }
  if (params_.encoder_rate_noise > 0.0) {
    for (int i = 0; i < kNumLegs; ++i) m.rate[i] += params_.encoder_rate_noise * normal_(rng_);
  }
  const double q = params_.encoder_resolution;
  if (q > 0.0) {
    for (int i = 0; i < kNumLegs; ++i) m.length[i] = std::round(m.length[i] / q) * q;
  }
  return m;
}

Vector6d PlatformEffects::Actuate(const Vector6d& commanded) {
  Vector6d u = commanded;
  if (!line_.empty()) {
    u = line_[head_];
    line_[head_] = commanded;
    if (++head_ == line_.size()) head_ = 0;
  }
  if (params_.actuator_bandwidth == 0.0) return u;
  Vector6d out;
  for (int i = 0; i < kNumLegs; ++i) {
    if (!std::isfinite(u[i])) {
      out[i] = u[i];  // for the caller's limiter; the lag keeps its state
      continue;
    }
    force_[i] += lag_gain_ * (u[i] - force_[i]);
    out[i] = force_[i];
  }
  return out;
}

}  // namespace stewart
