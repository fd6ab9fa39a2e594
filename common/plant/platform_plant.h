#pragma once

// The simulated platform: a rigid body on six massless force-controlled legs, integrated
// with classical fixed-step RK4 while the leg forces are held over the step (zero-order hold,
// as a drive holds its last command).
//
//   state  x = [P; Ṗ]
//   ẋ     = [Ṗ; M(P)⁻¹·(Jᵀ·Γ_applied + Q_ext − C(P,Ṗ)·Ṗ − G)]
//
// Γ_applied = clamp(Γ_commanded, ±leg_force_limit) + end-stop forces + friction. An end stop
// is a stiff spring-damper that acts only while a leg is beyond its stroke, as a mechanical
// hard stop does; it keeps the simulated legs inside [L_min, L_max] up to a small penetration.
// Leg friction (LegFriction, off by default) opposes each leg's rate. Both are evaluated inside
// CalcPoseAcceleration, so every RK4 stage sees them at its own state.
// The plant's true inertia may differ from the controller's model (see PlantModel::inertia),
// and it may carry a payload whose centre of mass is not at Po (Payload, off by default).
//
// Frames: B the base (Bo its origin, z up, gravity along −z), P the platform (Po its origin,
// the point the pose P locates), Pc the payload's centre of mass, Cm the combined centre of
// mass of platform and payload. The platform's own centre of mass is at Po.

#include <Eigen/Core>

#include "common/dynamics/task_space_dynamics.h"
#include "common/geometry/platform_geometry.h"
#include "common/kinematics/forward_kinematics.h"
#include "common/kinematics/kinematics.h"
#include "common/math/types.h"

