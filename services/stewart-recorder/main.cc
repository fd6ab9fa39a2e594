// stewart-recorder: every topic of the domain to an MCAP file of protobuf messages.

#include <signal.h>
#include <sys/resource.h>

#include <spdlog/spdlog.h>

#include "common/service/service.h"
#include "services/stewart-recorder/recorder_node.h"

int main(int argc, char** argv) {
  stewart::ServiceMain service("stewart-recorder",
                               "records every topic of a DDS domain (all platforms) to MCAP");
  std::string output;
  int niceness = 0;
  service.cli()
      .add_option("--nice", niceness,
                  "scheduling niceness; > 0 lets the control loop go first under CPU contention "
                  "(the writers' 1000-deep history lets the recorder catch up within 1 s)")
      ->check(CLI::Range(-20, 19));
  service.cli().add_option(
      "--output,-o", output,
      "the recording's first file, the base of its set (default: recorder.path); when the "
      "set exists, the next free run-NNNN.mcap");
  int wait_for_controllers = 0;
  service.cli()
      .add_option("--wait-for-controllers", wait_for_controllers,
                  "ready only once this many controllers' and the cueing's batch writers match "
                  "(stewart-launch)")
      ->check(CLI::Range(0, 4));
  stewart::RecorderRunStats stats;
  service.WriteStatistics(
      "write per-topic statistics (JSON) here at exit",
      [&](const stewart::StewartConfig&) { return stewart::FormatRecorderStatsJson(stats); });
  // Past a file-size limit (RLIMIT_FSIZE) a write fails with EFBIG instead of killing us: the
  // writer ends the file properly and the recorder exits with a message.
  signal(SIGXFSZ, SIG_IGN);
  return service.Run(argc, argv, [&](const stewart::StewartConfig& c) {
    if (setpriority(PRIO_PROCESS, 0, niceness) != 0)
      spdlog::warn("cannot set niceness {}", niceness);
    const int rc = stewart::RunRecorder(c, output.empty() ? c.recorder.path : output,
                                        service.stop(), &stats, wait_for_controllers);
    spdlog::info("{} messages, {} bytes", stats.messages, stats.bytes);
    return rc;
  });
}
