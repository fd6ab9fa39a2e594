#pragma once

// stewart-telemetry fidelity: the cueing-fidelity measures of a recorded run. The aircraft's
// motion is the recorded VehicleMotion stream; what the pilot felt comes from the recorded
// platform states (the pose the plant sensed, forward kinematics of its legs), at the pilot
// position of the recorded config.

#include <string>

#include "common/cueing/fidelity.h"
#include "common/telemetry/recording.h"

namespace stewart::telemetry {

struct FidelityRun {
  FidelityReport report;
  double duration = 0.0;  // s of platform time compared
  bool ok = false;
  std::string error;
};

// For each platform state (in order), the demanded motion is the newest VehicleMotion
// published before it (the cueing's hold; publish times are the writers' wall clocks: one
// host, or hosts with synchronised clocks), the felt motion is that of the states' poses.
// dt: the platform period.
FidelityRun AnalyseFidelity(const PlatformData& data, double dt, const Eigen::Vector3d& pilot_P,
                            const FidelityParams& params);

std::string FidelityText(const FidelityRun& run);
std::string FidelityJson(const FidelityRun& run);

}  // namespace stewart::telemetry
