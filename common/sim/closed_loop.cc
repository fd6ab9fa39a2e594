#include "common/sim/closed_loop.h"

#include <algorithm>
#include <cmath>

namespace stewart {

std::int64_t StepCount(double duration, double dt) {
  return static_cast<std::int64_t>(std::llround(duration / dt));
}

ScenarioResult RunScenario(const ScenarioConfig& config,
                           const std::function<void(const SimSample&)>& on_sample) {
  ScenarioResult result;
  TrackingMetrics metrics(config.metrics_start);
  PlantState state;
  state.pose = config.plant.geometry.neutral_pose;
  SimSample sample;
  sample.sensed.pose = state.pose;  // FK's first warm start: the known initial pose, at rest
  const std::int64_t n = StepCount(config.duration, config.dt);
  LegKinematics legs;  // inverse kinematics of the true state: encoders and RK4's first stage
  ControlLawState law_state;
  PoseKinematics at_sensed;  // IK and J's LU at the sensed pose: the sensing's, for the law too
  Vector6d pose_dot_before = Vector6d::Zero();         // the sensed pose rate a period before
  PlatformEffects effects(config.effects, config.dt);  // identity unless configured
  for (std::int64_t k = 0; k < n; ++k) {
    sample.t = static_cast<double>(k) * config.dt;
    CalcLegKinematics(config.plant.geometry, state.pose, &legs);
    const Vector6d guess = PredictPose(sample.sensed, pose_dot_before, config.dt);
    pose_dot_before = sample.sensed.pose_dot;
    sample.sensed = SensePlatform(config.plant.geometry, effects.Sense(MeasureLegs(legs, state)),
                                  guess, config.fk, &at_sensed);
    if (!sample.sensed.valid) {
      result.ok = false;
      result.failure = std::string("forward kinematics failed at t = ") + std::to_string(sample.t) +
                       " s: " + ToString(sample.sensed.fk.status);
      break;
    }
    result.fk_max_iterations = std::max(result.fk_max_iterations, sample.sensed.fk.iterations);
    result.fk_max_residual = std::max(result.fk_max_residual, sample.sensed.fk.residual);

    sample.reference = CalcPaperReference(config.trajectory, sample.t);
    const SmcInput input{sample.sensed.pose, sample.sensed.pose_dot, sample.reference.pose,
                         sample.reference.pose_dot, sample.reference.pose_ddot};
    sample.control = CalcControlLaw(config.controller, input, at_sensed, config.dt, &law_state);
    if (sample.control.status != SmcStatus::kOk) {
      result.ok = false;
      result.failure = std::string("controller fault at t = ") + std::to_string(sample.t) +
                       " s: " + ToString(sample.control.status);
      break;
    }
    unsigned plant_saturated = 0;
    const Vector6d clamped =
        ApplyLegForceLimits(config.plant, sample.control.leg_forces, &plant_saturated);
    // The actuators start in steady state with the first command they get.
    if (k == 0) effects.Reset(clamped);
    sample.applied_forces = effects.Actuate(clamped);
    // The metrics see the commanded (clamped) forces, as the controller service's do; what
    // the lagged, delayed actuators deliver is sample.applied_forces.
    metrics.Add(sample.t, sample.control.error, sample.control.sliding, clamped,
                sample.sensed.legs.length,
                sample.control.saturated_mask != 0 || plant_saturated != 0);
    if (on_sample) on_sample(sample);
    state = StepPlantRk4(config.plant, state, legs, sample.applied_forces, config.disturbance,
                         config.dt);
  }
  result.summary = metrics.Summary();
  return result;
}

}  // namespace stewart
