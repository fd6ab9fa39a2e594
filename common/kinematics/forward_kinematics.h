#pragma once

// Forward kinematics: the pose whose leg lengths equal the measured ones, by Newton-Raphson on
//   f(P) = L(P) − L_measured,   J(P)·ΔP = −f(P)
// warm-started from the previous pose. A 6-3 platform has several assembly modes; starting
// from the previous pose keeps the solver on the branch the platform is physically in.
// Failure is reported, never hidden: the caller gets the status, the iteration count and the
// residual, and must not use the pose unless the status is kOk.

#include <Eigen/Core>

#include "common/geometry/platform_geometry.h"
#include "common/kinematics/kinematics.h"
#include "common/math/types.h"

namespace stewart {

enum class FkStatus {
  kOk = 0,
  kInvalidInput,      // non-finite leg lengths or guess, or lengths outside the stroke
  kNotConverged,      // max_iterations reached with residual above tolerance
  kLeftWorkspace,     // an iterate left geometry.fk_domain
  kSingularJacobian,  // J(P) too badly conditioned to solve
};

const char* ToString(FkStatus status);

struct FkOptions {
  int max_iterations = 20;
  double tolerance = 1e-11;                      // max |L_i(P) − L_i measured| accepted (m)
  double min_pivot_ratio = kSingularPivotRatio;  // LU pivot ratio below which J is singular
  double stroke_margin = 0.05;  // measured lengths may exceed the stroke by this (m)
};

struct FkResult {
  FkStatus status = FkStatus::kInvalidInput;
  Vector6d pose = Vector6d::Zero();  // valid only when status == kOk
  int iterations = 0;
  double residual = 0.0;  // max |L_i(P) − L_i measured| at the returned iterate (m)
};

// When legs_at_solution is given and the status is kOk, it receives the inverse kinematics
// at the returned pose (so a caller needing J there does not recompute it).
//
// `near`, when given with a non-singular J (pivot ratio >= min_pivot_ratio), is the inverse
// kinematics and J's factors at a pose close to the guess: in a sensing loop, the previous
// sample's solution. The first iteration then steps with near's J (a chord step: J at the
// guess differs from it by the motion over one period, a 1e-4 relative change, so the step
// lands about as close as Newton's) and evaluates the guess's trigonometry from near's
// (EulerTrig::Near); when the chord step leaves the domain or does not reduce the residual,
// the solve restarts from the guess with Newton. Later iterations are Newton's, and the
// returned pose and legs_at_solution always come from a full inverse kinematics, so the
// solution is the same function of its pose whichever way it was reached. `near` may be the
// PoseKinematics whose legs are legs_at_solution.
FkResult SolveForwardKinematics(const PlatformGeometry& geometry, const Vector6d& leg_lengths,
                                const Vector6d& pose_guess, const FkOptions& options = {},
                                LegKinematics* legs_at_solution = nullptr,
                                const PoseKinematics* near = nullptr);

}  // namespace stewart
