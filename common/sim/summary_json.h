#pragma once

#include <string>

#include "common/sim/closed_loop.h"

namespace stewart {

// The JSON summary of a run (keys documented in docs/model.md, "stewart-sim outputs").
std::string FormatSummaryJson(const ScenarioResult& result, const ScenarioConfig& config);

}  // namespace stewart
