// stewart-recorder: every topic of the domain to an MCAP file of protobuf messages.

#include <signal.h>
#include <sys/resource.h>

#include <fstream>

#include <spdlog/spdlog.h>

#include "common/service/service.h"
#include "common/util/json_writer.h"
#include "services/stewart-recorder/recorder_node.h"

int main(int argc, char** argv) {
  stewart::StopSignal stop;
  CLI::App app{"stewart-recorder: records every topic of a DDS domain (all platforms) to MCAP"};
  app.name("stewart-recorder");
  stewart::ServiceOptions options;
  stewart::AddServiceOptions(&app, &options);
  std::string output, summary_path;
  int niceness = 0;
  app.add_option("--nice", niceness,
                 "scheduling niceness; > 0 lets the control loop go first under CPU contention "
                 "(the writers' 1000-deep history lets the recorder catch up within 1 s)")
      ->check(CLI::Range(-20, 19));
  app.add_option(
      "--output,-o", output,
      "the recording's first file, the base of its set (default: recorder.path); when the "
      "set exists, the next free run-NNNN.mcap");
  app.add_option("--summary", summary_path, "write per-topic statistics (JSON) here at exit");
  int wait_for_controllers = 0;
  app.add_option("--wait-for-controllers", wait_for_controllers,
                 "ready only once this many controllers' and the cueing's batch writers match "
                 "(stewart-launch)")
      ->check(CLI::Range(0, 4));
  // Past a file-size limit (RLIMIT_FSIZE) a write fails with EFBIG instead of killing us: the
  // writer ends the file properly and the recorder exits with a message.
  signal(SIGXFSZ, SIG_IGN);
  return stewart::RunService(&app, &options, argc, argv, [&](const stewart::StewartConfig& c) {
    if (setpriority(PRIO_PROCESS, 0, niceness) != 0)
      spdlog::warn("cannot set niceness {}", niceness);
    stewart::RecorderRunStats stats;
    const int rc = stewart::RunRecorder(c, output.empty() ? c.recorder.path : output, &stop, &stats,
                                        wait_for_controllers);
    if (!summary_path.empty()) {
      stewart::JsonWriter w;
      w.BeginObject().Key("messages").Value(stats.messages);
      w.Key("bytes").Value(static_cast<long long>(stats.bytes));
      w.Key("files").Value(stats.files).Key("last_file").Value(stats.last_file);
      w.Key("unwritten").Value(stats.unwritten).Key("error").Value(stats.error);
      w.Key("writers_seen").Value(stats.writers_seen).Key("topics").BeginObject();
      for (const auto& [name, t] : stats.topics) {
        w.Key(name).BeginObject().Key("samples").Value(t.samples).Key("lost").Value(t.lost);
        w.Key("duplicates").Value(t.duplicates).Key("restarts").Value(t.restarts);
        w.Key("already_recorded").Value(t.already_recorded);
        w.Key("second_copies").Value(t.second_copies).EndObject();
      }
      w.EndObject().EndObject();
      if (!stewart::WriteSummaryFile(summary_path, w.str())) return 1;
    }
    spdlog::info("{} messages, {} bytes", stats.messages, stats.bytes);
    return rc;
  });
}
