#pragma once

// Task-space inverse-dynamics model of the platform with massless legs (paper eq. 5):
//
//   M(P)·P̈ + C(P,Ṗ)·Ṗ + G(P) = Jᵀ·Γ + Q_ext
//
//   M = diag(m·I₃,  Eᵀ·I_P·E)
//   C = diag(0₃,    Eᵀ·I_P·Ė − Eᵀ·[(I_P·ω_b)×]·E),   ω_b = w_BP_P = E·Θ̇
//   G = [0 0 m·g 0 0 0]ᵀ
//   Γ = the six leg forces (N), positive pushes the platform away from the base
//   Q_ext = [f_B; Tᵀ·τ_B], an external wrench (force f_B and torque τ_B about Po, in B)
//
// Derivation (docs/model.md): the rotational part is Euler's equation I_P·ω̇_b + ω_b × I_P·ω_b
// = τ_b with ω_b = E·Θ̇ and ω̇_b = E·Θ̈ + Ė·Θ̇, premultiplied by Eᵀ, which maps a body torque to
// the generalised force conjugate to Θ̇ (Eᵀτ_b = Tᵀτ_B). With this C, Ṁ − 2C =
// (ĖᵀI_bE − EᵀI_bĖ) + 2Eᵀ[(I_bω_b)×]E is skew-symmetric (paper's property 2). The paper's M44
// repeats I_x and its C is garbled; this model replaces both (docs/model.md lists the points).

#include <Eigen/Core>

#include "common/math/rotation.h"
#include "common/math/types.h"

namespace stewart {

// Rigid-body parameters of the moving platform (and its payload).
struct RigidBodyInertia {
  double mass = 200.0;                          // kg (Table I)
  Eigen::Vector3d inertia_P{30.0, 30.0, 60.0};  // Ixx Iyy Izz about Po, in P (kg·m²)
  double gravity = kPaperGravity;               // m/s², acts along −z of B
};

struct TaskSpaceDynamics {
  Matrix6d M;
  Matrix6d C;
  Vector6d G;
};

// M(P), C(P,Ṗ), G(P) at the given pose and pose rate.
void CalcTaskSpaceDynamics(const RigidBodyInertia& inertia, const Vector6d& pose,
                           const Vector6d& pose_dot, TaskSpaceDynamics* dynamics);

// M(P)·a + C(P,Ṗ)·Ṗ + G(P) without forming the 6×6 matrices (the controller's hot path);
// trig holds the sines and cosines of the pose's angles.
Vector6d CalcInverseDynamics(const RigidBodyInertia& inertia, const EulerTrig& trig,
                             const Vector6d& pose_dot, const Vector6d& acceleration);

// Kinetic energy ½·m·‖v‖² + ½·ω_bᵀ·I_P·ω_b (J).
double CalcKineticEnergy(const RigidBodyInertia& inertia, const Vector6d& pose,
                         const Vector6d& pose_dot);

// Throws std::invalid_argument when mass, inertia or gravity are not physical.
void ValidateInertia(const RigidBodyInertia& inertia);

}  // namespace stewart
