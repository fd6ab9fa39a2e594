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

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <thread>

#include <spdlog/spdlog.h>

#include "common/mcap/file_set.h"
#include "common/security/identity.h"
#include "common/service/service.h"
#include "common/util/json_reader.h"

extern char** environ;

namespace {

struct Child {
  std::string name;
  std::string netns{};  // --netns: the network namespace it runs in ("": the launcher's)
  pid_t pid = -1;
  int status = 0;
  bool exited = false;
};

// The child's end of its ready pipe (--ready-fd).
constexpr int kReadyFd = 3;

// Starts `exe` with its output in `log`; ready_write_fd (>= 0) becomes the child's kReadyFd.
// With a network namespace, through `ip netns exec NETNS` (which execs it: the pid is the
// service's).
pid_t Spawn(const std::string& exe, const std::vector<std::string>& args, const std::string& log,
            int ready_write_fd = -1, const std::string& netns = "") {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  if (ready_write_fd >= 0) posix_spawn_file_actions_adddup2(&fa, ready_write_fd, kReadyFd);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);  // children must see SIGTERM
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  std::vector<std::string> words;
  if (!netns.empty()) words = {"ip", "netns", "exec", netns};
  words.push_back(exe);
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, argv[0], &fa, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) throw std::runtime_error(exe + ": cannot start: " + std::strerror(rc));
  return pid;
}

bool Reap(Child* c);

// Starts a service and waits (up to timeout_s) until it reports that it is on the DDS domain
// (NotifyReady), has died, or the launcher is stopped. Sequential start-up gives every run the
// same participant indices: Cyclone sends a sample to its readers in the order of their
// ports, so the controller, started first, gets each platform state before the cueing.
void StartInOrder(Child* c, const std::string& exe, std::vector<std::string> args,
                  const std::string& log, double timeout_s, const stewart::StopSignal& stop) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe: ") + strerror(errno));
  args.insert(args.end(), {"--ready-fd", std::to_string(kReadyFd)});
  try {
    c->pid = Spawn(exe, args, log, fds[1], c->netns);
  } catch (...) {
    close(fds[0]);
    close(fds[1]);
    throw;
  }
  close(fds[1]);
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  bool ready = false;
  while (!ready && !stop.stop_requested() && std::chrono::steady_clock::now() < until) {
    pollfd p{fds[0], POLLIN, 0};
    if (poll(&p, 1, 20) > 0) {
      char byte = 0;
      ready = read(fds[0], &byte, 1) == 1;
      if (!ready) break;  // closed without a byte: it exited (Reap below tells)
    }
  }
  close(fds[0]);
  if (!ready && !Reap(c)) {
    spdlog::warn("{} not ready after {} s; starting the others anyway", c->name, timeout_s);
  }
}

bool Reap(Child* c) {
  if (c->exited || c->pid <= 0) return true;
  const pid_t r = waitpid(c->pid, &c->status, WNOHANG);
  if (r == c->pid) c->exited = true;
  return c->exited;
}

