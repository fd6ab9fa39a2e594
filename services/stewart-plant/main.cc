// stewart-plant: the platform on DDS: the simulated platform in-process, or the bridge to
// drives over the cyclic UDP protocol ([plant] backend, docs/drives.md).

#include <spdlog/spdlog.h>

#include "common/service/service.h"
#include "services/stewart-plant/plant_node.h"

int main(int argc, char** argv) {
  stewart::ServiceMain service("stewart-plant",
                               "the motion platform behind one actuator interface; publishes "
                               "PlatformState from its leg sensors and forward kinematics");
  double duration = 0.0;
  service.cli()
      .add_option("--duration", duration, "real time: stop after this many wall seconds")
      ->check(CLI::NonNegativeNumber);
  stewart::PlantRunStats stats;
  service.WriteStatistics(
      "write run statistics (JSON) here at exit",
      [&](const stewart::StewartConfig&) { return stewart::FormatPlantStatsJson(stats); });
  return service.Run(argc, argv, [&](const stewart::StewartConfig& c) {
    const int rc = stewart::RunPlant(c, service.stop(), duration, &stats);
    spdlog::info("{} steps, {} overruns, faults 0x{:x}", stats.steps, stats.overruns, stats.faults);
    return rc;
  });
}
