#include "common/plant/platform_plant.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "common/kinematics/kinematics.h"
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

namespace {

// P̈ of the platform with a payload whose CoM is off Po (the equations in the header): w is the
// legs' wrench [f_B; τ_B] (N, N·m about Po, in B), rpy_dot = Θ̇.
Vector6d CalcPoseAccelerationWithPayload(const PlantModel& model, const LegKinematics& legs,
                                         const Eigen::Vector3d& rpy_dot, const Vector6d& w,
                                         const ExternalWrench& wrench) {
  const Payload& pl = model.payload;
  const double M = model.inertia.mass + pl.mass;
  const Eigen::Vector3d& c = pl.p_PoPc_P;
  const Eigen::Vector3d h = pl.mass * c;
  Eigen::Matrix3d I_o =
      (pl.mass * c.squaredNorm()) * Eigen::Matrix3d::Identity() - pl.mass * (c * c.transpose());
  I_o.diagonal() += model.inertia.inertia_P + pl.inertia_Pc;
  const Eigen::Matrix3d I_Cm = I_o + Skew(h) * Skew(h) / M;

  const Eigen::Matrix3d R_PB = legs.R_BP.transpose();
  const Eigen::Vector3d g_P = R_PB * Eigen::Vector3d(0.0, 0.0, -model.inertia.gravity);
  const Eigen::Vector3d w_BP_P = CalcEulerRateToBodyOmega(legs.trig) * rpy_dot;
  const Eigen::Vector3d F =
      R_PB * (w.head<3>() + wrench.force_B) + M * g_P - w_BP_P.cross(w_BP_P.cross(h));
  const Eigen::Vector3d T =
      R_PB * (w.tail<3>() + wrench.torque_B) + h.cross(g_P) - w_BP_P.cross(I_o * w_BP_P);
  const Eigen::Vector3d alpha_BP_P = I_Cm.llt().solve(T - h.cross(F) / M);
  const Eigen::Vector3d a_P = (F + h.cross(alpha_BP_P)) / M;

  Vector6d acc;
  acc.head<3>() = legs.R_BP * a_P;
  acc.tail<3>() = SolveBodyOmegaToEulerRate(
      legs.trig, alpha_BP_P - CalcEulerRateToBodyOmegaDot(legs.trig, rpy_dot) * rpy_dot);
  return acc;
}

}  // namespace

double CalcLegFrictionForce(const LegFriction& friction, double leg_rate) {
  return -(friction.coulomb * std::tanh(leg_rate / friction.velocity_scale) +
           friction.viscous * leg_rate);
}

Vector6d CalcPoseAcceleration(const PlantModel& model, const PlantState& state,
                              const LegKinematics& legs, const Vector6d& leg_forces,
                              const ExternalWrench& wrench) {
  // Newton-Euler in the platform frame, independent of the Lagrangian M, C, G of
  // common/dynamics (the tests check that both agree):
  //   m·p̈ = f_B − m·g·ẑ,   I_P·ω̇_b + ω_b × I_P·ω_b = R_BPᵀ·τ_B,   Θ̈ = E⁻¹·(ω̇_b − Ė·Θ̇)
  // or, with a payload, the combined body's equations of the header.

  // End stops: spring-damper acting only beyond the stroke; friction: opposing every leg's
  // rate. Leg rate L̇_i = n_i·(v + ω × R·p_i).
  const Eigen::Vector3d rpy_dot = AnglesOf(state.pose_dot);
  const Eigen::Vector3d v_B = PositionOf(state.pose_dot);
  const Eigen::Vector3d w_BP_B = legs.T * rpy_dot;
  const bool friction = model.friction.coulomb != 0.0 || model.friction.viscous != 0.0;
  Vector6d forces = leg_forces;
  for (int i = 0; i < kNumLegs; ++i) {
    const double below = model.geometry.leg_length_min - legs.length[i];
    const double above = legs.length[i] - model.geometry.leg_length_max;
    const bool at_stop = !(below <= 0.0 && above <= 0.0);  // NaN lengths count as at a stop
    if (!at_stop && !friction) continue;
    const double rate = legs.n_B.row(i).dot(v_B + w_BP_B.cross(legs.p_PoPi_B.row(i).transpose()));
    if (at_stop) {
      forces[i] +=
          (below > 0.0 ? model.end_stop_stiffness * below : -model.end_stop_stiffness * above) -
          model.end_stop_damping * rate;
    }
    if (friction) forces[i] += CalcLegFrictionForce(model.friction, rate);
  }
  const Vector6d w = CalcLegWrench(legs, forces);
  if (model.payload.mass > 0.0) {
    return CalcPoseAccelerationWithPayload(model, legs, rpy_dot, w, wrench);
  }

  // Multiplications by 1/m and 1/I, whose divisions do not wait for the wrench: the RK4
  // stages are one chain, and its latency is the step's cost.
  Vector6d acc;
  const double inv_m = 1.0 / model.inertia.mass;
  acc.head<3>() = (w.head<3>() + wrench.force_B) * inv_m;
  acc[kZ] -= model.inertia.gravity;

  const Eigen::Vector3d& I = model.inertia.inertia_P;
  const Eigen::Vector3d w_BP_P = CalcEulerRateToBodyOmega(legs.trig) * rpy_dot;
  const Eigen::Vector3d tau_P = legs.R_BP.transpose() * (w.tail<3>() + wrench.torque_B);
  const Eigen::Vector3d alpha_BP_P =
      (tau_P - w_BP_P.cross(I.cwiseProduct(w_BP_P))).cwiseProduct(I.cwiseInverse());
  acc.tail<3>() = SolveBodyOmegaToEulerRate(
      legs.trig, alpha_BP_P - CalcEulerRateToBodyOmegaDot(legs.trig, rpy_dot) * rpy_dot);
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
    CalcLegKinematics(model.geometry, s.pose, legs_x.trig, &legs);  // half a step or one away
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

// Ṗ = J⁻¹·L̇ from J's factors at the pose; false when J is singular or the result is not
// finite.
bool SolvePoseRate(const PoseKinematics& k, const Vector6d& leg_rates, Vector6d* pose_dot) {
  if (!(k.pivot_ratio >= kSingularPivotRatio)) return false;
  *pose_dot = k.lu_J.Solve(leg_rates);
  return AllFinite(*pose_dot);
}

}  // namespace

