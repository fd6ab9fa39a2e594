#pragma once

// The simulated platform: a rigid body on six massless force-controlled legs, integrated
// with classical fixed-step RK4 while the leg forces are held over the step (zero-order hold,
// as a drive holds its last command).
//
//   state  x = [P; Ṗ]
//   ẋ     = [Ṗ; M(P)⁻¹·(Jᵀ·Γ_applied + Q_ext − C(P,Ṗ)·Ṗ − G)]
//
// Γ_applied = clamp(Γ_commanded, ±leg_force_limit) + end-stop forces. An end stop is a stiff
// spring-damper that acts only while a leg is beyond its stroke, as a mechanical hard stop
// does; it keeps the simulated legs inside [L_min, L_max] up to a small penetration.
// The plant's true inertia may differ from the controller's model (see PlantModel::inertia).

#include <Eigen/Core>

#include "common/dynamics/task_space_dynamics.h"
#include "common/geometry/platform_geometry.h"
#include "common/kinematics/forward_kinematics.h"
#include "common/kinematics/kinematics.h"
#include "common/math/types.h"

namespace stewart {

struct PlantModel {
  PlatformGeometry geometry;
  RigidBodyInertia inertia;           // the platform's true inertia
  double leg_force_limit = 5000.0;    // N, symmetric
  double end_stop_stiffness = 2.0e6;  // N/m
  double end_stop_damping = 2.0e4;    // N·s/m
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
SensedState SensePlatform(const PlatformGeometry& geometry, const LegMeasurement& legs,
                          const Vector6d& pose_guess, const FkOptions& fk_options = {});

// First-order prediction P + Ṗ·dt of the next sensed pose: a warm start about dt² closer to
// the solution than the previous pose, so Newton usually needs a single iteration.
inline Vector6d PredictPose(const SensedState& previous, double dt) {
  return previous.pose + dt * previous.pose_dot;
}

}  // namespace stewart
