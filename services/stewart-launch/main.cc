// stewart-launch: the loopback deployment. Starts the controller, cueing, recorder and plant on
// one DDS domain, each once the one before is on the domain (the plant starts its loop only
// once it has discovered its peers), runs the scenario for the given time (real time) or to
// its end (lockstep) or until interrupted,
// stops the processes cleanly (SIGTERM; SIGKILL after a grace period), and prints the run's
// summary: tracking error per axis, samples per topic, missed deadlines.
//
// Outputs in --out DIR: <service>.log, <service>.json (each service's statistics),
// run.mcap (the recording) and summary.json (all of it in one object).
// --netns SERVICE=NETNS runs a service in a network namespace (several hosts on one machine:
// tests/integration/netns_test.sh, docs/deploy.md).
// --backend udp: the plant drives stewart-drive-sim over the cyclic UDP protocol on
// --drives-address (docs/drives.md); drive-sim.log, drive-sim.json.

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <thread>

#include <spdlog/spdlog.h>

#include "common/mcap/file_set.h"
#include "common/security/identity.h"
#include "common/service/child_process.h"
#include "common/service/service.h"
#include "services/stewart-launch/run_summary.h"

namespace {

struct Child {
  std::string name;
  std::string netns{};  // --netns: the network namespace it runs in ("": the launcher's)
  std::optional<stewart::ChildProcess> process{};

  // Reaps it if it has ended: true once it has (or when it was never started).
  bool Ended() { return !process || !process->running(); }
  // True the first time its end is seen (not when an earlier call saw it).
  bool JustEnded() { return process && !process->status() && !process->running(); }
  // Whether its end has been seen (without looking again).
  bool ended() const { return process && process->status(); }
  pid_t pid() const { return process ? process->pid() : -1; }
  bool ok() const { return ended() && process->status()->success(); }
  std::string ExitText() const { return ended() ? process->status()->Text() : "?"; }
};

// The child's end of its ready pipe (--ready-fd).
constexpr int kReadyFd = 3;

std::chrono::milliseconds Millis(double s) {
  return std::chrono::milliseconds(static_cast<long long>(s * 1000.0));
}

// Starts a service (output in `log`) and waits (up to timeout_s) until it reports that it is
// on the DDS domain (NotifyReady), has died, or the launcher is stopped. Sequential start-up
// gives every run the same participant indices: Cyclone sends a sample to its readers in the
// order of their ports, so the controller, started first, gets each platform state before the
// cueing.
void StartInOrder(Child* c, const std::string& exe, std::vector<std::string> args,
                  const std::string& log, double timeout_s, const stewart::StopSignal& stop) {
  args.insert(args.begin(), exe);
  args.insert(args.end(), {"--ready-fd", std::to_string(kReadyFd)});
  c->process.emplace(
      args, stewart::ChildProcessOptions{.log_path = log, .netns = c->netns, .ready_fd = kReadyFd});
  const bool ready =
      c->process->WaitReady(Millis(timeout_s), [&] { return stop.stop_requested(); });
  if (!ready && !c->Ended()) {
    spdlog::warn("{} not ready after {} s; starting the others anyway", c->name, timeout_s);
  }
}

// SIGTERM, then SIGKILL after the grace period.
void Stop(Child* c, double grace_s) {
  if (!c->process) return;
  bool killed = false;
  c->process->Stop(Millis(grace_s), &killed);
  if (killed) spdlog::warn("{} did not stop within {} s: killed it", c->name, grace_s);
}

}  // namespace