namespace stewart {

// Friction of one leg (its joints, guides and screw), the same for all six legs: a smoothed
// Coulomb term plus a viscous term, opposing the leg's rate L̇_i and added to its force:
//
//   F_f(L̇) = −(F_c·tanh(L̇ / v_s) + b·L̇)        (CalcLegFrictionForce)
//
// F_c = coulomb (N), b = viscous (N·s/m), v_s = velocity_scale (m/s). The tanh replaces
// F_c·sign(L̇) so that the right-hand side of the ODE stays smooth for RK4. The price: the model
// has no true stick. A leg pushed by a net force |F| < F_c (below breakaway) does not stay put
// but creeps at the rate where friction balances it, |L̇| = v_s·atanh(|F| / F_c) (a few v_s at
// most until |F| comes close to F_c); at |F| >= F_c it slides and accelerates. Make v_s small
// against the platform's speeds, but not too small: near L̇ = 0 friction is a damper of slope
// F_c/v_s + b (N·s/m) on each leg, and explicit RK4 integrates it faithfully only while
// dt·(F_c/v_s + b)/m_leg < 2.8 (its stability limit on the negative real axis), m_leg =
// 1/λ_max(J·M⁻¹·Jᵀ) being the smallest mass the legs see (45 kg for the paper's platform at
// its neutral pose). Beyond it the viscous part diverges; the Coulomb part, bounded by F_c,
// does not, but chatters: the leg rates oscillate at about v_s instead of settling to the
// creep rate. With dt = 1 ms and the paper's platform: F_c/v_s + b < 1.2·10⁵ N·s/m, e.g.
// F_c = 100 N at v_s = 1 mm/s; for more, raise v_s or shorten dt.
// coulomb == viscous == 0 (the default) skips the term entirely.
struct LegFriction {
  double coulomb = 0.0;          // N, F_c: the sliding friction force
  double viscous = 0.0;          // N·s/m, b
  double velocity_scale = 1e-3;  // m/s, v_s: smoothing of the Coulomb term (> 0)
};

// F_f = −(F_c·tanh(L̇/v_s) + b·L̇) (N, along the leg, positive extends it) at leg rate L̇ (m/s).
double CalcLegFrictionForce(const LegFriction& friction, double leg_rate);

// A rigid payload fixed to the platform (a cockpit with its pilot): mass m_p, centre of mass Pc
// at p_PoPc_P, principal inertia I_p about Pc with axes along P's. mass == 0 (the default):
// no payload (the other two fields are then ignored), the platform's model unchanged.
struct Payload {
  double mass = 0.0;                                     // kg, m_p (>= 0)
  Eigen::Vector3d p_PoPc_P = Eigen::Vector3d::Zero();    // m, c: its CoM from Po, in P
  Eigen::Vector3d inertia_Pc = Eigen::Vector3d::Zero();  // kg·m², diag(I_p) about Pc, axes of P
};

struct PlantModel {
  PlatformGeometry geometry;
  RigidBodyInertia inertia;           // the platform's true inertia (its CoM at Po)
  double leg_force_limit = 5000.0;    // N, symmetric
  double end_stop_stiffness = 2.0e6;  // N/m
  double end_stop_damping = 2.0e4;    // N·s/m
  LegFriction friction;               // off by default
  Payload payload;                    // none by default
};

struct PlantState {
  Vector6d pose = Vector6d::Zero();      // P (m, rad)
  Vector6d pose_dot = Vector6d::Zero();  // Ṗ (m/s, rad/s)
};

// Leg lengths and rates as the leg encoders of a real platform report them.
struct LegMeasurement {
  Vector6d length;  // m
  Vector6d rate;    // m/s
};

// An external wrench on the platform: force at Po and torque about Po, both in B.
struct ExternalWrench {
  Eigen::Vector3d force_B = Eigen::Vector3d::Zero();   // N
  Eigen::Vector3d torque_B = Eigen::Vector3d::Zero();  // N·m
};

// What the actuators deliver for a command: non-finite entries become 0, the rest are clamped
// to ±leg_force_limit. Sets *saturated_mask bit i when leg i was clamped or rejected.
Vector6d ApplyLegForceLimits(const PlantModel& model, const Vector6d& commanded,
                             unsigned* saturated_mask);

// The same with the limit given directly (N, symmetric): for actuator backends.
Vector6d ClampLegForces(const Vector6d& commanded, double limit, unsigned* saturated_mask);

// ẍ part of the state derivative: P̈ for given applied leg forces. `legs` is the inverse
// kinematics at state.pose.
//
// Without payload (payload.mass == 0), Newton-Euler of the platform, its CoM at Po:
//   m·p̈ = f_B − m·g·ẑ,   I_P·ω̇_b + ω_b × I_P·ω_b = R_BPᵀ·τ_B,   Θ̈ = E⁻¹·(ω̇_b − Ė·Θ̇)
// with [f_B; τ_B] the wrench of the legs (J_ωᵀ·Γ) plus the external one, I_P = diag(inertia_P).
//
// With a payload, the combined body (platform and payload as one rigid body) has its CoM Cm
// away from Po. Expressed in P, with ω = ω_b = E·Θ̇, a = R_BPᵀ·p̈ (Po's acceleration) and
// g_P = R_BPᵀ·(−g·ẑ):
//   M     = m + m_p                                      total mass
//   h     = m_p·c                                        first moment about Po (= M·p_PoCm_P)
//   I_o   = diag(I) + diag(I_p) + m_p·(‖c‖²·1 − c·cᵀ)    inertia about Po (parallel axis), 3×3
// Po is a body-fixed point, not the CoM, so Newton and Euler about Po read
//   M·a − h × ω̇   = F − ω × (ω × h),        F = R_BPᵀ·f_B + M·g_P
//   h × a + I_o·ω̇ = T − ω × (I_o·ω),        T = R_BPᵀ·τ_B + h × g_P
// (Newton is M·a_Cm = F with a_Cm = a + ω̇ × p_PoCm + ω × (ω × p_PoCm); Euler about a moving
// point is τ_o = I_o·ω̇ + ω × I_o·ω + M·p_PoCm × a; gravity M·g_P acts at Cm, so its torque
// about Po is h × g_P.) Eliminating a = (F' + h × ω̇)/M, F' = F − ω × (ω × h):
//   (I_o + [h×]²/M)·ω̇ = T − ω × (I_o·ω) − h × F'/M,       I_o + [h×]²/M = I_Cm ≻ 0
// (the combined inertia about Cm, solved by Cholesky), then p̈ = R_BP·a and Θ̈ as above. With
// c = 0 it reduces to the first form with m + m_p and I + I_p.
Vector6d CalcPoseAcceleration(const PlantModel& model, const PlantState& state,
                              const LegKinematics& legs, const Vector6d& leg_forces,
                              const ExternalWrench& wrench);
Vector6d CalcPoseAcceleration(const PlantModel& model, const PlantState& state,
                              const Vector6d& leg_forces, const ExternalWrench& wrench);

// One RK4 step of length dt with leg_forces (already limited) held constant. `legs` is the
// inverse kinematics at state.pose (the first stage reuses it).
PlantState StepPlantRk4(const PlantModel& model, const PlantState& state, const LegKinematics& legs,
                        const Vector6d& leg_forces, const ExternalWrench& wrench, double dt);
PlantState StepPlantRk4(const PlantModel& model, const PlantState& state,
                        const Vector6d& leg_forces, const ExternalWrench& wrench, double dt);

// Leg lengths and rates of the true state (L = IK(P), L̇ = J·Ṗ), from the inverse
// kinematics at state.pose.
LegMeasurement MeasureLegs(const LegKinematics& legs, const PlantState& state);
LegMeasurement MeasureLegs(const PlatformGeometry& geometry, const PlantState& state);

// Pose rate from measured leg rates at a pose: Ṗ = J(P)⁻¹·L̇. Returns false when J is singular.
bool CalcPoseRateFromLegRates(const PlatformGeometry& geometry, const Vector6d& pose,
                              const Vector6d& leg_rates, Vector6d* pose_dot);

// Throw std::invalid_argument naming the bad value: friction terms finite and >= 0,
// velocity_scale finite and > 0; payload mass and inertias finite and >= 0, its CoM finite.
void ValidateLegFriction(const LegFriction& friction);
void ValidatePayload(const Payload& payload);

// Geometry, inertia, limits, end stops, friction and payload (throws std::invalid_argument).
void ValidatePlantModel(const PlantModel& model);

}  // namespace stewart

