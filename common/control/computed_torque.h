#pragma once

// The computed-torque step every task-space law shares (private to common/control):
//   validate the inputs, e = P − P_d, ė = Ṗ − Ṗ_d, s = sliding(e, ė), J(P) factored,
//   a = demand(e, ė, s), Γ = J⁻ᵀ·[M̂·a + Ĉ·Ṗ + Ĝ], clamped to ±leg_force_limit.
// Nothing non-finite leaves: bad inputs, a singular J or a non-finite Γ give zero forces and
// a status.

#include <cmath>
#include <cstdint>

#include "common/control/sliding_mode_controller.h"
#include "common/kinematics/kinematics.h"
#include "common/math/lu6.h"

namespace stewart::internal {

// The paper's surface s = Λ·e + ė (eq. 11), as CalcComputedTorque's `sliding`.
struct PaperSurface {
  const SmcGains& gains;
  Vector6d operator()(const Vector6d& e, const Vector6d& e_dot) const {
    return gains.lambda.cwiseProduct(e) + e_dot;
  }
};

// at_pose: the inverse kinematics and LU of J at in.pose when the caller has them (the
// sensing just computed both); nullptr: computed here. Either way the same numbers.
template <typename Sliding, typename Demand>
SmcOutput CalcComputedTorque(const ControllerModel& model, const SmcInput& in,
                             const PoseKinematics* at_pose, Sliding&& sliding, Demand&& demand) {
  SmcOutput out;
  if (!AllFinite(in.pose) || !AllFinite(in.pose_dot) || !AllFinite(in.pose_ref) ||
      !AllFinite(in.pose_dot_ref) || !AllFinite(in.pose_ddot_ref)) {
    out.status = SmcStatus::kNonFiniteInput;
    return out;
  }
  out.error = in.pose - in.pose_ref;
  const Vector6d e_dot = in.pose_dot - in.pose_dot_ref;
  out.sliding = sliding(out.error, e_dot);

  PoseKinematics computed;
  if (at_pose == nullptr) {
    CalcPoseKinematics(model.geometry, in.pose, &computed);
    at_pose = &computed;
  }
  if (!(at_pose->pivot_ratio >= kSingularPivotRatio)) {
    out.status = SmcStatus::kSingularJacobian;
    return out;
  }

  const Vector6d acc_cmd = demand(out.error, e_dot, out.sliding);
  // M̂·acc_cmd + Ĉ·Ṗ + Ĝ, then Γ = J⁻ᵀ·(that).
  const Vector6d wrench =
      CalcInverseDynamics(model.nominal, at_pose->legs.trig, in.pose_dot, acc_cmd);
  const Vector6d forces = at_pose->lu_J.SolveTransposed(wrench);
  if (!AllFinite(forces)) {
    out.status = SmcStatus::kNonFiniteOutput;
    return out;
  }
  const double limit = model.gains.leg_force_limit;
  for (int i = 0; i < kNumLegs; ++i) {
    if (std::abs(forces[i]) > limit) {
      out.leg_forces[i] = std::copysign(limit, forces[i]);
      out.saturated_mask = static_cast<std::uint8_t>(out.saturated_mask | (1u << i));
    } else {
      out.leg_forces[i] = forces[i];
    }
  }
  return out;
}

// The paper's law (CalcSlidingModeControl) with at_pose as above.
SmcOutput CalcSlidingModeControlAt(const ControllerModel& model, const SmcInput& in,
                                   const PoseKinematics* at_pose);

}  // namespace stewart::internal
