#include "common/kinematics/forward_kinematics.h"

#include <cmath>

#include "common/kinematics/kinematics.h"
#include "common/math/lu6.h"

namespace stewart {

const char* ToString(FkStatus status) {
  switch (status) {
    case FkStatus::kOk:
      return "ok";
    case FkStatus::kInvalidInput:
      return "invalid input";
    case FkStatus::kNotConverged:
      return "not converged";
    case FkStatus::kLeftWorkspace:
      return "left the workspace";
    case FkStatus::kSingularJacobian:
      return "singular Jacobian";
  }
  return "unknown";
}

FkResult SolveForwardKinematics(const PlatformGeometry& geometry, const Vector6d& leg_lengths,
                                const Vector6d& pose_guess, const FkOptions& options,
                                LegKinematics* legs_at_solution) {
  FkResult result;
  result.pose = pose_guess;
  if (!leg_lengths.allFinite() || !pose_guess.allFinite() ||
      (leg_lengths.array() < geometry.leg_length_min - options.stroke_margin).any() ||
      (leg_lengths.array() > geometry.leg_length_max + options.stroke_margin).any() ||
      !geometry.fk_domain.Contains(pose_guess)) {
    result.status = FkStatus::kInvalidInput;
    return result;
  }
  LegKinematics local_legs;
  LegKinematics& legs = legs_at_solution != nullptr ? *legs_at_solution : local_legs;
  Vector6d pose = pose_guess;
  for (int it = 0;; ++it) {
    CalcLegKinematics(geometry, pose, &legs);
    const Vector6d f = legs.length - leg_lengths;
    result.iterations = it;
    result.residual = f.cwiseAbs().maxCoeff();
    if (result.residual <= options.tolerance) {
      result.pose = pose;
      result.status = FkStatus::kOk;
      return result;
    }
    if (it >= options.max_iterations || !std::isfinite(result.residual)) {
      result.status = FkStatus::kNotConverged;
      return result;
    }
    Lu6 lu;
    if (!(lu.Factor(CalcPoseJacobian(legs)) >= options.min_pivot_ratio)) {
      result.status = FkStatus::kSingularJacobian;
      return result;
    }
    pose -= lu.Solve(f);
    if (!geometry.fk_domain.Contains(pose)) {
      result.status = FkStatus::kLeftWorkspace;
      return result;
    }
  }
}

}  // namespace stewart