namespace stewart {

// What a real platform knows about itself: the leg encoders, and the pose and pose rate that
// forward kinematics recovers from them (FK warm-started from the previous sensed pose).
struct SensedState {
  bool valid = false;  // false: FK failed or J singular; pose is not to be used
  Vector6d pose = Vector6d::Zero();
  Vector6d pose_dot = Vector6d::Zero();
  LegMeasurement legs;
  FkResult fk;
};

// pose_guess is where FK starts: the previous sensed pose, or better PredictPose of it.
// at_pose, when given, receives the inverse kinematics and J's LU at the sensed pose (for a
// control law in the same process, CalcControlLaw's at_pose); its pivot_ratio is 0 when FK
// failed. What it holds on entry, the previous sample's, seeds the solve (the near of
// SolveForwardKinematics): a sensing loop keeps one PoseKinematics across its samples. The
// sensed state is a function of the measurement and the guess up to FK's tolerance either way;
// two loops fed the same samples with the same at_pose history (stewart-sim and stewart-plant
// in lockstep) agree bit for bit.
SensedState SensePlatform(const PlatformGeometry& geometry, const LegMeasurement& legs,
                          const Vector6d& pose_guess, const FkOptions& fk_options = {},
                          PoseKinematics* at_pose = nullptr);

// The next sensed pose extrapolated from the last two pose rates, Ṗ_k (previous.pose_dot) and
// Ṗ_{k−1} (pose_dot_before): P_k + dt·(3·Ṗ_k − Ṗ_{k−1})/2 (Adams-Bashforth 2), a warm start
// within O(dt³) of the solution. On the paper run it starts 1.4e-9 m from it (P + Ṗ·dt: 1.7e-7
// m), close enough that FK's chord step lands within tolerance in 99.5 % of the periods.
inline Vector6d PredictPose(const SensedState& previous, const Vector6d& pose_dot_before,
                            double dt) {
  return previous.pose + (0.5 * dt) * (3.0 * previous.pose_dot - pose_dot_before);
}

// The plant's sensing, one sample per period as a real platform's: FK warm-started from
// PredictPose of the last two samples, re-seeded from `reseed_pose` after a failure. A failed
// sample is invalid and keeps the last good pose, with zero rate, for the record.
class PlatformSensing {
 public:
  enum class Change { kNone, kLost, kRecovered };  // FK's success, against the sample before

  // initial_pose: the pose sensed before the first sample (valid).
  PlatformSensing(const PlatformGeometry& geometry, double dt, const Vector6d& initial_pose,
                  const Vector6d& reseed_pose);
  Change Sense(const LegMeasurement& legs);

  const SensedState& state() const { return sensed_; }
  long long failures() const { return failures_; }
  int max_iterations() const { return max_iterations_; }
  double max_residual() const { return max_residual_; }

 private:
  const PlatformGeometry& geometry_;
  double dt_;
  Vector6d reseed_pose_;
  SensedState sensed_;
  PoseKinematics at_sensed_;  // IK and J's factors at sensed_, the next FK's chord step
  Vector6d pose_dot_before_ = Vector6d::Zero();  // sensed_.pose_dot a period before
  long long failures_ = 0;
  int max_iterations_ = 0;
  double max_residual_ = 0.0;
};

}  // namespace stewart
