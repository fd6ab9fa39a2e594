#pragma once

// The sliding-mode controller node.
//
// Topics in:  stewart_platform_state (PlatformState, keep-last 1)
//             stewart_reference (Reference, keep-last 1)
// Topics out: stewart_actuator_cmd (ActuatorCommand, one per state it answers)
//             stewart_controller_status (ControllerStatus, one per state)
//
// On each new PlatformState: take the reference for it (lockstep: wait for the one answering
// this state; real time: the newest), refuse to command when the state is older than
// state_max_age (wall clock) or the reference is more than reference_max_age away from the
// state's platform time, run the configured law (CalcControlLaw), publish the command and the
// status. A non-OK law (NaN input, singular J) publishes the status only: no command.

#include <string>

#include "common/config/stewart_config.h"
#include "common/dds/telemetry.h"
#include "common/service/service.h"
#include "common/sim/closed_loop.h"

namespace stewart {

struct ControllerRunStats {
  ScenarioResult tracking;  // tracking metrics over the states it answered
  long long states = 0;
  long long commands = 0;
  long long stale_states = 0;
  long long stale_references = 0;
  long long extrapolated_references = 0;  // answered on the newest reference carried on
  long long law_faults = 0;
  long long telemetry_dropped = 0;  // telemetry copies dropped (common/dds/telemetry.h)
  long long unwritten = 0;          // commands and statuses whose DDS write failed
  std::vector<dds::TelemetryPublished> telemetry_published;  // commands and statuses
  long long foreign_states = 0;      // states of another writer than the bound plant: refused
  long long foreign_references = 0;  // references of another writer than the bound cueing
};

int RunController(const StewartConfig& config, StopSignal* stop, ControllerRunStats* stats);

}  // namespace stewart
