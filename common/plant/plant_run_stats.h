#pragma once

// What a plant run did: the stewart-plant service's statistics, filled by its node as it runs,
// and the statistics file they make (stewart-plant --summary; docs/service.md).

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "common/math/types.h"
#include "common/plant/safety_supervisor.h"
#include "common/util/latency_histogram.h"
#include "common/util/telemetry_published.h"

namespace stewart {

struct PlantRunStats {
  std::int64_t steps = 0;
  double platform_time = 0.0;
  double loop_wall_time = 0.0;  // s of wall clock in the loop (after discovery)
  std::int64_t overruns = 0;    // real time: ticks whose work ended after the next tick
  LatencyHistogram jitter_us;   // real time: wake-up minus deadline, per tick (µs)
  // Real time: state k published -> the controller's command for it handed to the backend
  // (µs); the UDP backend adds its own setpoint -> applied by the drives (docs/drives.md).
  LatencyHistogram state_to_apply_us;
  std::uint32_t dds_missed_deadlines = 0;
  std::uint64_t telemetry_dropped = 0;  // telemetry copies dropped (common/dds/telemetry.h)
  std::vector<TelemetryPublished> telemetry_published;  // the states
  std::int64_t lockstep_retries = 0;
  std::uint32_t faults = 0;
  std::int64_t commands = 0;                 // accepted by the safety supervisor
  SupervisorCounters supervisor;             // refusals by reason, ride-through, ...
  std::vector<std::string> foreign_writers;  // GUIDs of writers refused as foreign
  std::uint64_t events_unwritten = 0;        // SafetyEvents the writer refused
  std::uint64_t states_unwritten = 0;        // PlatformStates whose DDS write failed
  std::int64_t fk_failures = 0;              // ticks whose forward kinematics failed
  std::string final_mode;
  Vector6d final_pose = Vector6d::Zero();
  Vector6d final_pose_dot = Vector6d::Zero();
  bool braked_at_exit = false;            // parked (or stopped) and braked when the plant exited
  double stop_park_time = -1.0;           // s from the stop request to parked and braked, -1: none
  bool stop_immediate = false;            // brakes set without the park (second signal, timeout)
  double fault_detect_latency = -1.0;     // s from the last command to the fault on the plant's
                                          // own clock (its stalls excused), -1: none
  long long fault_detect_ticks = -1;      // ticks from the last command to the fault
  double fault_previous_tick_age = -1.0;  // s, the command age one tick before the fault
  double peak_applied_force = 0.0;
  int fk_max_iterations = 0;
  double fk_max_residual = 0.0;
  std::vector<std::pair<double, std::string>> mode_changes;  // (platform time, mode)
  std::string backend_json;  // the actuator backend's statistics (a JSON object)
};

// The statistics file: every figure above by its name, the supervisor's refusals by reason.
std::string FormatPlantStatsJson(const PlantRunStats& stats);

}  // namespace stewart
