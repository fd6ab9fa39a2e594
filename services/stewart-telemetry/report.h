#pragma once

// stewart-telemetry summary: the text and JSON reports of a recording (files and stdout only;
// the analysis itself is common/telemetry). The CSV export is csv_export.h, the comparison's
// report compare_report.h.

#include <string>
#include <vector>

#include "common/sim/closed_loop.h"
#include "common/telemetry/analysis.h"
#include "common/telemetry/recording.h"

namespace stewart::telemetry {

// The scenario the recording was made with: its embedded config, else the defaults.
ScenarioConfig RecordedScenario(const Recording& rec, std::string* note);

std::string SummaryText(const Recording& rec, const std::vector<PlatformAnalysis>& platforms);
std::string SummaryJson(const Recording& rec, const std::vector<PlatformAnalysis>& platforms,
                        const ScenarioConfig& scenario);

}  // namespace stewart::telemetry
