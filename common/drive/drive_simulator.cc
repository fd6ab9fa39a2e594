#include "common/drive/drive_simulator.h"
#include "common/util/durations.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace stewart::drive {
namespace {

void Require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("drive simulator: " + what);
}

}  // namespace

void ValidateDriveSimParams(const DriveSimParams& p) {
  ValidatePlantModel(p.plant);
  Require(std::isfinite(p.dt) && p.dt > 0.0 && p.dt <= 0.1, "dt must be in (0, 0.1] s");
  Require(p.initial_pose.allFinite(), "initial_pose must be finite");
  Require(std::isfinite(p.watchdog_timeout) && p.watchdog_timeout >= p.dt,
          "watchdog_timeout must be at least one period");
  Require(std::isfinite(p.force_bandwidth) && p.force_bandwidth >= 0.0,
          "force_bandwidth must be >= 0 Hz (0: ideal)");
  Require(std::isfinite(p.brake_deceleration) && p.brake_deceleration > 0.0,
          "brake_deceleration must be > 0 m/s^2");
  Require(std::isfinite(p.encoder_resolution) && p.encoder_resolution >= 0.0 &&
              p.encoder_resolution < 0.01,
          "encoder_resolution must be in [0, 0.01) m");
  Require(std::isfinite(p.position_kp) && p.position_kp > 0.0, "position_kp must be > 0");
  Require(std::isfinite(p.position_kd) && p.position_kd >= 0.0, "position_kd must be >= 0");
  Require(std::isfinite(p.following_error_limit) && p.following_error_limit > 0.0,
          "following_error_limit must be > 0 m");
  Require(std::isfinite(p.continuous_force) && p.continuous_force > 0.0,
          "continuous_force must be > 0 N");
  Require(std::isfinite(p.thermal_time_constant) && p.thermal_time_constant > 0.0,
          "thermal_time_constant must be > 0 s");
}

DriveSimulator::DriveSimulator(const DriveSimParams& params) : p_(params) {
  ValidateDriveSimParams(p_);
  plant_.pose = p_.initial_pose;
  CalcLegKinematics(p_.plant.geometry, plant_.pose, &legs_);
  measured_ = MeasureLegs(legs_, plant_);
}

bool DriveSimulator::WatchdogExpired(double now) const {
  return !have_setpoint_ || now - last_setpoint_time_ > p_.watchdog_timeout;
}

void DriveSimulator::CheckWatchdog(double now) {
  const bool switched_on = state_ == DriveState::kReady || state_ == DriveState::kEnabled;
  if (switched_on && WatchdogExpired(now)) {
    ++counters_.watchdog_trips;
    Trip(kStatusStoActive, now);
  }
}

DatagramFault DriveSimulator::OnSetpoint(const Setpoint& sp, std::uint64_t source, double now) {
  // The watchdog first: a setpoint arriving after the timeout comes too late to keep the
  // torque on (it cannot cancel the trip that is due), and a session after a silence starts
  // from STO or disabled, with the brakes on.
  CheckWatchdog(now);
  DatagramFault f = DatagramFault::kNone;
  const auto period_ns = SecondsToNs(p_.dt);
  // A session ends with the bridge's silence: then any sender may open the next one.
  const bool new_session = !have_setpoint_ || WatchdogExpired(now);
  const bool torque = (sp.control & kControlReleaseBrake) != 0;
  if (source != source_ && !new_session) {
    f = DatagramFault::kSource;  // the bridge served is live
  } else if (sp.platform_id != p_.platform_id) {
    f = DatagramFault::kPlatform;
  } else if (static_cast<std::int64_t>(sp.period_ns) != period_ns) {
    f = DatagramFault::kPeriod;
  } else if (torque && (sp.feedback_sequence == 0 || sp.feedback_sequence > feedback_seq_ ||
                        static_cast<double>(feedback_seq_ - sp.feedback_sequence) * p_.dt >
                            p_.watchdog_timeout)) {
    // Torque from a state older than the watchdog allows, from none, or from feedback these
    // drives never sent (their predecessor's, before a restart): refused. A setpoint with the
    // brakes on is taken whatever its feedback: it commands nothing, and it is how a bridge that
    // lost the feedback for a while (or the drives, by a restart) gets back in step.
    f = DatagramFault::kLate;
  } else {
    if (new_session) sequence_.Reset();  // a new session: its own sequence numbers
    f = sequence_.Accept(sp.sequence);
  }
  counters_.setpoints.Count(f);
  if (f != DatagramFault::kNone) return f;
  if (new_session) ++counters_.sessions;
  source_ = source;
  setpoint_ = sp;
  have_setpoint_ = true;
  last_setpoint_time_ = now;
  ApplyControlWord(sp.control);
  return f;
}

