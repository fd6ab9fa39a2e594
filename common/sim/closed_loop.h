#pragma once

// The paper's experiment in one process: sense → reference → control → actuate → integrate,
// once per period dt, with the same common/ functions that the distributed services use.
//
//   k = 0 .. N−1,  t_k = k·dt
//   legs_k   = Sense(MeasureLegs(true state))     leg encoders (quantised, noisy if set)
//   sensed_k = SensePlatform(legs_k, PredictPose(sensed_{k−1}, Ṗ_{k−2}))  FK, warm-started
//   ref_k    = CalcPaperReference(t_k)
//   Γ_k      = CalcControlLaw(sensed_k, ref_k)      the configured law (paper: eqs. 17-22)
//   x_{k+1}  = StepPlantRk4(x_k, Actuate(ApplyLegForceLimits(Γ_k)), dt)   delay, force lag
// (PlatformEffects: identity unless configured; the actuators start in steady state with
// the first command.)
//
// Pure: no files, no clocks. Each step's sample goes to an optional callback.

#include <functional>
#include <string>

#include "common/control/control_laws.h"
#include "common/plant/platform_effects.h"
#include "common/plant/platform_plant.h"
#include "common/sim/tracking_metrics.h"
#include "common/trajectory/paper_trajectory.h"

namespace stewart {

struct ScenarioConfig {
  PlantModel plant;            // the true platform
  ControllerModel controller;  // the controller's nominal model and gains
  PaperTrajectory trajectory;
  ExternalWrench disturbance;  // constant external wrench on the plant
  // Actuator, delay and encoder effects between plant and controller (off by default).
  PlatformEffectsParams effects;
  double dt = 0.001;           // control and integration period (s)
  double duration = 20.0;      // s
  double metrics_start = 5.0;  // s, start of the tracking-metrics window
  FkOptions fk;
};

struct SimSample {
  double t = 0.0;
  PoseReference reference;
  SensedState sensed;
  SmcOutput control;
  Vector6d applied_forces = Vector6d::Zero();  // what the legs delivered (after lag and delay)
};

struct ScenarioResult {
  bool ok = true;
  std::string failure;  // why the run stopped early, when !ok
  TrackingSummary summary;
  int fk_max_iterations = 0;
  double fk_max_residual = 0.0;  // m
};

// Number of periods in a run: round(duration / dt).
std::int64_t StepCount(double duration, double dt);

ScenarioResult RunScenario(const ScenarioConfig& config,
                           const std::function<void(const SimSample&)>& on_sample = {});

}  // namespace stewart
