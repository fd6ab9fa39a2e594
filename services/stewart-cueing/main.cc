// stewart-cueing: host demands (or the paper's trajectory) -> a smooth, feasible reference.

#include <fstream>

#include <spdlog/spdlog.h>

#include "common/service/service.h"
#include "common/util/json_writer.h"
#include "services/stewart-cueing/cueing_node.h"

int main(int argc, char** argv) {
  stewart::StopSignal stop;
  CLI::App app{
      "stewart-cueing: turns host pose demands or the built-in paper trajectory into "
      "the platform reference, driven by the platform's clock"};
  app.name("stewart-cueing");
  stewart::ServiceOptions options;
  stewart::AddServiceOptions(&app, &options);
  std::string summary_path, source;
  app.add_option("--source", source, "cue source (overrides cueing.source)")
      ->check(CLI::IsMember({"paper", "demand"}));
  app.add_option("--summary", summary_path, "write run statistics (JSON) here at exit");
  return stewart::RunService(&app, &options, argc, argv, [&](const stewart::StewartConfig& cfg) {
    stewart::StewartConfig c = cfg;
    if (source == "paper") c.cueing.source = stewart::CueSource::kPaper;
    if (source == "demand") c.cueing.source = stewart::CueSource::kDemand;
    stewart::CueingRunStats stats;
    const int rc = stewart::RunCueing(c, &stop, &stats);
    if (!summary_path.empty()) {
      stewart::JsonWriter w;
      w.BeginObject()
          .Key("states")
          .Value(stats.states)
          .Key("references")
          .Value(stats.references)
          .Key("demands")
          .Value(stats.demands)
          .Key("rejected_demands")
          .Value(stats.rejected_demands)
          .Key("other_platform_demands")
          .Value(stats.other_platform_demands)
          .Key("foreign_states")
          .Value(stats.foreign_states)
          .Key("follower_braking_steps")
          .Value(stats.follower_braking_steps)
          .Key("follower_limit_overrides")
          .Value(stats.follower_limit_overrides)
          .Key("demand_timeouts")
          .Value(stats.demand_timeouts)
          .Key("stalls")
          .Value(stats.stalls)
          .Key("vehicle_motions")
          .Value(stats.vehicle_motions)
          .Key("rejected_motions")
          .Value(stats.rejected_motions)
          .Key("motion_timeouts")
          .Value(stats.motion_timeouts)
          .Key("source_switches")
          .Value(stats.source_switches)
          .Key("washout_envelope_clamps")
          .Value(stats.washout_envelope_clamps)
          .Key("tilt_rate_limited")
          .Value(stats.tilt_rate_limited)
          .Key("telemetry_dropped")
          .Value(stats.telemetry_dropped);
      stewart::dds::WriteTelemetryPublished(&w, stats.telemetry_published);
      w.EndObject();
      if (!stewart::WriteSummaryFile(summary_path, w.str())) return 1;
    }
    spdlog::info("{} states answered, {} demands taken", stats.states, stats.demands);
    return rc;
  });
}
