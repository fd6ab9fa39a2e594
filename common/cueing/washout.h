#pragma once

// Classical washout (Reid & Nahon, 1985) with tilt coordination: turns the aircraft's specific
// force and angular velocity at the pilot's reference point into a platform reference that
// the platform can follow inside its envelope. Pure: caller-owned state, no I/O, no clocks.
//
// Frames and signs. Input in the aircraft body axes flight simulators use: x forward, y right,
// z down; specific force f = a − g (m/s²), so straight-and-level flight is f = [0 0 −g];
// angular velocity [p q r] (rad/s). The platform frame has x forward, y left, z up, so the
// input is mapped by S = diag(1, −1, −1): f_P = S·f, ω_P = S·ω (roll keeps its sign, pitch
// and yaw change theirs: nose-up is a negative platform pitch).
//
// Channels, per axis, discretised exactly (zero-order hold, matrix exponential) at the step:
//   translational: Δf = K_t·(f_P − [0 0 g]) limited to ±f_max, then the third-order high-pass
//     s³ / ((s² + 2ζω_n s + ω_n²)(s + ω_b)) and a double integration, realised as the proper
//     filter s / ((s² + 2ζω_n s + ω_n²)(s + ω_b)) from Δf to position: no pure integrator, so
//     no drift, and a sustained Δf step returns the platform to neutral;
//   tilt coordination: surge and sway Δf low-passed (second order, ω_lp, ζ_lp) and turned into
//     the tilt that makes gravity supply them, pitch = −asin(f_x/g), roll = asin(f_y/g) (in
//     platform axes), limited to ±tilt_max and rate-limited to tilt_rate_max (below the
//     ≈ 3 °/s rotation threshold, so the pilot feels the force, not the rotation);
//   rotational: K_r·ω_P limited, high-passed (second order, ω_r, ζ_r) and integrated, realised
//     as s / (s² + 2ζ_r ω_r s + ω_r²): angles that return to neutral. Body rates are taken as
//     Euler-angle rates (exact at neutral; the error is second order in the angles).
// The sum neutral + [position; tilt + rotation] is clamped into the envelope shrunk by a
// margin (an axis at its limit has its rate and acceleration zeroed).

#include <Eigen/Core>

#include "common/geometry/platform_geometry.h"
#include "common/trajectory/reference.h"

namespace stewart {

struct WashoutParams {
  double gravity = kStandardGravity;  // m/s²
  // Translational channel (x y z of the platform frame).
  Eigen::Vector3d translational_gain{0.5, 0.5, 0.5};
  Eigen::Vector3d specific_force_limit{6.0, 6.0, 6.0};  // m/s², after the gain
  Eigen::Vector3d hp_frequency{2.5, 2.5, 4.0};          // rad/s, ω_n
  Eigen::Vector3d hp_damping{1.0, 1.0, 1.0};            // ζ
  Eigen::Vector3d hp_break{0.25, 0.25, 0.5};            // rad/s, ω_b
  // Tilt coordination (surge -> pitch, sway -> roll).
  double tilt_lp_frequency = 5.0;  // rad/s
  double tilt_lp_damping = 1.0;
  double tilt_max = 0.26;                                 // rad (≈ 15°)
  double tilt_rate_max = 3.0 * 3.14159265358979 / 180.0;  // rad/s
  // Rotational channel (roll pitch yaw).
  Eigen::Vector3d rotational_gain{0.5, 0.5, 0.5};
  Eigen::Vector3d angular_rate_limit{1.0, 1.0, 1.0};  // rad/s, after the gain
  Eigen::Vector3d rot_hp_frequency{1.0, 1.0, 1.0};    // rad/s
  Eigen::Vector3d rot_hp_damping{1.0, 1.0, 1.0};
  // Output.
  Vector6d neutral_pose = Vector6d::Zero();
  PoseBounds envelope{Vector6d::Constant(-1e9), Vector6d::Constant(1e9)};
  double envelope_margin = 0.005;
};

// Throws std::invalid_argument naming the first bad parameter (non-positive frequency, ...).
void ValidateWashoutParams(const WashoutParams& params);

// A per-axis linear filter x' = A·x + B·u, discretised once for a fixed step.
template <int N>
struct DiscreteFilter {
  Eigen::Matrix<double, N, N> ad = Eigen::Matrix<double, N, N>::Identity();
  Eigen::Matrix<double, N, 1> bd = Eigen::Matrix<double, N, 1>::Zero();
  Eigen::Matrix<double, N, 1> x = Eigen::Matrix<double, N, 1>::Zero();
};

struct WashoutState {
  double dt = 0.0;
  std::array<DiscreteFilter<3>, 3> translational;       // z, z', z'': position = z'
  std::array<Eigen::Vector3d, 3> translational_poly;    // d0 d1 d2 of each axis
  std::array<DiscreteFilter<2>, 2> tilt_lp;             // y, y'
  std::array<DiscreteFilter<2>, 3> rotational;          // z, z': angle = z'
  std::array<Eigen::Vector2d, 3> rotational_poly;       // ω², 2ζω
  Eigen::Vector2d tilt = Eigen::Vector2d::Zero();       // roll, pitch of tilt coordination
  Eigen::Vector2d tilt_rate = Eigen::Vector2d::Zero();  // rad/s, last step
  long long steps = 0;
  long long envelope_clamps = 0;  // steps with at least one axis at the envelope
  long long tilt_rate_limited = 0;
};

// Discretises the filters for step dt (s) and zeroes their state: the platform at neutral.
WashoutState MakeWashoutState(const WashoutParams& params, double dt);

// The aircraft's motion in its body axes (x forward, y right, z down).
struct VehicleMotionSample {
  Eigen::Vector3d specific_force{0.0, 0.0, -kStandardGravity};  // m/s², f = a − g
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();   // rad/s, p q r
};

// One step of dt (the one MakeWashoutState was given) with the input held over it; returns
// the platform reference at the end of the step. Non-finite inputs count as level flight.
PoseReference StepWashout(const WashoutParams& params, const VehicleMotionSample& input,
                          WashoutState* state);

}  // namespace stewart
