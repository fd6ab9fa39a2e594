#pragma once

// What stands between the ideal plant of platform_plant.h and a controller on a real platform:
// actuators that deliver their force late and with a lag, and encoders that report the legs
// quantised and noisy. A small stateful object that a loop owns, one per platform; every
// effect is off by default, and an effect that is off is the identity, bit for bit.
//
// Per period k (period dt), the loop calls
//   legs_k   = effects.Sense(MeasureLegs(true state))            what the encoders report
//   Γ_k      = controller(legs_k, ...)
//   F_k      = effects.Actuate(ApplyLegForceLimits(Γ_k))        what the legs deliver
//   x_{k+1}  = StepPlantRk4(x_k, F_k, dt)                        F_k held over the period
//
// Actuate: transport delay, then first-order lag, per leg:
//   u_k = Γ_{k−N}  (N = delay_periods; Γ_j = `initial` of Reset for j < 0)
//   τ·Ḟ = u − F,   τ = 1 / (2π·actuator_bandwidth)
//   F_k = F_{k−1} + (1 − e^{−dt/τ})·(u_k − F_{k−1})              exact for u held over a period
// so a step of the command at call 0 gives F_k = 1 − e^{−(k+1−N)·dt/τ} for k >= N: the value
// of the continuous lag at the end of the period, which the plant then holds over the whole
// period (it leads the continuous response by up to one period; the usual zero-order-hold
// reading of a discretised lag). Delay first, then lag: the delay stands for the transport
// (bus, the drive's cycle) in front of the drive, the lag for the drive's own force loop, which
// acts on the command once it has arrived; both are linear and time-invariant, so the order
// changes nothing for finite commands, and with the delay in front the lag's state is what the
// drive's force really is at every period. bandwidth == 0 and N == 0: F_k = Γ_k exactly.
//
// Limits: the loop clamps the command (ApplyLegForceLimits) before Actuate, so the delay line
// and the lag see the clamped command, as a drive's force loop sees a reference its own limiter
// has already bounded (common/drive/drive_simulator.cc does the same). The lag's output is a
// convex combination of its initial state and past inputs, so it never exceeds the limit if
// `initial` does not. The saturation mask is the command's, not the delivered force's.
// Non-finite commands (a caller that does not clamp first) pass through unchanged, delayed like
// any command, for the caller's limiter to reject; they never enter the lag's state: the leg
// keeps its previous force state and outputs the non-finite value for that period.
//
// Sense, per leg i:
//   L_i ← round((L_i + σ_L·n) / q)·q      (q = encoder_resolution; no rounding when q = 0)
//   L̇_i ← L̇_i + σ_v·n                     (n: independent standard normal draws)
// Noise before quantisation: a digital encoder reports whole counts; the noise stands for what
// moves the reading before it is counted (vibration, sampling jitter, interpolation noise), so
// the reported length is always a multiple of q, within q/2 of the true length when σ_L = 0.
// The rate (a drive's velocity estimate) is not quantised. Draws come from one std::mt19937_64
// seeded with noise_seed, standard normal by std::normal_distribution: the six length draws
// (only when σ_L > 0), then the six rate draws (only when σ_v > 0), each period. The sequence
// is reproducible per seed with one standard library (the distribution's algorithm is the
// library's); Reset does not reseed it. All three zero: Sense returns its input unchanged.
//
// Sense and Actuate do not allocate (the delay line is allocated by the constructor).

#include <cstdint>
#include <random>
#include <vector>

#include "common/math/types.h"
#include "common/plant/platform_plant.h"

namespace stewart {

inline constexpr int kMaxDelayPeriods = 1000;

struct PlatformEffectsParams {
  double actuator_bandwidth = 0.0;  // Hz, first-order force lag; 0 = force-perfect
  int delay_periods = 0;            // transport delay (periods) between state and applied
                                    // command, 0..kMaxDelayPeriods
  double encoder_resolution = 0.0;  // m, leg-length quantisation step; 0 = exact
  double encoder_noise = 0.0;       // m, standard deviation of white length noise
  double encoder_rate_noise = 0.0;  // m/s, standard deviation of white leg-rate noise
  std::uint64_t noise_seed = 1;
};

// True when any effect is on (a non-zero bandwidth, delay, resolution or noise).
bool AnyEffect(const PlatformEffectsParams& params);

// Throws std::invalid_argument naming the bad value: bandwidth, resolution and noises finite
// and >= 0, delay_periods in [0, kMaxDelayPeriods].
void ValidatePlatformEffects(const PlatformEffectsParams& params);

class PlatformEffects {
 public:
  // dt: the period (s), finite and > 0. Validates params (std::invalid_argument). Starts as
  // after Reset(zero forces).
  PlatformEffects(const PlatformEffectsParams& params, double dt);

  // What the encoders report for the true legs (the equations above). Identity (the input
  // unchanged, bit for bit) when resolution and both noises are 0.
  LegMeasurement Sense(const LegMeasurement& exact);

  // The force the legs deliver over the next period for this period's command: delay line,
  // then the first-order lag (above). Identity when bandwidth == 0 and delay == 0.
  Vector6d Actuate(const Vector6d& commanded);

  // Fills the delay line with initial_force and sets the lag's state to it (a platform that
  // engages from rest holding its weight, say). Keeps the noise generator's state.
  void Reset(const Vector6d& initial_force = Vector6d::Zero());

  const PlatformEffectsParams& params() const { return params_; }
  double dt() const { return dt_; }

 private:
  PlatformEffectsParams params_;
  double dt_;
  double lag_gain_ = 1.0;  // 1 − e^{−dt/τ}; 1 with no lag
  bool sense_identity_ = true;
  std::vector<Vector6d> line_;  // ring buffer of the last delay_periods commands
  std::size_t head_ = 0;        // the oldest entry, the one Actuate returns next
  Vector6d force_ = Vector6d::Zero();
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace stewart
