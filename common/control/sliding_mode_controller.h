#pragma once

// Task-space sliding-mode controller (paper eqs. 10-22), computed-torque form.
//
//   e  = P − P_d                                   (eq. 10)
//   s  = Λ·e + ė                                   (eq. 11), Λ = diag(λ_i) > 0
//   Γ  = J⁻ᵀ·[M̂·(P̈_d − Λ·ė − K·sw(s)) + Ĉ·Ṗ + Ĝ]     (eqs. 17-18, 21)
//
// M̂, Ĉ, Ĝ are the controller's nominal model (ControllerModel::nominal), which may differ from
// the plant. With a perfect model the closed loop obeys ṡ = −K·sw(s) (eq. 19), so
// V = ½sᵀs decreases while s ≠ 0 (eq. 20).
//
// Switching functions sw(s):
//   kSign        sgn(s_i)                     eq. 17; ideal sliding, chatters
//   kSaturation  sat(s_i/φ_i) = clamp(s_i/φ_i, −1, 1)   per-axis boundary layer (default)
//   kSmooth      s / (‖s‖ + δ)                 the paper's norm-based form, eq. 22 (whose
//                                              printed case split is garbled; the project
//                                              reads it as this single smooth expression)
// Inside the boundary layer |s_i| ≤ φ_i the error obeys ė_i + λ_i·e_i = s_i, so once there,
// |e_i| → ≤ φ_i/λ_i (2.5 mm with the defaults). Staying there under model error needs K large
// enough to dominate the uncertainty (docs/model.md).
//
// Paper departure: J here is the Jacobian with respect to P (J_ω·diag(I₃,T)), not J_ω.
// Output forces are clamped to ±leg_force_limit; the saturated legs are reported.
// Nothing non-finite ever leaves this function: bad inputs give zero forces and a status.

#include <cstdint>

#include <Eigen/Core>

#include "common/dynamics/task_space_dynamics.h"
#include "common/geometry/platform_geometry.h"
#include "common/math/types.h"

namespace stewart {

enum class SwitchingFunction { kSign, kSaturation, kSmooth };

const char* ToString(SwitchingFunction sw);
// Parses "sign", "sat" or "smooth"; returns false otherwise.
bool ParseSwitchingFunction(const char* text, SwitchingFunction* sw);

// The task-space laws (control_laws.h): the paper's, and four beyond it.
enum class ControlLaw { kPaper, kIntegral, kSuperTwisting, kAdaptive, kComputedTorque };

const char* ToString(ControlLaw law);
// Parses "paper", "integral", "super_twisting", "adaptive" or "computed_torque".
bool ParseControlLaw(const char* text, ControlLaw* law);

struct SmcGains {
  Vector6d lambda = Vector6d::Constant(20.0);  // Λ (1/s)
  Vector6d k = Vector6d::Constant(10.0);       // K (m/s², rad/s²)
  Vector6d phi = Vector6d::Constant(0.05);     // boundary layer φ (m/s, rad/s)
  SwitchingFunction switching = SwitchingFunction::kSaturation;
  double smooth_delta = 0.05;       // δ of the smooth form (same units as s)
  double leg_force_limit = 5000.0;  // N, symmetric

  // The law and its own gains (control_laws.h; the paper's law uses none of them).
  ControlLaw law = ControlLaw::kPaper;
  Vector6d integral_rate = Vector6d::Constant(50.0);     // μ (1/s): the second error pole
  Vector6d integral_limit = Vector6d::Constant(0.001);   // |z| bound (m·s, rad·s)
  Vector6d twisting_k1 = Vector6d::Constant(6.0);        // k₁ (m^½/s^{3/2}, rad^½/s^{3/2})
  Vector6d twisting_k2 = Vector6d::Constant(20.0);       // k₂ (m/s³, rad/s³)
  Vector6d twisting_w_limit = Vector6d::Constant(20.0);  // |w| bound (m/s², rad/s²)
  Vector6d adaptive_rate = Vector6d::Constant(200.0);    // γ (1/s²): K̂̇ = γ·|s|
  Vector6d adaptive_decay = Vector6d::Constant(1.0);     // σ (1/s), inside the layer
  Vector6d adaptive_k_max = Vector6d::Constant(25.0);    // K̂ bound (m/s², rad/s²)
  Vector6d kp = Vector6d::Constant(400.0);               // K_p (1/s²), computed torque
  Vector6d kd = Vector6d::Constant(40.0);                // K_d (1/s)
};

struct ControllerModel {
  PlatformGeometry geometry;
  RigidBodyInertia nominal;  // M̂, Ĉ, Ĝ come from this
  SmcGains gains;
};

struct SmcInput {
  Vector6d pose;           // P, measured (m, rad)
  Vector6d pose_dot;       // Ṗ, measured
  Vector6d pose_ref;       // P_d
  Vector6d pose_dot_ref;   // Ṗ_d
  Vector6d pose_ddot_ref;  // P̈_d
};

enum class SmcStatus {
  kOk = 0,
  kNonFiniteInput,    // an input had NaN/Inf: forces are zero
  kSingularJacobian,  // J(P) not invertible: forces are zero
  kNonFiniteOutput,   // the law produced NaN/Inf (overflow): forces are zero
};

const char* ToString(SmcStatus status);

struct SmcOutput {
  SmcStatus status = SmcStatus::kOk;
  Vector6d leg_forces = Vector6d::Zero();  // Γ after the force limit (N)
  Vector6d error = Vector6d::Zero();       // e
  Vector6d sliding = Vector6d::Zero();     // s
  std::uint8_t saturated_mask = 0;         // bit i: leg i hit ±leg_force_limit
};

// One control step; a pure function of its inputs.
SmcOutput CalcSlidingModeControl(const ControllerModel& model, const SmcInput& input);

// sat(s_i/φ_i) = clamp(s_i/φ_i, −1, 1) per axis: the boundary layer of kSaturation and of
// the laws of control_laws.h.
Vector6d CalcSaturation(const Vector6d& s, const Vector6d& phi);

// The switching function alone (for tests and analysis).
Vector6d CalcSwitching(const SmcGains& gains, const Vector6d& s);

// Throws std::invalid_argument naming the bad gain.
void ValidateGains(const SmcGains& gains);

}  // namespace stewart
