#pragma once

// Motion cueing from pose demands, and the blends used by the mode machine. Pure functions
// and caller-owned state; the stewart-cueing service runs them once per platform state.

#include "common/geometry/platform_geometry.h"
#include "common/trajectory/reference.h"

namespace stewart {

// Quintic smoothstep σ(u) = 10u³ − 15u⁴ + 6u⁵ on [0, 1] with its first two derivatives in u;
// σ', σ'' vanish at both ends, so a blend starts and ends with continuous acceleration.
struct Smoothstep {
  double value, d1, d2;
};
Smoothstep CalcSmoothstep(double u);

// from + σ(u)·(to − from) with u = (t − t0)/duration, derivatives by the chain rule (both
// references may move). u is clamped to [0, 1].
PoseReference BlendReferences(const PoseReference& from, const PoseReference& to, double t,
                              double t0, double duration);

// A still reference at `pose`.
PoseReference StillReference(const Vector6d& pose);

// Turns jittery, possibly out-of-envelope pose demands (30-100 Hz) into a smooth reference at
// the control rate: the demand is clamped to the envelope shrunk by `envelope_margin`, then
// followed by a critically damped second-order filter (natural frequency `bandwidth`) whose
// velocity and acceleration are limited per axis. The output is integrated from the limited
// acceleration, so P_d, Ṗ_d, P̈_d are consistent; a final clamp keeps P_d inside the shrunk
// envelope. With no new demand the last one is held.
struct DemandFollowerParams {
  PoseBounds envelope;
  double envelope_margin = 0.005;
  double bandwidth = 6.0;  // rad/s
  Vector6d max_velocity = Vector6d::Constant(0.5);
  Vector6d max_acceleration = Vector6d::Constant(4.0);
};

struct DemandFollowerState {
  PoseReference output;                // the last reference produced
  Vector6d target = Vector6d::Zero();  // the clamped demand being followed
};

// Clamps a demand into the shrunk envelope (non-finite entries keep the previous target).
Vector6d ClampDemand(const DemandFollowerParams& params, const Vector6d& demand,
                     const Vector6d& previous_target);

// Advances the follower by dt toward state->target; returns the new reference.
const PoseReference& StepDemandFollower(const DemandFollowerParams& params, double dt,
                                        DemandFollowerState* state);

}  // namespace stewart
