#pragma once

// What stands behind the plant service ([plant] backend): the simulated platform in-process
// ("sim"), or drives over the cyclic UDP protocol ("udp": udp_drive_backend.h). A backend
// reports what its encoders measure and holds a force command over one period.

#include <string>

#include "common/plant/platform_effects.h"
#include "common/plant/platform_plant.h"
#include "common/util/json_writer.h"

namespace stewart {

class ActuatorBackend {
 public:
  virtual ~ActuatorBackend() = default;
  // Leg lengths (m) and rates (m/s) now.
  virtual LegMeasurement ReadLegs() = 0;
  // Holds `leg_forces` (N, already limited) for `dt` seconds, or applies the brakes (the
  // platform is held still). A simulated backend advances its physics by dt here.
  virtual void Apply(const Vector6d& leg_forces, bool brakes, double dt) = 0;
  // The backend's own force limit (N).
  virtual double LegForceLimit() const = 0;
  // The drives answer and report no fault or STO (the supervisor faults otherwise); *problem:
  // why not.
  virtual bool Healthy(std::string* problem) const {
    (void)problem;
    return true;
  }
  // Asks the drives to clear a latched fault (a RESET of the drive fault).
  virtual void AcknowledgeFaults() {}
  // Leaves the drives torque-off and braked with their watchdog disarmed (a clean exit).
  virtual void Shutdown() {}
  // The backend's statistics, as members of the plant's JSON object.
  virtual void WriteStats(JsonWriter* w) const { w->Key("backend").Value("sim"); }
};

// The rigid-body simulation of common/plant: RK4, actuator limits, end stops.
class SimulatedPlatform final : public ActuatorBackend {
 public:
  // effects: the actuator lag, transport delay and encoder effects of common/plant (identity
  // unless configured), as stewart-sim applies them.
  SimulatedPlatform(PlantModel model, const Vector6d& initial_pose, ExternalWrench disturbance,
                    const PlatformEffectsParams& effects, double dt)
      : model_(std::move(model)), disturbance_(disturbance), effects_(effects, dt) {
    state_.pose = initial_pose;
    CalcLegKinematics(model_.geometry, state_.pose, &legs_);
  }
  LegMeasurement ReadLegs() override { return effects_.Sense(MeasureLegs(legs_, state_)); }
  void Apply(const Vector6d& leg_forces, bool brakes, double dt) override {
    if (brakes) {
      state_.pose_dot.setZero();
      released_ = false;
    } else {
      // The actuators start in steady state with the first command after a release.
      if (!released_) effects_.Reset(leg_forces);
      released_ = true;
      state_ = StepPlantRk4(model_, state_, legs_, effects_.Actuate(leg_forces), disturbance_, dt);
    }
    CalcLegKinematics(model_.geometry, state_.pose, &legs_);
  }
  double LegForceLimit() const override { return model_.leg_force_limit; }

 private:
  PlantModel model_;
  ExternalWrench disturbance_;
  PlantState state_;
  LegKinematics legs_;
  PlatformEffects effects_;
  bool released_ = false;
};

}  // namespace stewart
