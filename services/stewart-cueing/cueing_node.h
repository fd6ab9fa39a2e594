#pragma once

// The motion-cueing node.
//
// Topics in:  stewart_platform_state (PlatformState, keep-last 1): the platform's clock
//             stewart_pose_demand (PoseDemand, keep-last 1): host demands (source "demand")
// Topics out: stewart_reference (Reference, one per platform state)
//
// Driven by the platform's clock: every PlatformState k gets the Reference for its platform
// time, so lockstep runs are deterministic. The cue is the paper's trajectory (source
// "paper", no host needed) or the demand follower of common/cueing (source "demand"); the
// platform's mode shapes it: ENGAGING blends from the parked pose to the cue over
// engage_duration, PARKING from the cue to the parked pose over park_duration, and every other
// mode holds the parked pose. When demands stop for demand_timeout the last one is held.

#include "common/config/stewart_config.h"
#include "common/dds/telemetry.h"
#include "common/service/service.h"

namespace stewart {

struct CueingRunStats {
  long long states = 0;
  long long references = 0;
  long long demands = 0;
  long long rejected_demands = 0;        // a non-finite field anywhere in the sample
  long long other_platform_demands = 0;  // for another platform: not ours, ignored
  long long demand_timeouts = 0;
  long long stalls = 0;  // the cueing's own gaps past min(demand_timeout / 2, 10 periods)
  long long vehicle_motions = 0;
  long long rejected_motions = 0;          // a non-finite field anywhere in the sample
  long long foreign_states = 0;            // states of another writer than the bound plant: refused
  long long follower_braking_steps = 0;    // demand follower steps on its braking policy
  long long follower_limit_overrides = 0;  // its guard clamped (never expected)
  long long motion_timeouts = 0;
  long long source_switches = 0;  // source "host": demand <-> washout
  long long washout_envelope_clamps = 0;
  long long tilt_rate_limited = 0;
  long long telemetry_dropped = 0;  // telemetry copies dropped (common/dds/telemetry.h)
  long long unwritten = 0;          // references whose DDS write failed
  std::vector<dds::TelemetryPublished> telemetry_published;  // the references
};

int RunCueing(const StewartConfig& config, StopSignal* stop, CueingRunStats* stats);

// The statistics file (stewart-cueing --summary): every count above, by its name.
std::string FormatCueingStatsJson(const CueingRunStats& stats);

}  // namespace stewart
