// stewart-controller: the task-space sliding-mode controller on DDS.

#include <fstream>

#include <spdlog/spdlog.h>

#include "common/service/service.h"
#include "common/sim/summary_json.h"
#include "services/stewart-controller/controller_node.h"

int main(int argc, char** argv) {
  stewart::StopSignal stop;
  CLI::App app{"stewart-controller: reference + measured state -> six leg forces"};
  app.name("stewart-controller");
  stewart::ServiceOptions options;
  stewart::AddServiceOptions(&app, &options);
  std::string summary_path;
  app.add_option("--summary", summary_path,
                 "write the tracking summary (stewart-sim's JSON format) here at exit");
  return stewart::RunService(&app, &options, argc, argv, [&](const stewart::StewartConfig& c) {
    stewart::ControllerRunStats stats;
    const int rc = stewart::RunController(c, &stop, &stats);
    if (!stewart::WriteSummaryFile(
            summary_path, stewart::FormatSummaryJson(stats.tracking, stewart::MakeScenarioConfig(c),
                                                     [&](stewart::JsonWriter* w) {
                                                       stewart::dds::WriteTelemetryPublished(
                                                           w, stats.telemetry_published);
                                                     })))
      return 1;
    spdlog::info(
        "{} states, {} commands, {} stale states, {} stale references, {} extrapolated references, "
        "{} law faults, {} telemetry copies dropped, {} foreign states and {} foreign references "
        "refused",
        stats.states, stats.commands, stats.stale_states, stats.stale_references,
        stats.extrapolated_references, stats.law_faults, stats.telemetry_dropped,
        stats.foreign_states, stats.foreign_references);
    return rc;
  });
}
