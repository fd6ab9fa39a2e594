#pragma once

// stewart-telemetry fidelity's reports of a recorded run's cueing fidelity
// (common/telemetry/cue_fidelity.h).

#include <string>

#include "common/telemetry/cue_fidelity.h"

namespace stewart::telemetry {

std::string FidelityText(const FidelityRun& run);
std::string FidelityJson(const FidelityRun& run);

}  // namespace stewart::telemetry
