#include "common/plant/platform_plant.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "common/kinematics/kinematics.h"
#include "common/math/lu6.h"
#include "common/math/rotation.h"

namespace stewart {

Vector6d ApplyLegForceLimits(const PlantModel& model, const Vector6d& commanded,
                             unsigned* saturated_mask) {
  return ClampLegForces(commanded, model.leg_force_limit, saturated_mask);
}

Vector6d ClampLegForces(const Vector6d& commanded, double limit, unsigned* saturated_mask) {
  Vector6d applied;
  unsigned mask = 0;
  for (int i = 0; i < kNumLegs; ++i) {
    const double f = commanded[i];
    if (!std::isfinite(f)) {
      applied[i] = 0.0;
      mask |= 1u << i;
    } else if (std::abs(f) > limit) {
      applied[i] = std::copysign(limit, f);
      mask |= 1u << i;
    } else {
      applied[i] = f;
    }
  }
  if (saturated_mask != nullptr) *saturated_mask = mask;
  return applied;
}

Vector6d CalcPoseAcceleration(const PlantModel& model, const PlantState& state,
                              const Vector6d& leg_forces, const ExternalWrench& wrench) {
  LegKinematics legs;
  CalcLegKinematics(model.geometry, state.pose, &legs);
  return CalcPoseAcceleration(model, state, legs, leg_forces, wrench);
}

Vector6d CalcPoseAcceleration(const PlantModel& model, const PlantState& state,
                              const LegKinematics& legs, const Vector6d& leg_forces,
                              const ExternalWrench& wrench) {
  // Newton-Euler in the platform frame, independent of the Lagrangian M, C, G of
  // common/dynamics (the tests check that both agree):
  //   m·p̈ = f_B − m·g·ẑ,   I_b·ω̇_b + ω_b × I_b·ω_b = R_BPᵀ·τ_B,   Θ̈ = E⁻¹·(ω̇_b − Ė·Θ̇)

  // End stops: spring-damper acting only beyond the stroke. Leg rate L̇_i = n_i·(v + ω × R·p_i).
  const Eigen::Vector3d rpy_dot = AnglesOf(state.pose_dot);
  const Eigen::Vector3d v_B = PositionOf(state.pose_dot);
  const Eigen::Vector3d w_BP_B = legs.T * rpy_dot;
  Vector6d forces = leg_forces;
  for (int i = 0; i < kNumLegs; ++i) {
    const double below = model.geometry.leg_length_min - legs.length[i];
    const double above = legs.length[i] - model.geometry.leg_length_max;
    if (below <= 0.0 && above <= 0.0) continue;
    const double rate = legs.n_B[i].dot(v_B + w_BP_B.cross(legs.p_PoPi_B[i]));
    forces[i] +=
        (below > 0.0 ? model.end_stop_stiffness * below : -model.end_stop_stiffness * above) -
        model.end_stop_damping * rate;
  }
  const Vector6d w = CalcLegWrench(legs, forces);

  Vector6d acc;
  const double m = model.inertia.mass;
  acc.head<3>() = (w.head<3>() + wrench.force_B) / m;
  acc[kZ] -= model.inertia.gravity;

  const Eigen::Vector3d& I = model.inertia.inertia_P;
  const Eigen::Vector3d w_b = CalcEulerRateToBodyOmega(legs.trig) * rpy_dot;
  const Eigen::Vector3d tau_b = legs.R_BP.transpose() * (w.tail<3>() + wrench.torque_B);
  const Eigen::Vector3d w_b_dot = (tau_b - w_b.cross(I.cwiseProduct(w_b))).cwiseQuotient(I);
  acc.tail<3>() = SolveBodyOmegaToEulerRate(
      legs.trig, w_b_dot - CalcEulerRateToBodyOmegaDot(legs.trig, rpy_dot) * rpy_dot);
  return acc;
}

PlantState StepPlantRk4(const PlantModel& model, const PlantState& x, const Vector6d& leg_forces,
                        const ExternalWrench& wrench, double dt) {
  LegKinematics legs;
  CalcLegKinematics(model.geometry, x.pose, &legs);
  return StepPlantRk4(model, x, legs, leg_forces, wrench, dt);
}

PlantState StepPlantRk4(const PlantModel& model, const PlantState& x, const LegKinematics& legs_x,
                        const Vector6d& leg_forces, const ExternalWrench& wrench, double dt) {
  LegKinematics legs;
  auto acceleration = [&](const PlantState& s) {
    CalcLegKinematics(model.geometry, s.pose, &legs);
    return CalcPoseAcceleration(model, s, legs, leg_forces, wrench);
  };
  const Vector6d k1p = x.pose_dot;
  const Vector6d k1v = CalcPoseAcceleration(model, x, legs_x, leg_forces, wrench);
  PlantState s;
  s.pose = x.pose + 0.5 * dt * k1p;
  s.pose_dot = x.pose_dot + 0.5 * dt * k1v;
  const Vector6d k2p = s.pose_dot;
  const Vector6d k2v = acceleration(s);
  s.pose = x.pose + 0.5 * dt * k2p;
  s.pose_dot = x.pose_dot + 0.5 * dt * k2v;
  const Vector6d k3p = s.pose_dot;
  const Vector6d k3v = acceleration(s);
  s.pose = x.pose + dt * k3p;
  s.pose_dot = x.pose_dot + dt * k3v;
  const Vector6d k4p = s.pose_dot;
  const Vector6d k4v = acceleration(s);
  PlantState next;
  next.pose = x.pose + (dt / 6.0) * (k1p + 2.0 * k2p + 2.0 * k3p + k4p);
  next.pose_dot = x.pose_dot + (dt / 6.0) * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
  return next;
}

LegMeasurement MeasureLegs(const LegKinematics& legs, const PlantState& state) {
  LegMeasurement m;
  m.length = legs.length;
  m.rate = CalcPoseJacobian(legs) * state.pose_dot;
  return m;
}

LegMeasurement MeasureLegs(const PlatformGeometry& geometry, const PlantState& state) {
  LegKinematics legs;
  CalcLegKinematics(geometry, state.pose, &legs);
  return MeasureLegs(legs, state);
}

namespace {

bool PoseRateAt(const LegKinematics& legs, const Vector6d& leg_rates, Vector6d* pose_dot) {
  Lu6 lu;
  if (!(lu.Factor(CalcPoseJacobian(legs)) >= kSingularPivotRatio)) return false;
  *pose_dot = lu.Solve(leg_rates);
  return pose_dot->allFinite();
}

}  // namespace

bool CalcPoseRateFromLegRates(const PlatformGeometry& geometry, const Vector6d& pose,
                              const Vector6d& leg_rates, Vector6d* pose_dot) {
  LegKinematics legs;
  CalcLegKinematics(geometry, pose, &legs);
  return PoseRateAt(legs, leg_rates, pose_dot);
}

SensedState SensePlatform(const PlatformGeometry& geometry, const LegMeasurement& legs,
                          const Vector6d& pose_guess, const FkOptions& fk_options) {
  SensedState sensed;
  sensed.legs = legs;
  LegKinematics at_solution;
  sensed.fk = SolveForwardKinematics(geometry, legs.length, pose_guess, fk_options, &at_solution);
  if (sensed.fk.status != FkStatus::kOk) return sensed;
  sensed.pose = sensed.fk.pose;
  sensed.valid = legs.rate.allFinite() && PoseRateAt(at_solution, legs.rate, &sensed.pose_dot);
  return sensed;
}

void ValidatePlantModel(const PlantModel& model) {
  ValidatePlatformKinematics(model.geometry);
  ValidateInertia(model.inertia);
  std::ostringstream os;
  if (!(std::isfinite(model.leg_force_limit) && model.leg_force_limit > 0.0)) {
    os << "leg force limit " << model.leg_force_limit << " N must be finite and > 0";
  } else if (!(std::isfinite(model.end_stop_stiffness) && model.end_stop_stiffness >= 0.0 &&
               std::isfinite(model.end_stop_damping) && model.end_stop_damping >= 0.0)) {
    os << "end-stop stiffness and damping must be finite and >= 0";
  } else {
    return;
  }
  throw std::invalid_argument("plant: " + os.str());
}

}  // namespace stewart
