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

namespace {

// The chord step from the guess with near's factors: the pose it reaches, with `legs` the full
// inverse kinematics there, or false (legs then undefined) when it left the domain, did not
// reduce the residual, or the guess already solves (which the Newton loop then confirms).
bool ChordStep(const PlatformGeometry& geometry, const Vector6d& leg_lengths, const Vector6d& guess,
               const FkOptions& options, const PoseKinematics& near, LegKinematics* legs,
               Vector6d* pose) {
  const EulerTrig near_trig = near.legs.trig;  // legs may be near.legs
  CalcLegKinematics(geometry, guess, near_trig, legs);
  const Vector6d f = legs->length - leg_lengths;
  const double residual = f.cwiseAbs().maxCoeff();
  if (!(residual > options.tolerance) || !std::isfinite(residual)) return false;
  *pose = guess - near.lu_J.Solve(f);
  if (!geometry.fk_domain.Contains(*pose)) return false;
  CalcLegKinematics(geometry, *pose, legs);
  return (legs->length - leg_lengths).cwiseAbs().maxCoeff() < residual;
}

}  // namespace

FkResult SolveForwardKinematics(const PlatformGeometry& geometry, const Vector6d& leg_lengths,
                                const Vector6d& pose_guess, const FkOptions& options,
                                LegKinematics* legs_at_solution, const PoseKinematics* near) {
  FkResult result;
  result.pose = pose_guess;
  if (!AllFinite(leg_lengths) || !AllFinite(pose_guess) ||
      (leg_lengths.array() < geometry.leg_length_min - options.stroke_margin).any() ||
      (leg_lengths.array() > geometry.leg_length_max + options.stroke_margin).any() ||
      !geometry.fk_domain.Contains(pose_guess)) {
    result.status = FkStatus::kInvalidInput;
    return result;
  }
  LegKinematics local_legs;
  LegKinematics& legs = legs_at_solution != nullptr ? *legs_at_solution : local_legs;
  Vector6d pose = pose_guess;
  int first = 0;  // the first Newton iteration: 1 after a chord step
  if (near != nullptr && near->pivot_ratio >= options.min_pivot_ratio &&
      ChordStep(geometry, leg_lengths, pose_guess, options, *near, &legs, &pose)) {
    first = 1;
  } else {
    pose = pose_guess;
    CalcLegKinematics(geometry, pose, &legs);
  }
  for (int it = first;; ++it) {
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
    CalcLegKinematics(geometry, pose, &legs);
  }
}

}  // namespace stewart
