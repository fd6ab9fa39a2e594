#pragma once

// The platform's mode machine, as commercial motion bases expose it. Pure: the plant calls
// StepModeMachine once per period with what it knows and applies the force source it returns.
//
//   POWER_UP --sensing ok--> IDLE --engage--> ENGAGING --engage_duration--> ENGAGED
//   ENGAGING/ENGAGED --park--> PARKING --park_duration, settled at park_pose--> IDLE
//   any --e-stop--> ESTOP (local law holds the pose where it stopped)
//   ESTOP --reset--> PARKING on the local law --settled--> IDLE
//   ENGAGING/ENGAGED/PARKING --commands stale or never started or bad--> FAULT
//   FAULT: local law ramps to park_pose over fallback_duration, then holds on the brakes; the
//          fault bits stay latched until a reset, accepted once parked.
//   forward kinematics failing in any mode --> FAULT on the brakes (no pose to control).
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
};

// Values match stewart::msg::ModeRequestKind, plus kNone.
enum class ModeRequest : std::uint8_t { kEngage = 0, kPark = 1, kEStop = 2, kReset = 3, kNone };

enum class ForceSource { kBrakes, kRemote, kLocal };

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
  double mode_since = 0.0;                 // s, platform time of the last mode change
  bool local_parking = false;              // PARKING driven by the local law (after an e-stop)
  bool command_seen = false;               // a command arrived since the last engage
  Vector6d local_from = Vector6d::Zero();  // where the local law's ramp or hold started
};

struct ModeInputs {
  double t = 0.0;  // s, platform time
  ModeRequest request = ModeRequest::kNone;
  bool sensing_ok = true;         // forward kinematics succeeded
  bool command_received = false;  // a command arrived since the last step
  bool command_fresh = false;     // the newest command is within the deadline
  bool command_bad = false;       // the newest command had a non-finite force
  Vector6d pose = Vector6d::Zero();
  Vector6d pose_dot = Vector6d::Zero();
};

struct ModeOutputs {
  ForceSource source = ForceSource::kBrakes;
  PoseReference local_reference;  // for kLocal
  bool changed = false;           // the mode or the fault bits changed this step
};

ModeMachineState InitialModeState(const ModeParams& params);

ModeOutputs StepModeMachine(const ModeParams& params, const ModeInputs& in,
                            ModeMachineState* state);

}  // namespace stewart
