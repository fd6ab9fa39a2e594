#pragma once

// Task-space control laws beyond the paper, with the same inputs, outputs and contract as
// CalcSlidingModeControl (sliding_mode_controller.h): every law computes a task-space
// acceleration demand a, and the forces come from the controller's nominal model in
// computed-torque form,
//
//   Γ = J⁻ᵀ·[M̂·a + Ĉ·Ṗ + Ĝ],   clamped to ±leg_force_limit,
//
// so with a perfect model the closed loop is P̈ = a. Per axis i, with e = P − P_d, ė = Ṗ − Ṗ_d:
//
//   paper            s = Λe + ė,            a = P̈_d − Λė − K·sat(s/φ)      (eqs. 17-22, exact)
//   integral         s = (Λ+μ)e + ė + Λμ·z, a = P̈_d − (Λ+μ)ė − Λμ·ż − K·sat(s/φ),  z = ∫e
//   super_twisting   s = Λe + ė,            a = P̈_d − Λė − k₁·|s|^½·sgn(s) + w,  ẇ = −k₂·sgn(s)
//   adaptive         s = Λe + ė,            a = P̈_d − Λė − K̂·sat(s/φ),
//                    K̂̇ = γ·|s| outside the layer (|s| > φ), −σ·(K̂ − K) inside, K ≤ K̂ ≤ K_max
//   computed_torque  s = Λe + ė (reported), a = P̈_d − K_d·ė − K_p·e
// The new laws always use the per-axis saturation sat(s/φ); [controller] switching applies to
// the paper's law only.
//
// Model error enters as a disturbance: P̈ = a + Δ (docs/control.md). The stability arguments
// are in docs/control.md; in short
//   integral: outside the layer ṡ = −K·sgn(s) + Δ as for the paper's law, so s reaches it;
//     there s → φ·Δ/K, and with s constant (d/dt + Λ)(d/dt + μ)e = 0, so a constant Δ (the
//     gravity mismatch that dominates the paper's error) leaves e → 0. Until an axis first
//     enters the paper's layer the law is the paper's; on entry z is set so the demand does
//     not jump. Anti-windup: z is held outside the layer and on a step whose forces saturate,
//     and clamped to ±integral_limit.
//   super_twisting: ṡ = −k₁|s|^½sgn(s) + w + Δ, ẇ = −k₂sgn(s); with |Δ̇| ≤ L, k₂ > L and k₁
//     large enough (Moreno & Osorio's quadratic Lyapunov function), s = ṡ = 0 in finite time,
//     and the command is continuous in time (w is an integral). w absorbs the constant part
//     of Δ; held on saturation and clamped to ±twisting_w_limit. It starts once the paper's
//     law has settled in the layer (kTwistingDwell time constants φ/K), with w chosen so the
//     command does not jump.
//   adaptive: with K* ≥ |Δ| (and K* ≤ K_max), V = ½s² + (K̂ − K*)²/(2γ) has
//     V̇ ≤ −(K* − |Δ|)·|s| outside the layer; inside it K̂ relaxes to K, so the gain is only as
//     large as the uncertainty asks for.
//   computed_torque: ë + K_d·ė + K_p·e = Δ, a linear second-order error (no robustness term).
//
// A law's state (z, w, K̂) is a struct the caller owns (ControlLawState); Reset it when the
// law's forces have not been the ones applied for a while (before ENGAGE, after a fault).
// Each step integrates the state over dt after the forces are computed (forward Euler); a
// non-finite or non-positive dt, or a non-OK step, leaves the state unchanged. Nothing
// non-finite ever leaves the law.

#include <cstdint>

#include "common/control/sliding_mode_controller.h"
#include "common/kinematics/kinematics.h"

namespace stewart {

// Super-twisting starts after the paper's law has been inside the layer this many layer time
// constants φ/K (0.1 s with the defaults).
inline constexpr double kTwistingDwell = 20.0;

struct ControlLawState {
  Vector6d integral_e = Vector6d::Zero();       // z = ∫e (m·s, rad·s), integral law
  std::uint8_t integral_armed = 0;              // bit i: axis i has entered its layer, z_i is live
  Vector6d twisting_w = Vector6d::Zero();       // w (m/s², rad/s²), super-twisting
  Vector6d twisting_inside = Vector6d::Zero();  // s inside the layer so far (s), not yet armed
  std::uint8_t twisting_armed = 0;              // bit i: axis i twisting
  Vector6d adaptive_k = Vector6d::Zero();       // K̂ (m/s², rad/s²), once adaptive_started
  bool adaptive_started = false;                // false: K̂ = K
  void Reset() { *this = ControlLawState{}; }
};

// One step of the law model.gains.law. kPaper is CalcSlidingModeControl, bit for bit, and
// leaves the state alone.
SmcOutput CalcControlLaw(const ControllerModel& model, const SmcInput& input, double dt,
                         ControlLawState* state);
// The same with the inverse kinematics and J's LU at input.pose already computed (by
// SensePlatform in the same process); bit for bit the result of the overload above.
SmcOutput CalcControlLaw(const ControllerModel& model, const SmcInput& input,
                         const PoseKinematics& at_pose, double dt, ControlLawState* state);

}  // namespace stewart
