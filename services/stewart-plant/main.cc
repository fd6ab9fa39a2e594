// stewart-plant: the platform on DDS: the simulated platform in-process, or the bridge to
// drives over the cyclic UDP protocol ([plant] backend, docs/drives.md).

#include <fstream>

#include <spdlog/spdlog.h>

#include "common/service/service.h"
#include "services/stewart-plant/plant_node.h"

int main(int argc, char** argv) {
  stewart::StopSignal stop;
  CLI::App app{
      "stewart-plant: the motion platform behind one actuator interface; publishes "
      "PlatformState from its leg sensors and forward kinematics"};
  app.name("stewart-plant");
  stewart::ServiceOptions options;
  stewart::AddServiceOptions(&app, &options);
  double duration = 0.0;
  std::string summary_path;
  app.add_option("--duration", duration, "real time: stop after this many wall seconds")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--summary", summary_path, "write run statistics (JSON) here at exit");
  return stewart::RunService(&app, &options, argc, argv, [&](const stewart::StewartConfig& c) {
    stewart::PlantRunStats stats;
    const int rc = stewart::RunPlant(c, &stop, duration, &stats);
    if (!stewart::WriteSummaryFile(summary_path, stewart::FormatPlantStatsJson(stats))) return 1;
    spdlog::info("{} steps, {} overruns, faults 0x{:x}", stats.steps, stats.overruns, stats.faults);
    return rc;
  });
}
