#pragma once

#include <functional>
#include <string>

#include "common/sim/closed_loop.h"
#include "common/util/json_writer.h"

namespace stewart {

// The JSON summary of a run (keys documented in docs/model.md, "stewart-sim outputs");
// `more` may add keys of its own at the end (the controller service: what it published).
std::string FormatSummaryJson(const ScenarioResult& result, const ScenarioConfig& config,
                              const std::function<void(JsonWriter*)>& more = {});

}  // namespace stewart