void Stop(Child* c, double grace_s) {
  if (Reap(c)) return;
  kill(c->pid, SIGTERM);
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(grace_s);
  while (std::chrono::steady_clock::now() < until) {
    if (Reap(c)) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  spdlog::warn("{} did not stop within {} s: killing it", c->name, grace_s);
  kill(c->pid, SIGKILL);
  waitpid(c->pid, &c->status, 0);
  c->exited = true;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string ExitText(const Child& c) {
  if (WIFEXITED(c.status)) return "exit " + std::to_string(WEXITSTATUS(c.status));
  if (WIFSIGNALED(c.status)) return std::string("signal ") + strsignal(WTERMSIG(c.status));
  return "?";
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

    std::vector<Child> kids = {
        {"stewart-recorder"}, {"stewart-controller"}, {"stewart-cueing"}, {"stewart-plant"}};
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
      for (const auto& k : kids) pids << k.name << ' ' << k.pid << '\n';
      if (drives) pids << drive.name << ' ' << drive.pid << '\n';
    }
    spdlog::info("started recorder {}, controller {}, cueing {}, plant {} on domain {} ({})",
                 kids[0].pid, kids[1].pid, kids[2].pid, kids[3].pid, c.service.domain,
                 lockstep ? "lockstep" : "real time");

    // Run until the plant ends (scenario done, duration over) or we are interrupted; a
    // service that dies early ends the run.
    bool early_death = false;
    while (!stop.stop_requested()) {
      if (Reap(&kids[3])) break;
      for (size_t i = 0; i < kids.size(); ++i) {
        if (i == 3) continue;  // the plant, above
        if (!kids[i].exited && Reap(&kids[i])) {
          spdlog::error("{} ended early ({}); see {}{}.log", kids[i].name, ExitText(kids[i]), d,
                        kids[i].name.substr(8));
          // With hot standbys a controller's death is what they are for: the run goes on
          // while any controller lives.
          const bool controller = i == 1 || i >= 4;
          bool controller_alive = false;
          for (size_t j = 0; j < kids.size(); ++j) {
            if ((j == 1 || j >= 4) && !kids[j].exited) controller_alive = true;
          }
          // The recorder is not in the loop: without it the platform flies on unrecorded
          // (the launch still fails at the end).
          const bool recorder = i == 0;
          if (recorder) spdlog::error("the platform flies on without a recording");
          if (!(controller && controller_alive) && !recorder) early_death = true;
        }
      }
      if (drives && !drive.exited && Reap(&drive)) {
        spdlog::error("{} ended early ({}); see {}drive-sim.log", drive.name, ExitText(drive), d);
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
      const bool ok = WIFEXITED(k.status) && WEXITSTATUS(k.status) == 0;
      if (!ok && !keep_going) all_ok = false;
      spdlog::info("{}: {}", k.name, ExitText(k));
    }
    if (drives) {
      const bool ok = WIFEXITED(drive.status) && WEXITSTATUS(drive.status) == 0;
      if (!ok && !keep_going) all_ok = false;
      spdlog::info("{}: {}", drive.name, ExitText(drive));
    }

    // Summary.
    std::ofstream summary(d + "summary.json");
    summary << "{";
    bool first = true;
    for (const char* n : {"controller", "plant", "cueing", "recorder", "drive-sim"}) {
      const std::string text = ReadFile(d + n + ".json");
      if (text.empty()) continue;
      summary << (first ? "" : ",") << "\"" << n << "\":" << text;
      first = false;
    }
    summary << "}\n";
    summary.close();
    auto load = [&](const char* n) -> std::optional<stewart::JsonValue> {
      const std::string text = ReadFile(d + n + ".json");
      if (text.empty()) return std::nullopt;
      try {
        return stewart::JsonValue::Parse(text);
      } catch (const std::exception& e) {
        spdlog::error("{}{}.json: {}", d, n, e.what());
        return std::nullopt;
      }
    };
    const auto tracking = load("controller");
    const auto plant = load("plant");
    const auto rec = load("recorder");
    std::printf("stewart-launch summary (%s, domain %u, platform %u)\n",
                lockstep ? "lockstep" : "real time", c.service.domain, c.service.platform_id);
    if (tracking) {
      const auto& t = *tracking;
      std::printf("  tracking over t >= %.1f s: %lld states\n", c.metrics_start,
                  static_cast<long long>(t["steps"].number()));
      std::printf("  axis    rms error      max error\n");
      const char* names[] = {"x", "y", "z", "roll", "pitch", "yaw"};
      for (size_t i = 0; i < 6; ++i) {
        std::printf("  %-6s  %.6e   %.6e %s\n", names[i], t["rms_error"].array()[i].number(),
                    t["max_error"].array()[i].number(), i < 3 ? "m" : "rad");
      }
      std::printf("  peak leg force %.1f N\n", t["peak_leg_force"].number());
    } else {
      std::printf("  tracking: no controller statistics\n");
    }
    if (plant) {
      const auto& p = *plant;
      std::printf(
          "  plant: %lld steps, %lld commands, fault bits 0x%llx, missed deadlines (DDS) "
          "%lld, overruns %lld, jitter p99 %.1f us\n",
          static_cast<long long>(p["steps"].number()),
          static_cast<long long>(p["commands"].number()),
          static_cast<long long>(p["fault_bits"].number()),
          static_cast<long long>(p["dds_missed_deadlines"].number()),
          static_cast<long long>(p["overruns"].number()), p["jitter_us"]["p99"].number());
    } else {
      std::printf("  plant: no statistics\n");
      all_ok = false;
    }
    if (rec) {
      std::printf("  samples per topic (lost):\n");
      for (const auto& [topic, t] : (*rec)["topics"].object()) {
        std::printf("    %-26s %8lld (%lld)\n", topic.c_str(),
                    static_cast<long long>(t["samples"].number()),
                    static_cast<long long>(t["lost"].number()));
      }
    } else {
      std::printf("  recorder: no statistics\n");
      all_ok = false;
    }
    if (!tracking && !keep_going) all_ok = false;
    std::printf("  outputs: %s\n", out_dir.c_str());
    return all_ok ? 0 : 1;
  });
}