bool CalcPoseRateFromLegRates(const PlatformGeometry& geometry, const Vector6d& pose,
                              const Vector6d& leg_rates, Vector6d* pose_dot) {
  PoseKinematics k;
  CalcPoseKinematics(geometry, pose, &k);
  return SolvePoseRate(k, leg_rates, pose_dot);
}

SensedState SensePlatform(const PlatformGeometry& geometry, const LegMeasurement& legs,
                          const Vector6d& pose_guess, const FkOptions& fk_options,
                          PoseKinematics* at_pose) {
  SensedState sensed;
  sensed.legs = legs;
  PoseKinematics local;
  PoseKinematics* k = at_pose != nullptr ? at_pose : &local;
  // What at_pose holds from the previous sample seeds the solve (its chord step).
  sensed.fk =
      SolveForwardKinematics(geometry, legs.length, pose_guess, fk_options, &k->legs, at_pose);
  k->pivot_ratio = 0.0;
  if (sensed.fk.status != FkStatus::kOk) return sensed;
  sensed.pose = sensed.fk.pose;
  FactorPoseJacobian(k);
  sensed.valid = AllFinite(legs.rate) && SolvePoseRate(*k, legs.rate, &sensed.pose_dot);
  return sensed;
}

void ValidateLegFriction(const LegFriction& f) {
  std::ostringstream os;
  if (!(std::isfinite(f.coulomb) && f.coulomb >= 0.0)) {
    os << "friction coulomb " << f.coulomb << " N must be finite and >= 0";
  } else if (!(std::isfinite(f.viscous) && f.viscous >= 0.0)) {
    os << "friction viscous " << f.viscous << " N·s/m must be finite and >= 0";
  } else if (!(std::isfinite(f.velocity_scale) && f.velocity_scale > 0.0)) {
    os << "friction velocity_scale " << f.velocity_scale << " m/s must be finite and > 0";
  } else {
    return;
  }
  throw std::invalid_argument("plant: " + os.str());
}

void ValidatePayload(const Payload& p) {
  std::ostringstream os;
  if (!(std::isfinite(p.mass) && p.mass >= 0.0)) {
    os << "payload mass " << p.mass << " kg must be finite and >= 0";
  } else if (!AllFinite(p.p_PoPc_P)) {
    os << "payload centre of mass [" << p.p_PoPc_P.transpose() << "] m must be finite";
  } else if (!(AllFinite(p.inertia_Pc) && (p.inertia_Pc.array() >= 0.0).all())) {
    os << "payload inertia [" << p.inertia_Pc.transpose() << "] kg·m² must be finite and >= 0";
  } else {
    return;
  }
  throw std::invalid_argument("plant: " + os.str());
}

void ValidatePlantModel(const PlantModel& model) {
  ValidatePlatformKinematics(model.geometry);
  ValidateInertia(model.inertia);
  ValidateLegFriction(model.friction);
  ValidatePayload(model.payload);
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

PlatformSensing::PlatformSensing(const PlatformGeometry& geometry, double dt,
                                 const Vector6d& initial_pose, const Vector6d& reseed_pose)
    : geometry_(geometry), dt_(dt), reseed_pose_(reseed_pose) {
  sensed_.pose = initial_pose;
  sensed_.valid = true;
}

PlatformSensing::Change PlatformSensing::Sense(const LegMeasurement& legs) {
  const Vector6d guess = sensed_.valid ? PredictPose(sensed_, pose_dot_before_, dt_) : reseed_pose_;
  pose_dot_before_ = sensed_.pose_dot;
  SensedState s = SensePlatform(geometry_, legs, guess, FkOptions{}, &at_sensed_);
  Change change = Change::kNone;
  if (!s.valid) {
    ++failures_;
    if (sensed_.valid) change = Change::kLost;
    s.pose = sensed_.pose;
    s.pose_dot.setZero();
  } else if (!sensed_.valid) {
    change = Change::kRecovered;
  }
  sensed_ = s;
  max_iterations_ = std::max(max_iterations_, s.fk.iterations);
  max_residual_ = std::max(max_residual_, s.fk.residual);
  return change;
}

}  // namespace stewart
