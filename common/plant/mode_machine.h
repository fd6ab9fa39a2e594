#pragma once

// The platform's mode machine, as commercial motion bases expose it. Pure: the safety
// supervisor (common/plant/safety_supervisor.h) calls StepModeMachine once per period with what
// it knows and applies the force source it returns. Requests reach it already filtered by the
// supervisor's interlocks (ENGAGE only with a bound controller and cueing, RESET only braked).
//
//   POWER_UP --sensing ok--> IDLE --engage--> ENGAGING --engage_duration--> ENGAGED
//   ENGAGING/ENGAGED --park--> PARKING --park_duration, settled at park_pose--> IDLE
//   any --e-stop--> ESTOP: the local law brings the platform from where it was to park_pose over
//          fallback_duration, then the brakes hold it (IEC 60204-1 stop category 1)
//   ESTOP, braked --reset--> IDLE
//   ENGAGING/ENGAGED/PARKING --commands stale or never started or bad--> FAULT
//   FAULT: local law ramps to park_pose over fallback_duration, then holds on the brakes; the
//          fault bits stay latched until a reset, accepted once braked.
//   forward kinematics failing in any mode --> FAULT on the brakes (no pose to control), which
//          stay on, even when sensing recovers, until a reset: then PARKING on the local law
//          from where the brakes held it (the pose is trusted again) --settled--> IDLE.
//   the drives reporting STO or a fault, or silent, in any mode --> FAULT on the brakes (the
//          drives cannot apply a force), latched as the FK fault is: a reset, once the drives
//          are clear again, parks on the local law from where the brakes stopped it --> IDLE.
//   stop (SIGTERM, end of a run): ENGAGING/ENGAGED/PARKING --> PARKING on the local law over
//          park_duration --settled--> IDLE; an engage is no longer taken (category 1 stop).
//
// Force sources: kBrakes (drives off, brakes on: the platform does not move), kRemote (the
// controller's ActuatorCommand), kLocal (the plant's own sliding-mode law on local_reference).

#include <cstdint>

#include "common/math/types.h"
#include "common/trajectory/reference.h"

namespace stewart {

// Values match stewart::msg::PlatformModeKind in idl/stewart.idl.
enum class PlatformMode : std::uint8_t {
  kPowerUp = 0,
  kIdle = 1,
  kEngaging = 2,
  kEngaged = 3,
  kParking = 4,
  kFault = 5,
  kEStop = 6,
};
const char* ToString(PlatformMode mode);

enum FaultBits : std::uint32_t {
  kFaultCommandTimeout = 1u << 0,  // actuator commands stopped (deadline)
  kFaultNeverStarted = 1u << 1,    // no command within startup_timeout of engaging
  kFaultForwardKinematics = 1u << 2,
  kFaultBadCommand = 1u << 3,  // a non-finite leg force was commanded
  kFaultEStop = 1u << 4,
  kFaultDrive = 1u << 5,  // the drives report STO or a fault, or their feedback stopped
};

// Values match stewart::msg::ModeRequestKind, plus kNone.
enum class ModeRequest : std::uint8_t { kEngage = 0, kPark = 1, kEStop = 2, kReset = 3, kNone };

// A request's wire value (ModeRequest.request) as a ModeRequest; kNone when out of range.
ModeRequest ModeRequestFromWire(std::int64_t value);
// Of two requests in one period, the one that wins: e-stop > reset > park > engage > none.
ModeRequest MoreUrgent(ModeRequest a, ModeRequest b);

enum class ForceSource { kBrakes, kRemote, kLocal };

// The modes in which the remote controller's commands may drive the platform: ENGAGING,
// ENGAGED and PARKING (whether the local law parks it instead is ModeMachineState's
// local_parking; SafetySupervisor::RemoteInCharge says both).
bool IsRemoteMode(PlatformMode mode);

struct ModeParams {
  bool start_engaged = false;      // simulation convenience: start in ENGAGED at t = 0
  double engage_duration = 3.0;    // s
  double park_duration = 4.0;      // s
  double fallback_duration = 5.0;  // s
  double startup_timeout = 5.0;    // s
  Vector6d park_pose = Vector6d::Zero();
  double settle_position = 0.002;  // m, rad
  double settle_velocity = 0.002;  // m/s, rad/s
};

struct ModeMachineState {
  PlatformMode mode = PlatformMode::kPowerUp;
  std::uint32_t faults = 0;
  double mode_since = 0.0;     // s, platform time of the last mode change
  bool local_parking = false;  // PARKING driven by the local law (reset, stop)
  bool command_seen = false;   // a command arrived since the last engage
  double engaged_at = 0.0;     // s, platform time of the last engage
  bool braked = false;         // ESTOP/FAULT: parked by the local law, on the brakes until a reset
  Vector6d local_from = Vector6d::Zero();  // where the local law's ramp or hold started
};

struct ModeInputs {
  double t = 0.0;  // s, platform time
  ModeRequest request = ModeRequest::kNone;
  bool sensing_ok = true;         // forward kinematics succeeded
  bool drives_ok = true;          // the drives answer and report no fault (or STO)
  bool command_received = false;  // a command arrived since the last step
  bool command_fresh = false;     // the newest command is within the deadline
  bool command_bad = false;       // the bound controller commanded a non-finite force
  bool stop = false;              // a controlled stop is under way (SIGTERM, end of the run)
  Vector6d pose = Vector6d::Zero();
  Vector6d pose_dot = Vector6d::Zero();
};

struct ModeOutputs {
  ForceSource source = ForceSource::kBrakes;
  PoseReference local_reference;  // for kLocal
  // The mode or the fault bits changed this step, or a mode was entered again (a stop taking
  // a controller's PARKING over onto the local law).
  bool changed = false;
};

ModeMachineState InitialModeState(const ModeParams& params);

ModeOutputs StepModeMachine(const ModeParams& params, const ModeInputs& in,
                            ModeMachineState* state);

}  // namespace stewart