void DriveSimulator::ApplyControlWord(std::uint16_t c) {
  const bool reset_edge =
      (c & kControlFaultReset) != 0 && (previous_control_ & kControlFaultReset) == 0;
  previous_control_ = c;
  const bool switch_on = (c & kControlSwitchOn) != 0;
  const bool enable = (c & kControlEnableOperation) != 0;
  switch (state_) {
    case DriveState::kFault:
      // Only a fault that is gone can be reset (an over-temperature stays until cooled).
      if (reset_edge && (heat_.array() <= 1.0).all()) {
        state_ = DriveState::kDisabled;
        latched_ = 0;
        drive_faults_ = {};
        ++counters_.fault_resets;
      }
      break;
    case DriveState::kDisabled:
      // Switch on alone (CiA 402's "shutdown" step): a word that asks for everything at once
      // does not enable a disabled drive.
      if (switch_on && !enable) state_ = DriveState::kReady;
      break;
    case DriveState::kReady:
      if (!switch_on) {
        state_ = DriveState::kDisabled;
      } else if (enable) {
        state_ = DriveState::kEnabled;
        ++counters_.enables;
      }
      break;
    case DriveState::kEnabled:
      if (!switch_on) {
        state_ = DriveState::kDisabled;
      } else if (!enable) {
        state_ = DriveState::kReady;
      }
      break;
  }
  const bool release = state_ == DriveState::kEnabled && (c & kControlReleaseBrake) != 0;
  if (release && !brake_released_) locked_ = false;
  brake_released_ = release;
}

void DriveSimulator::Trip(std::uint16_t cause, double now) {
  state_ = DriveState::kFault;
  latched_ |= cause | kStatusStoActive;
  brake_released_ = false;
  force_.setZero();
  BrakeEvent e;
  e.t = now;
  e.since_last_setpoint = have_setpoint_ ? now - last_setpoint_time_ : -1.0;
  e.previous_step_since =
      !have_setpoint_ ? -1.0 : std::max(0.0, previous_step_time_ - last_setpoint_time_);
  e.cause = cause;
  e.leg_speed = measured_.rate.cwiseAbs().maxCoeff();
  e.stop_time = locked_ ? 0.0 : -1.0;
  e.stop_wall_time = e.stop_time;
  events_.push_back(e);
  steps_at_trip_ = counters_.steps;
  leg_rate_at_trip_ = measured_.rate;
  length_at_trip_ = legs_.length;
  previous_max_rate_ = e.leg_speed;
}

void DriveSimulator::Step(double now) {
  ++counters_.steps;
  CheckWatchdog(now);

  // The drives' force over this period.
  Vector6d target = Vector6d::Zero();
  if (brake_released_) {
    if (setpoint_.kind == SetpointKind::kForce) {
      target = setpoint_.value;
    } else {
      target =
          p_.position_kp * (setpoint_.value - measured_.length) - p_.position_kd * measured_.rate;
    }
    target = ClampLegForces(target, p_.plant.leg_force_limit, nullptr);
    if (p_.force_bandwidth > 0.0) {
      const double alpha = 1.0 - std::exp(-2.0 * std::numbers::pi * p_.force_bandwidth * p_.dt);
      force_ += alpha * (target - force_);
    } else {
      force_ = target;
    }
  } else {
    force_.setZero();
  }

  if (brake_released_) {
    plant_ = StepPlantRk4(p_.plant, plant_, legs_, force_, p_.disturbance, p_.dt);
    CalcLegKinematics(p_.plant.geometry, plant_.pose, &legs_);
  } else if (!locked_) {
    StepBrake();
  }
  measured_ = MeasureLegs(legs_, plant_);

  // Drive supervision: thermal, following error (position mode), end stops.
  const double k = p_.dt / p_.thermal_time_constant;
  std::uint16_t new_faults = 0;
  for (int i = 0; i < 6; ++i) {
    const double r = force_[i] / p_.continuous_force;
    heat_[i] += k * (r * r - heat_[i]);
    std::uint16_t bits = 0;
    if (heat_[i] > 1.0) bits |= kStatusOverTemperature;
    if (brake_released_ && setpoint_.kind == SetpointKind::kPosition &&
        std::abs(setpoint_.value[i] - measured_.length[i]) > p_.following_error_limit) {
      bits |= kStatusFollowingError;
    }
    drive_faults_[static_cast<size_t>(i)] |= bits;
    new_faults |= bits;
  }
  if (new_faults != 0 && state_ != DriveState::kFault) Trip(new_faults, now);

  // The open brake event: at rest, or still stopping.
  if (!events_.empty() && events_.back().stop_time < 0.0) {
    BrakeEvent& e = events_.back();
    e.travel = std::max(e.travel, (legs_.length - length_at_trip_).cwiseAbs().maxCoeff());
    const double max_rate = measured_.rate.cwiseAbs().maxCoeff();
    e.peak_deceleration = std::max(e.peak_deceleration, (previous_max_rate_ - max_rate) / p_.dt);
    previous_max_rate_ = max_rate;
    if (locked_) {
      e.stop_time = static_cast<double>(counters_.steps - steps_at_trip_) * p_.dt;
      e.stop_wall_time = now - e.t;
    }
  }
  ++feedback_seq_;
  previous_step_time_ = now;
}

