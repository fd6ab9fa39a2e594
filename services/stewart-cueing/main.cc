// stewart-cueing: host demands (or the paper's trajectory) -> a smooth, feasible reference.

#include <map>
#include <optional>
#include <string>

#include <spdlog/spdlog.h>

#include "common/service/service.h"
#include "services/stewart-cueing/cueing_node.h"

int main(int argc, char** argv) {
  stewart::ServiceMain service("stewart-cueing",
                               "turns host pose demands or the built-in paper trajectory into "
                               "the platform reference, driven by the platform's clock");
  std::optional<stewart::CueSource> source;
  const std::map<std::string, stewart::CueSource> sources = {
      {"paper", stewart::CueSource::kPaper},
      {"demand", stewart::CueSource::kDemand},
      {"washout", stewart::CueSource::kWashout},
      {"host", stewart::CueSource::kHost}};
  service.cli()
      .add_option("--source", source, "cue source (overrides cueing.source)")
      ->transform(CLI::CheckedTransformer(sources));
  stewart::CueingRunStats stats;
  service.WriteStatistics(
      "write run statistics (JSON) here at exit",
      [&](const stewart::StewartConfig&) { return stewart::FormatCueingStatsJson(stats); });
  return service.Run(argc, argv, [&](const stewart::StewartConfig& cfg) {
    stewart::StewartConfig c = cfg;
    if (source) c.cueing.source = *source;
    const int rc = stewart::RunCueing(c, service.stop(), &stats);
    spdlog::info("{} states answered, {} demands taken", stats.states, stats.demands);
    return rc;
  });
}
