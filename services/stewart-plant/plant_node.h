#pragma once

// The platform plant / actuator bridge node.
//
// Topics in:  stewart_actuator_cmd (ActuatorCommand, keep-last 1, deadline = command_deadline)
//             stewart_mode_request (ModeRequest, keep-last 16)
// Topics out: stewart_platform_state (PlatformState, every period)
//             stewart_platform_mode (PlatformMode, on change, transient-local)
//
// Each period k: the backend's encoders -> forward kinematics (warm-started from the
// prediction) -> PlatformState k -> the command answering it (lockstep: wait for it;
// real time: the newest one at the next tick) -> mode machine -> force source (brakes, the
// controller's command, or the local sliding-mode law parking the platform) -> force limits ->
// backend holds it for one period.

#include <cstdint>
#include <string>
#include <vector>

#include "common/config/stewart_config.h"
#include "common/service/service.h"
#include "common/util/latency_histogram.h"

namespace stewart {

struct PlantRunStats {
  std::int64_t steps = 0;
  double platform_time = 0.0;
  double loop_wall_time = 0.0;  // s of wall clock in the loop (after discovery)
  std::int64_t overruns = 0;    // real time: ticks whose work ended after the next tick
  LatencyHistogram jitter_us;   // real time: wake-up minus deadline, per tick (µs)
  std::uint32_t dds_missed_deadlines = 0;
  std::uint64_t telemetry_dropped = 0;  // telemetry copies dropped (common/dds/telemetry.h)
  std::int64_t lockstep_retries = 0;
  std::uint32_t faults = 0;
  std::int64_t commands = 0;
  std::int64_t stale_commands = 0;        // commands answering an older state than the last one
  double fault_detect_latency = -1.0;     // s from the last command to the fault, -1: none
  long long fault_detect_ticks = -1;      // ticks from the last command to the fault
  double fault_previous_tick_age = -1.0;  // s, the command age one tick before the fault
  double peak_applied_force = 0.0;
  std::int64_t nonfinite_forces = 0;
  int fk_max_iterations = 0;
  double fk_max_residual = 0.0;
  std::vector<std::pair<double, std::string>> mode_changes;  // (platform time, mode)
};

// Runs until the configured duration (lockstep) or a stop request; returns the exit code.
int RunPlant(const StewartConfig& config, StopSignal* stop, double wall_duration,
             PlantRunStats* stats);

std::string FormatPlantStatsJson(const PlantRunStats& stats);

}  // namespace stewart
