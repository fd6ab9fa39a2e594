// stewart-controller: the task-space sliding-mode controller on DDS.

#include <spdlog/spdlog.h>

#include "common/service/service.h"
#include "common/sim/summary_json.h"
#include "services/stewart-controller/controller_node.h"

int main(int argc, char** argv) {
  stewart::ServiceMain service("stewart-controller",
                               "reference + measured state -> six leg forces");
  stewart::ControllerRunStats stats;
  service.WriteStatistics(
      "write the tracking summary (stewart-sim's JSON format) here at exit",
      [&](const stewart::StewartConfig& c) {
        return stewart::FormatSummaryJson(
            stats.tracking, stewart::MakeScenarioConfig(c), [&](stewart::JsonWriter* w) {
              stewart::dds::WriteTelemetryPublished(w, stats.telemetry_published);
              w->Key("unwritten").Value(stats.unwritten);
            });
      });
  return service.Run(argc, argv, [&](const stewart::StewartConfig& c) {
    const int rc = stewart::RunController(c, service.stop(), &stats);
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
