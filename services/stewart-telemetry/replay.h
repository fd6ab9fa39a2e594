#pragma once

// stewart-telemetry replay: publishes a recording's host inputs (PoseDemand, VehicleMotion,
// ModeRequest) onto a DDS domain again, so that a flight can be re-run against a changed
// controller and compared.
//
//   real time (default): each input at its recorded receive time, relative to the first,
//     divided by --speed;
//   --lockstep: for a lockstep deployment whose cueing has host_lockstep = true. Each pose
//     demand carries the platform time at which the recorded run's cueing first applied it
//     (Reference.demand_seq), demands that never took effect are left out, and the stream
//     ends with a demand at platform_time = +inf; the cueing waits for the stream, so the
//     replayed run applies every demand at the same step as the recorded one and reproduces
//     it exactly. Vehicle motion and mode requests are sent when the platform's clock passes
//     the platform time at which they were recorded.

#include <string>

#include <CLI/CLI.hpp>

#include "common/telemetry/recording.h"

namespace stewart::telemetry {

struct ReplayOptions {
  long long domain = 0;
  long long platform_id = -1;  // -1: the recorded ids
  bool lockstep = false;
  double speed = 1.0;
  int wait_readers = 2;        // demand readers to match before starting (cueing, recorder)
  double wait_timeout = 10.0;  // s
  double run_timeout = 600.0;  // s (lockstep: the platform must get through the schedule)
  std::string secure_dir;      // DDS Security with this site PKI (docs/security.md)
  std::string identity;        // its identity there ("": replay-<platform>)
};

void AddReplayOptions(CLI::App* app, ReplayOptions* options);

// Returns the exit code: 0 done, 1 nothing to replay or the deployment did not follow.
int RunReplay(const Recording& rec, const ReplayOptions& options);

}  // namespace stewart::telemetry
