#pragma once

// stewart-telemetry compare: the text and JSON reports of two runs compared (compare.h).

#include <string>

#include "common/sim/closed_loop.h"
#include "common/telemetry/analysis.h"

namespace stewart::telemetry {

std::string ComparisonText(const RunComparison& c, const PlatformAnalysis& a,
                           const PlatformAnalysis& b);
std::string ComparisonJson(const RunComparison& c, const PlatformAnalysis& a,
                           const PlatformAnalysis& b, const ScenarioConfig& scenario);

}  // namespace stewart::telemetry
