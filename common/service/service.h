#pragma once

// Shared conventions of the stewart-* services:
//   --config FILE  --platform-id N  --domain N  --loop realtime|lockstep  --log-level L
//   --help  --version
// SIGINT and SIGTERM end a service cleanly: they are blocked in every thread and taken by a
// dedicated thread that sets the stop flag and runs the registered wake-up callbacks (which
// trigger DDS guard conditions), so blocking waits return at once. The thread keeps taking
// signals: the plant parks on the first and sets the brakes at once on a second.

#include <atomic>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/config/stewart_config.h"

namespace stewart {

class StopSignal {
 public:
  // Blocks SIGINT/SIGTERM in the calling thread (call before starting other threads).
  StopSignal();
  ~StopSignal();
  StopSignal(const StopSignal&) = delete;
  StopSignal& operator=(const StopSignal&) = delete;

  bool stop_requested() const { return stop_.load(std::memory_order_relaxed); }
  // Stop requests so far (signals and RequestStop): a second one asks for an immediate stop.
  int stop_count() const { return count_.load(std::memory_order_relaxed); }
  // Called (from the signal thread) when a stop is requested. The returned id removes it
  // again (RemoveOnStop), which an object must do before it is destroyed.
  int OnStop(std::function<void()> wake);
  void RemoveOnStop(int id);
  // Requests a stop from inside the process.
  void RequestStop();

 private:
  std::atomic<bool> stop_{false};
  std::atomic<int> count_{0};
  std::mutex mutex_;
  std::map<int, std::function<void()>> wakes_;
  int next_id_ = 0;
  struct Impl;
  Impl* impl_;
};

// Registers a wake-up with a StopSignal for the lifetime of this object (declare it after the
// things the wake-up touches, so that it is removed before they are destroyed).
class StopWake {
 public:
  StopWake(StopSignal* stop, std::function<void()> wake)
      : stop_(stop), id_(stop->OnStop(std::move(wake))) {}
  ~StopWake() { stop_->RemoveOnStop(id_); }
  StopWake(const StopWake&) = delete;
  StopWake& operator=(const StopWake&) = delete;

 private:
  StopSignal* stop_;
  int id_;
};

struct ServiceOptions {
  std::string config_path;
  long long platform_id = -1;
  long long domain = -1;
  std::string loop;
  std::string log_level = "info";
  int ready_fd = -1;             // --ready-fd: NotifyReady writes here
  std::string health_file;       // --health-file: NotifyHealthy creates it
  int standby_controllers = -1;  // --standby-controllers: service.standby_controllers
  int ownership_strength = -1;   // --ownership-strength: controller.ownership_strength
  std::string backend;           // --backend sim|udp: plant.backend
  std::string drives_address;    // --drives-address HOST:PORT: drives.address
  std::string secure_dir;        // --secure DIR: security.enabled, security.dir
  std::string identity;          // --identity NAME: security.identity
};

// Prepares the calling thread for a periodic loop: 1 ns timer slack (the default 50 µs
// slack delays every absolute-deadline wake-up), and, when priority > 0, SCHED_FIFO at that
// priority with all memory locked. Returns a description of what was applied. A refused
// SCHED_FIFO throws std::runtime_error saying what it takes (the service then exits 2): a
// configured real-time priority is never silently dropped.
std::string PrepareRealTimeThread(int priority);

// The SCHED_FIFO priority the services' loops run at: service.realtime_priority in real-time
// mode, 0 (normal scheduling) in lockstep.
int LoopPriority(const StewartConfig& config);

// Runs a program (looked up on PATH) with these arguments and waits for it: its exit status,
// or -1 when it could not be started or did not exit normally (gnuplot for the plots).
int RunProgram(const std::vector<std::string>& argv);

// A string as a gnuplot single-quoted literal ('' for each ').
std::string GnuplotQuote(const std::string& s);

// Writes a gnuplot script to `path` and runs gnuplot on it; throws std::runtime_error naming
// the script (or asking for gnuplot-nox) when either fails.
void RunGnuplotScript(const std::string& path, const std::string& script);

// Tells whoever started the service (--ready-fd N: one byte written to file descriptor N,
// which is then closed) that it has joined the DDS domain with all its readers and writers.
// stewart-launch starts the services one after the other with it, so that their participant
// indices, and with them the order in which Cyclone sends a sample to its readers, are the
// same in every run. Does nothing without --ready-fd, or after the first call. With
// Health::kNow it also marks the service healthy (NotifyHealthy); with kLater the service does
// that itself when it is (the plant: once it publishes states).
enum class Health { kNow, kLater };
void NotifyReady(Health health = Health::kNow);

// Marks the service healthy for a container health check (--health-file PATH): creates PATH
// (removed when the service starts and when it exits, so a restarted container is unhealthy
// until it is back). Does nothing without --health-file, or after the first call.
void NotifyHealthy();

// A crash report: on SIGSEGV, SIGBUS, SIGFPE, SIGILL or SIGABRT the process writes "fatal
// signal N" and the stack of the thread that took it (frames as binary(+offset), for
// `addr2line -f -C -e BINARY OFFSET`) to standard error, then dies of the same signal, so its
// exit status still says how it ended. ServiceMain::Run installs it; only async-signal-safe calls
// run in the handler (the unwinder is loaded here, beforehand).
void InstallCrashReport();

// A service's main, whole: the stop signal (SIGINT/SIGTERM taken from the moment it is
// constructed, so construct it first, before any thread), the command line with the shared
// options, logging, the config, --ready-fd and --health-file, the crash report, and the
// statistics file. A main adds its own options to cli(), then returns Run(argc, argv, body):
//
//   stewart::ServiceMain service("stewart-plant", "the motion platform ...");
//   service.cli().add_option("--duration", duration, "...");
//   PlantRunStats stats;
//   service.WriteStatistics("write run statistics (JSON) here at exit",
//                           [&](const StewartConfig&) { return FormatPlantStatsJson(stats); });
//   return service.Run(argc, argv, [&](const StewartConfig& c) {
//     return RunPlant(c, service.stop(), duration, &stats);
//   });
class ServiceMain {
 public:
  ServiceMain(const std::string& name, const std::string& description);
  ServiceMain(const ServiceMain&) = delete;
  ServiceMain& operator=(const ServiceMain&) = delete;

  CLI::App& cli() { return app_; }
  StopSignal* stop() { return &stop_; }
  // The shared options as given (valid inside the body).
  const ServiceOptions& options() const { return options_; }

  // Adds --summary FILE: once the body has returned, on every return path, `statistics`'s
  // text (JSON) is written there (none when the text is empty: the body ended before it had
  // anything to count); a failed write makes the exit status 1. Call before Run.
  void WriteStatistics(const std::string& help,
                       std::function<std::string(const StewartConfig&)> statistics);

  // Parses the command line (--help and --version exit 0, a usage error 2), sets up logging,
  // loads the config (an error names file:line and exits 2) and runs `body` with it; an
  // exception from the body is logged and exits 2.
  int Run(int argc, char** argv, const std::function<int(const StewartConfig&)>& body);

 private:
  StopSignal stop_;
  CLI::App app_;
  ServiceOptions options_;
  std::string statistics_path_;
  std::function<std::string(const StewartConfig&)> statistics_;
};

}  // namespace stewart
