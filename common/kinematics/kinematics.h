#pragma once

// Inverse kinematics and the leg Jacobian of a Gough-Stewart platform (paper eqs. 2-3).
//
//   leg vector   l_i = p_BoPo_B + R_BP·p_PoPi_P − p_BoBi_B          (eq. 2)
//   length       L_i = ‖l_i‖,   unit vector n_i = l_i / L_i (from base joint to platform joint)
//   twist map    L̇_i = n_iᵀ·v + ((R_BP·p_PoPi_P) × n_i)ᵀ·w_BP_B      row i of J_ω (paper's J)
//   pose map     L̇ = J·Ṗ,   J = J_ω·diag(I₃, T(Θ))                   (departs from eq. 3)
//
// The paper's J multiplies the twist [v; ω], not Ṗ = [v; Θ̇]; using it with Euler-angle rates is
// wrong as soon as the angles leave zero. The project always uses J with respect to P.

#include <array>

#include <Eigen/Core>

#include "common/geometry/platform_geometry.h"
#include "common/math/lu6.h"
#include "common/math/rotation.h"
#include "common/math/types.h"

namespace stewart {

// Scratch/result of the inverse kinematics at one pose (no heap allocation).
struct LegKinematics {
  EulerTrig trig;  // sin/cos of Θ
  Eigen::Matrix3d R_BP;
  Eigen::Matrix3d T;    // Euler-rate to base angular velocity
  LegVectors p_PoPi_B;  // row i: R_BP·p_PoPi_P of leg i (m)
  LegVectors n_B;       // row i: unit vector of leg i, base to platform
  Vector6d length;      // L_i (m)
};

// Inverse kinematics (eq. 2) at pose P.
void CalcLegKinematics(const PlatformGeometry& geometry, const Vector6d& pose, LegKinematics* legs);
// The same at a pose close to one whose sines and cosines are known (EulerTrig::Near: a third
// of the trigonometry's cost, within a few ulp): the RK4 stages about their step's start, and
// forward kinematics' first evaluation about the previous solution. `near` may be legs->trig.
void CalcLegKinematics(const PlatformGeometry& geometry, const Vector6d& pose,
                       const EulerTrig& near, LegKinematics* legs);

// J_ω: rows [n_iᵀ, ((R·p_i) × n_i)ᵀ], maps the twist [v; w_BP_B] to L̇.
Matrix6d CalcTwistJacobian(const LegKinematics& legs);

// J = J_ω·diag(I₃, T(Θ)): maps Ṗ to L̇ exactly.
Matrix6d CalcPoseJacobian(const LegKinematics& legs);

// Σ Γ_i·n_i and Σ (R·p_i) × Γ_i·n_i: the wrench [f_B; τ_B] (N, N·m about Po, in B) that leg
// forces Γ exert on the platform; J_ωᵀ·Γ without forming J_ω.
Vector6d CalcLegWrench(const LegKinematics& legs, const Vector6d& leg_forces);

// J counts as singular when the pivot ratio min|U_kk|/max|U_kk| of its LU (Lu6) is below this.
// A cheap indicator used instead of a condition-number estimate on hot paths.
inline constexpr double kSingularPivotRatio = 1e-9;

// The inverse kinematics at a pose with the LU factors of J there: what the sensing (Ṗ from
// L̇) and every control law (Γ = J⁻ᵀ·wrench) need, computed once when both run in one
// process (stewart-sim), or by each where they do not; the same numbers either way.
struct PoseKinematics {
  LegKinematics legs;
  Lu6 lu_J;                  // P·J = L·U
  double pivot_ratio = 0.0;  // lu_J's: J is singular below kSingularPivotRatio
};

// IK at pose, then J factored.
void CalcPoseKinematics(const PlatformGeometry& geometry, const Vector6d& pose,
                        PoseKinematics* kinematics);
// J factored from kinematics->legs, already computed at the pose.
void FactorPoseJacobian(PoseKinematics* kinematics);

// Convenience: leg lengths at pose P.
Vector6d CalcLegLengths(const PlatformGeometry& geometry, const Vector6d& pose);

// Checks ValidateGeometry and that the Jacobian is well conditioned at the neutral pose.
// Throws std::invalid_argument naming the problem.
void ValidatePlatformKinematics(const PlatformGeometry& geometry);

}  // namespace stewart