int main(int argc, char** argv) {
  stewart::ServiceMain launch("stewart-launch",
                              "runs the four-process loopback deployment and prints its summary");
  CLI::App& app = launch.cli();
  const stewart::ServiceOptions& options = launch.options();
  const stewart::StopSignal& stop = *launch.stop();
  std::string out_dir = "stewart-run", bin_dir = STEWART_SERVICES_DIR, dds_config;
  double duration = 0.0;
  bool keep_going = false;
  app.add_flag("--keep-going", keep_going,
               "a service that dies does not end the run (fault-injection tests)");
  app.add_option("--out", out_dir, "directory for logs, statistics and the recording");
  app.add_option("--duration", duration,
                 "real time: run this many seconds (0: until interrupted); lockstep runs the "
                 "config's scenario.duration")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--bin-dir", bin_dir, "where the stewart-* service executables are");
  app.add_option("--dds-config", dds_config,
                 "Cyclone DDS XML (default: $CYCLONEDDS_URI, else deploy/cyclonedds-loopback.xml)");
  std::vector<std::string> netns_options;
  app.add_option("--netns", netns_options,
                 "SERVICE=NETNS: run plant, controller, controller-standby-N, cueing or recorder "
                 "in network namespace NETNS (ip netns; several hosts on one machine)");
  return launch.Run(argc, argv, [&](const stewart::StewartConfig& c) {
    if (!dds_config.empty()) {
      setenv("CYCLONEDDS_URI", ("file://" + dds_config).c_str(), 1);
    } else if (getenv("CYCLONEDDS_URI") == nullptr) {
      setenv("CYCLONEDDS_URI", "file://" STEWART_SOURCE_DIR "/deploy/cyclonedds-loopback.xml", 1);
    }
    const bool lockstep = c.service.loop == stewart::LoopMode::kLockstep;
    std::vector<std::string> common_args;
    if (!options.config_path.empty()) common_args = {"--config", options.config_path};
    common_args.insert(
        common_args.end(),
        {"--backend", c.plant_backend == stewart::PlantBackend::kUdp ? "udp" : "sim",
         "--drives-address", c.drives.address, "--domain", std::to_string(c.service.domain),
         "--platform-id", std::to_string(c.service.platform_id), "--loop",
         lockstep ? "lockstep" : "realtime", "--log-level", options.log_level,
         "--standby-controllers", std::to_string(c.service.standby_controllers)});
    if (c.security.enabled) {
      common_args.insert(common_args.end(), {"--secure", c.security.dir});
    }
    // Secured, each service runs as its own identity (whatever security.identity the shared
    // config names): checked here first, so that a bad file stops the launch before any
    // service starts.
    auto identity = [&](const std::string& role, int standby = 0) {
      std::string name = stewart::security::DefaultIdentity(role, c.service.platform_id);
      if (standby > 0) name += "-standby-" + std::to_string(standby);
      return name;
    };
    auto args = [&](std::vector<std::string> extra, const std::string& id) {
      std::vector<std::string> a = common_args;
      if (c.security.enabled) a.insert(a.end(), {"--identity", id});
      a.insert(a.end(), extra.begin(), extra.end());
      return a;
    };
    if (c.security.enabled) {
      std::vector<std::string> ids = {identity("recorder"), identity("controller"),
                                      identity("cueing"), identity("plant")};
      for (int i = 1; i <= c.service.standby_controllers; ++i) {
        ids.push_back(identity("controller", i));
      }
      for (const auto& id : ids) {
        stewart::dds::ParticipantOptions checked;  // what each service will check again
        try {
          stewart::security::Secure(&checked, c.security.dir, id, c.security.plugin_dir);
        } catch (const std::runtime_error& e) {
          spdlog::error("--secure {}: {}", c.security.dir, e.what());
          return 2;
        }
      }
    }
    // The build tree's layout (BIN/<name>/<name>), else an installed one (BIN/<name>: the image).
    auto exe = [&](const std::string& n) {
      const std::string built = bin_dir + "/" + n + "/" + n;
      return std::filesystem::exists(built) ? built : bin_dir + "/" + n;
    };
    const std::string d = out_dir + "/";

    std::vector<Child> kids;
    for (const char* n :
         {"stewart-recorder", "stewart-controller", "stewart-cueing", "stewart-plant"}) {
      kids.push_back({n});
    }
    // [plant] backend = "udp" (--backend udp): the drive simulator is the hardware behind the
    // plant, started first and stopped last.
    const bool drives = c.plant_backend == stewart::PlantBackend::kUdp;
    Child drive{"stewart-drive-sim"};
    // Hot standbys (--standby-controllers N): controllers 2 .. N + 1, each one ownership
    // strength below the one before, after the primary in kids.
    const int standbys = c.service.standby_controllers;
    for (int i = 1; i <= standbys; ++i) {
      kids.push_back({"stewart-controller-standby-" + std::to_string(i)});
    }
    for (const auto& o : netns_options) {
      const size_t eq = o.find('=');
      const std::string service = o.substr(0, eq),
                        ns = eq == std::string::npos ? "" : o.substr(eq + 1);
      Child* kid = nullptr;
      for (auto& k : kids) {
        if (k.name == "stewart-" + service) kid = &k;
      }
      if (drives && service == "drive-sim") kid = &drive;
      if (kid == nullptr || ns.empty()) {
        spdlog::error(
            "--netns {}: expected SERVICE=NETNS with SERVICE one of plant, controller, "
            "cueing, recorder, controller-standby-1..{}{}",
            o, standbys, drives ? ", drive-sim" : "");
        return 2;
      }
      const bool name_ok = ns.find_first_not_of(
                               "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                               "0123456789._-") == std::string::npos &&
                           ns[0] != '.';
      if (!name_ok || !std::filesystem::exists("/run/netns/" + ns)) {
        spdlog::error("--netns {}: no network namespace {} (/run/netns/{}; ip netns add {})", o, ns,
                      ns, ns);
        return 2;
      }
      kid->netns = ns;
    }
    std::filesystem::create_directories(out_dir);
    // A new run in this directory: the previous run's recording goes with its logs (the
    // recorder would otherwise continue its set, and the set would be two runs).
    for (const int index : stewart::mcap::FileSetIndices(d + "run.mcap")) {
      std::error_code ec;
      std::filesystem::remove(stewart::mcap::FileSetPath(d + "run.mcap", index), ec);
    }
    // Controllers first, then cueing, recorder, plant (which waits for its peers).
    const double ready_timeout = c.service.startup_timeout;
    const int strength = c.controller.ownership_strength;
    if (drives) {
      std::vector<std::string> drive_args = {"--summary", d + "drive-sim.json"};
      if (!lockstep && duration > 0.0) {
        // Beyond the plant's run and its park: the drives outlive the bridge, as hardware does.
        drive_args.insert(drive_args.end(),
                          {"--duration", std::to_string(duration + c.service.startup_timeout +
                                                        c.modes.park_duration +
                                                        c.modes.fallback_duration + 30.0)});
      }
      StartInOrder(&drive, exe("stewart-drive-sim"), args(drive_args, identity("plant")),
                   d + "drive-sim.log", ready_timeout, stop);
    }
    StartInOrder(
        &kids[1], exe("stewart-controller"),
        args({"--summary", d + "controller.json", "--ownership-strength", std::to_string(strength)},
             identity("controller")),
        d + "controller.log", ready_timeout, stop);
    for (int i = 1; i <= standbys; ++i) {
      Child& k = kids[static_cast<size_t>(3 + i)];
      const std::string n = k.name.substr(8);  // "controller-standby-i"
      StartInOrder(&k, exe("stewart-controller"),
                   args({"--summary", d + n + ".json", "--ownership-strength",
                         std::to_string(std::max(0, strength - i))},
                        identity("controller", i)),
                   d + n + ".log", ready_timeout, stop);
    }
    StartInOrder(&kids[2], exe("stewart-cueing"),
                 args({"--summary", d + "cueing.json"}, identity("cueing")), d + "cueing.log",
                 ready_timeout, stop);
    StartInOrder(&kids[0], exe("stewart-recorder"),
                 args({"--output", d + "run.mcap", "--summary", d + "recorder.json",
                       "--wait-for-controllers", std::to_string(1 + standbys)},
                      identity("recorder")),
                 d + "recorder.log", ready_timeout, stop);
    std::vector<std::string> plant_extra = {"--summary", d + "plant.json"};
    if (!lockstep && duration > 0.0) {
      plant_extra.insert(plant_extra.end(), {"--duration", std::to_string(duration)});
    }
    StartInOrder(&kids[3], exe("stewart-plant"), args(plant_extra, identity("plant")),
                 d + "plant.log", ready_timeout, stop);
    stewart::NotifyReady();  // the deployment is up (--ready-fd of the launcher itself)
    {
      std::ofstream pids(d + "pids.txt");
      for (const auto& k : kids) pids << k.name << ' ' << k.pid() << '\n';
      if (drives) pids << drive.name << ' ' << drive.pid() << '\n';
    }
    spdlog::info("started recorder {}, controller {}, cueing {}, plant {} on domain {} ({})",
                 kids[0].pid(), kids[1].pid(), kids[2].pid(), kids[3].pid(), c.service.domain,
                 lockstep ? "lockstep" : "real time");

    // Run until the plant ends (scenario done, duration over) or we are interrupted; a
    // service that dies early ends the run.
    bool early_death = false;
    while (!stop.stop_requested()) {
      if (kids[3].Ended()) break;
      for (size_t i = 0; i < kids.size(); ++i) {
        if (i == 3) continue;  // the plant, above
        if (kids[i].JustEnded()) {
          spdlog::error("{} ended early ({}); see {}{}.log", kids[i].name, kids[i].ExitText(), d,
                        kids[i].name.substr(8));
          // With hot standbys a controller's death is what they are for: the run goes on
          // while any controller lives.
          const bool controller = i == 1 || i >= 4;
          bool controller_alive = false;
          for (size_t j = 0; j < kids.size(); ++j) {
            if ((j == 1 || j >= 4) && !kids[j].ended()) controller_alive = true;
          }
          // The recorder is not in the loop: without it the platform flies on unrecorded
          // (the launch still fails at the end).
          const bool recorder = i == 0;
          if (recorder) spdlog::error("the platform flies on without a recording");
          if (!(controller && controller_alive) && !recorder) early_death = true;
        }
      }
      if (drives && drive.JustEnded()) {
        spdlog::error("{} ended early ({}); see {}drive-sim.log", drive.name, drive.ExitText(), d);
        early_death = true;
      }
      if (early_death && !keep_going) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    // The plant parks on its local law before it exits (up to park or fallback duration + 2 s).
    Stop(&kids[3], std::max(c.modes.park_duration, c.modes.fallback_duration) + 5.0);
    Stop(&kids[2], 5.0);
    for (size_t i = kids.size(); i-- > 4;) Stop(&kids[i], 5.0);  // the standbys
    Stop(&kids[1], 5.0);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // let the last samples land
    Stop(&kids[0], 10.0);
    if (drives) Stop(&drive, 5.0);

    bool all_ok = !early_death || keep_going;
    for (const auto& k : kids) {
      if (!k.ok() && !keep_going) all_ok = false;
      spdlog::info("{}: {}", k.name, k.ExitText());
    }
    if (drives) {
      if (!drive.ok() && !keep_going) all_ok = false;
      spdlog::info("{}: {}", drive.name, drive.ExitText());
    }

    if (!stewart::launch::WriteRunSummary(c, out_dir, keep_going)) all_ok = false;
    return all_ok ? 0 : 1;
  });
}
