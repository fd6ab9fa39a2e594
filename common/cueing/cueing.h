#pragma once

// Motion cueing from pose demands (the blends are in common/trajectory/blend.h). Pure
// functions and caller-owned state; the stewart-cueing service runs them once per platform state.

#include "common/geometry/platform_geometry.h"
#include "common/trajectory/blend.h"

namespace stewart {

// Turns jittery, possibly out-of-envelope pose demands (30-1000 Hz) into a smooth reference at
// the control rate, per axis: the demand is clamped to the envelope shrunk by
// `envelope_margin` (ClampDemand), then followed by a jerk-limited second-order follower. It
// promises, on every step and whatever the demands do:
//   |P̈_d| ≤ max_acceleration, |Ṗ_d| ≤ max_velocity, P_d inside the shrunk envelope,
//   |ΔP̈_d|/dt ≤ max_jerk, and P_d, Ṗ_d, P̈_d consistent: each step integrates a constant jerk
//   j exactly (P̈' = P̈ + j·dt, Ṗ' = Ṗ + P̈·dt + j·dt²/2, P' = P + Ṗ·dt + P̈·dt²/2 + j·dt³/6).
// The law: the acceleration follows a critically damped demand a* = ω²(P_t − P) − 2ωṖ
// (ω = bandwidth), clamped to ±max_acceleration and to the velocity governor
// ±sqrt(2·max_jerk·(max_velocity ∓ Ṗ)) (from which the acceleration can still be ramped to zero
// before the velocity limit), as fast as the jerk limit allows. Each candidate step is checked
// for recoverability: from the state it leads to, the jerk-limited braking policy
// (CalcBrakingJerk) must bring the axis to rest within the velocity limit and the shrunk
// envelope, simulated with the same steps; otherwise the braking policy's own jerk is taken,
// which keeps the axis recoverable (the rest of that simulation is what follows from it). A
// guard that clamps velocity or position (`limit_overrides`, never seen in the property tests)
// stands behind it. The follower steps at the fixed period `dt`: call it once per period.
struct DemandFollowerParams {
  PoseBounds envelope;
  double envelope_margin = 0.005;
  double bandwidth = 6.0;  // rad/s
  double dt = 0.001;       // s, the step
  Vector6d max_velocity = Vector6d::Constant(0.5);
  Vector6d max_acceleration = Vector6d::Constant(4.0);
  Vector6d max_jerk = Vector6d::Constant(40.0);
};

// Throws std::invalid_argument naming the bad value.
void ValidateDemandFollowerParams(const DemandFollowerParams& params);

struct DemandFollowerState {
  PoseReference output;                // the last reference produced
  Vector6d target = Vector6d::Zero();  // the clamped demand being followed
  long long braking_steps = 0;         // steps on which the braking policy was taken
  long long limit_overrides = 0;       // steps on which the guard clamped (never expected)
};

// Clamps a demand into the shrunk envelope (non-finite entries keep the previous target).
Vector6d ClampDemand(const DemandFollowerParams& params, const Vector6d& demand,
                     const Vector6d& previous_target);

// The braking policy of one axis: the jerk (within ±max_jerk) that brings velocity and
// acceleration to zero fastest with |a| ≤ max_acceleration, from velocity v and acceleration a.
double CalcBrakingJerk(double v, double a, double max_acceleration, double max_jerk, double dt);

// One axis of the follower, for its recoverability check (exposed for the tests).
struct AxisLimits {
  double lo, hi, v_max, a_max, j_max, dt;  // shrunk envelope, limits, step
};
struct AxisState {
  double x, v, a;
};
// Whether the braking policy, simulated step by step from s, brings the axis to rest within
// the limits.
bool SimulatedRecoverable(AxisState s, const AxisLimits& limits);
// A closed-form sufficient condition for it (no simulation; cueing.cc derives it).
bool SurelyRecoverable(const AxisState& s, const AxisLimits& limits);
// SurelyRecoverable || SimulatedRecoverable: what the follower checks each step.
bool Recoverable(const AxisState& s, const AxisLimits& limits);

// Advances the follower by params.dt toward state->target; returns the new reference.
const PoseReference& StepDemandFollower(const DemandFollowerParams& params,
                                        DemandFollowerState* state);

}  // namespace stewart
