#pragma once

// The platform plant / actuator bridge node.
//
// Topics in:  stewart_actuator_cmd (ActuatorCommand, keep-last 1, deadline = command_deadline)
//             stewart_mode_request (ModeRequest, keep-last 16)
// Topics out: stewart_platform_state (PlatformState, every period)
//             stewart_platform_mode (PlatformMode, on change, transient-local)
//
// Topics in:  stewart_reference (Reference, keep-last 4): the bound cueing's, for ride-through
// Topics out: stewart_safety_event (SafetyEvent, on refusals and bindings)
//
// Each period k: the backend's encoders -> forward kinematics (warm-started from the
// prediction; re-seeded from the parked pose after a failure) -> PlatformState k -> every
// command and reference taken is offered to the safety supervisor (common/plant/
// safety_supervisor.h), which accepts only the bound controller's answer to state k (lockstep:
// the plant waits for it; real time: it must be there by the next tick) -> the supervisor's
// force (brakes, the controller's command, or the local sliding-mode law: ride-through or
// parking), limited and finite -> backend holds it for one period. SIGTERM, SIGINT and the end
// of a run park on the local law and set the brakes before the plant exits; a second signal
// sets the brakes at once.

#include <cstdint>
#include <string>
#include <vector>

#include "common/config/stewart_config.h"
#include "common/plant/plant_run_stats.h"
#include "common/service/service.h"

namespace stewart {

// Runs until the configured duration (lockstep) or a stop request; returns the exit code.
int RunPlant(const StewartConfig& config, StopSignal* stop, double wall_duration,
             PlantRunStats* stats);

}  // namespace stewart