void DriveSimulator::StepBrake() {
  // Every leg rate scaled by one factor: the fastest leg loses brake_deceleration·dt of speed.
  const Vector6d rate = MeasureLegs(legs_, plant_).rate;
  const double fastest = rate.cwiseAbs().maxCoeff();
  const double scale =
      fastest > 0.0 ? std::max(0.0, 1.0 - p_.brake_deceleration * p_.dt / fastest) : 0.0;
  Vector6d pose_dot_next = Vector6d::Zero();
  if (scale > 0.0 &&
      !CalcPoseRateFromLegRates(p_.plant.geometry, plant_.pose, scale * rate, &pose_dot_next)) {
    pose_dot_next.setZero();  // singular: hold where it is
  }
  plant_.pose += 0.5 * p_.dt * (plant_.pose_dot + pose_dot_next);
  // The pose rate at the new pose that gives exactly the scaled leg rates there (the rates at
  // the old pose, carried to the new one, would not: the legs' directions change with the pose).
  if (!pose_dot_next.isZero(0.0) &&
      !CalcPoseRateFromLegRates(p_.plant.geometry, plant_.pose, scale * rate, &pose_dot_next)) {
    pose_dot_next.setZero();
  }
  plant_.pose_dot = pose_dot_next;
  if (scale == 0.0 || pose_dot_next.isZero(0.0)) {
    plant_.pose_dot.setZero();
    locked_ = true;
  }
  CalcLegKinematics(p_.plant.geometry, plant_.pose, &legs_);
}

Feedback DriveSimulator::MakeFeedback() const {
  Feedback fb;
  fb.platform_id = p_.platform_id;
  fb.period_ns = static_cast<std::uint32_t>(SecondsToNs(p_.dt));
  fb.sequence = feedback_seq_;
  fb.answered_sequence = sequence_.newest();
  fb.state = state_;
  const std::uint16_t common =
      (state_ == DriveState::kReady ? kStatusReady : 0) |
      (state_ == DriveState::kEnabled ? kStatusReady | kStatusEnabled : 0) |
      (state_ == DriveState::kFault ? kStatusFault : 0) |
      (brake_released_ ? 0 : kStatusBrakeEngaged) | (latched_ & kStatusStoActive);
  for (int i = 0; i < 6; ++i) {
    std::uint16_t s = common | drive_faults_[static_cast<size_t>(i)];
    if (measured_.length[i] < p_.plant.geometry.leg_length_min ||
        measured_.length[i] > p_.plant.geometry.leg_length_max) {
      s |= kStatusEndStop;
    }
    fb.status[static_cast<size_t>(i)] = s;
  }
  fb.position = measured_.length;
  if (p_.encoder_resolution > 0.0) {
    for (int i = 0; i < 6; ++i) {
      fb.position[i] =
          std::round(measured_.length[i] / p_.encoder_resolution) * p_.encoder_resolution;
    }
  }
  fb.velocity = measured_.rate;
  fb.force = force_;
  return fb;
}

}  // namespace stewart::drive
