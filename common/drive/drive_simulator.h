#pragma once

// The hardware behind the drive protocol (common/drive/drive_protocol.h): the platform's
// physics of common/plant (the same RK4, force limit and end stops), six drives with a
// first-order force loop, a setpoint watchdog that removes torque (Safe Torque Off) and sets
// the holding brakes, a brake model that stops the legs at a bounded deceleration, an i²t
// thermal model, optional encoder quantisation. Pure: the node hands it decoded setpoints with
// the time they arrived and calls Step once per period with the time now (s, any monotonic
// clock; lockstep passes platform time); no sockets, no clock of its own. docs/drives.md.
//
// Per period: watchdog (no valid setpoint for watchdog_timeout while switched on -> STO: state
// kFault, torque off at once, brakes on) -> drive force (enabled with the brake released:
// F += (F_cmd − F)·(1 − exp(−2π·bandwidth·dt)), or F = F_cmd when bandwidth is 0; otherwise 0)
// -> platform: RK4 with the drive forces, or, braked, the brake: every leg rate scaled down by
// one common factor so that the fastest leg decelerates at brake_deceleration (the platform
// stops along its line of motion, no leg faster than that), then held still (locked) -> leg
// lengths, rates, status words.

#include <cstdint>
#include <vector>

#include "common/drive/drive_protocol.h"
#include "common/plant/platform_plant.h"

namespace stewart::drive {

struct DriveSimParams {
  PlantModel plant;
  ExternalWrench disturbance;
  Vector6d initial_pose = Vector6d::Zero();  // at rest, brakes holding
  double dt = 0.001;                         // s, the drives' period
  std::uint32_t platform_id = 0;
  double watchdog_timeout = 0.005;      // s without a valid setpoint -> STO
  double force_bandwidth = 0.0;         // Hz of the first-order force loop; 0: ideal (F = F_cmd)
  double brake_deceleration = 5.0;      // m/s², of the fastest leg while the brakes stop it
  double encoder_resolution = 0.0;      // m per count; 0: exact positions
  double position_kp = 1.0e6;           // N/m, position mode's loop
  double position_kd = 2.0e4;           // N·s/m
  double following_error_limit = 0.02;  // m, position mode
  double continuous_force = 4000.0;     // N, the drive's rated continuous force (i²t)
  double thermal_time_constant = 30.0;  // s
};

// Throws std::invalid_argument naming the bad value.
void ValidateDriveSimParams(const DriveSimParams& params);

// One STO, from the trip to the legs at rest.
struct BrakeEvent {
  double t = 0.0;                     // s, when the torque went off
  double since_last_setpoint = -1.0;  // s from the last valid setpoint to the trip; -1: none
  double previous_step_since = -1.0;  // s from it to the period before the trip (<= timeout;
                                      // 0 when no period ran since that setpoint, -1: none)
  std::uint16_t cause = 0;            // status bits that tripped it (watchdog: kStatusStoActive)
  double leg_speed = 0.0;             // m/s, the fastest leg at the trip
  // From the trip to every leg at rest, -1 while still moving: in the drives' periods × dt (the
  // time the brakes acted: the physics advances dt a period), and on the clock the periods ran
  // by (longer when the machine stalled a period).
  double stop_time = -1.0;         // s
  double stop_wall_time = -1.0;    // s
  double travel = 0.0;             // m, the largest leg travel while braking
  double peak_deceleration = 0.0;  // m/s², the largest leg deceleration while braking
};

struct DriveSimCounters {
  DatagramCounters setpoints;  // by reason
  std::uint64_t steps = 0;
  std::uint64_t watchdog_trips = 0;
  std::uint64_t fault_resets = 0;
  std::uint64_t sessions = 0;  // bridges served (a restarted bridge opens a new one)
  std::uint64_t enables = 0;   // transitions to kEnabled
};

class DriveSimulator {
 public:
  explicit DriveSimulator(const DriveSimParams& params);

  // A decoded setpoint that arrived at `now` from `source` (the sender's address and port as
  // one number). The watchdog is checked first (a setpoint after the timeout does not cancel
  // the STO that is due). Then against the bridge the drives serve (kSource: the drives take
  // one bridge; another sender is refused while that bridge is live, i.e. its last setpoint was
  // taken within watchdog_timeout; after a silence the first valid setpoint, from any source,
  // opens a new session with its sequence numbers counted afresh: a restarted bridge), the
  // platform id, the period, the sequence (duplicate, out of order) and, when it asks for
  // torque (release brake), its age (kLate: computed from feedback older than
  // watchdog_timeout, from none, or from a feedback sequence these drives never sent); taken, it
  // feeds the watchdog and its control word moves the state machine one transition (disabled ->
  // ready only on switch on without enable operation). Returns why it was refused, or kNone.
  // Counted either way.
  DatagramFault OnSetpoint(const Setpoint& setpoint, std::uint64_t source, double now);
  // A datagram that did not decode (counted by `fault`).
  void OnRefused(DatagramFault fault) { counters_.setpoints.Count(fault); }

  // One period ending at `now`.
  void Step(double now);

  Feedback MakeFeedback() const;

  DriveState state() const { return state_; }
  bool brakes_engaged() const { return !brake_released_; }
  bool locked() const { return locked_; }
  const PlantState& plant_state() const { return plant_; }
  const Vector6d& drive_force() const { return force_; }
  const LegMeasurement& legs() const { return measured_; }
  const DriveSimCounters& counters() const { return counters_; }
  const std::vector<BrakeEvent>& brake_events() const { return events_; }
  std::uint64_t feedback_sequence() const { return feedback_seq_; }
  const DriveSimParams& params() const { return p_; }

 private:
  void Trip(std::uint16_t cause, double now);
  bool WatchdogExpired(double now) const;
  void CheckWatchdog(double now);  // switched on and expired: STO
  void ApplyControlWord(std::uint16_t control);
  void StepBrake();

  DriveSimParams p_;
  PlantState plant_;
  LegKinematics legs_;
  LegMeasurement measured_;
  DriveState state_ = DriveState::kDisabled;
  bool brake_released_ = false;
  bool locked_ = true;
  Vector6d force_ = Vector6d::Zero();  // N, held by the drives over the last period
  Setpoint setpoint_;                  // the newest taken
  bool have_setpoint_ = false;
  std::uint64_t source_ = 0;  // the bridge served (have_setpoint_)
  double last_setpoint_time_ = 0.0;
  std::uint16_t previous_control_ = 0;
  std::uint16_t latched_ = 0;  // fault status bits, per the chain (kStatusFollowingError, ...)
  std::array<std::uint16_t, 6> drive_faults_{};  // per drive: the bits that drive raised
  Vector6d heat_ = Vector6d::Zero();             // i²t state, 1: the rated limit
  SequenceFilter sequence_;
  std::uint64_t feedback_seq_ = 1;  // the feedback of the state now (1: the initial state)
  DriveSimCounters counters_;
  std::vector<BrakeEvent> events_;
  Vector6d leg_rate_at_trip_ = Vector6d::Zero();
  Vector6d length_at_trip_ = Vector6d::Zero();
  double previous_max_rate_ = 0.0;
  std::uint64_t steps_at_trip_ = 0;
  double previous_step_time_ = -1.0;  // `now` of the last Step; -1: none yet
};

}  // namespace stewart::drive
