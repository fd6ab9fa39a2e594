#include "common/service/service.h"

#include <execinfo.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <thread>

#include <spdlog/spdlog.h>

#include "common/service/child_process.h"

namespace stewart {

struct StopSignal::Impl {
  sigset_t set;
  std::atomic<bool> exiting{false};
  std::atomic<bool> done{false};
  std::thread thread;
};

StopSignal::StopSignal() : impl_(new Impl) {
  sigemptyset(&impl_->set);
  sigaddset(&impl_->set, SIGINT);
  sigaddset(&impl_->set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &impl_->set, nullptr);
  impl_->thread = std::thread([this] {
    for (;;) {
      int sig = 0;
      sigwait(&impl_->set, &sig);
      if (impl_->exiting.load()) break;  // our own wake-up at destruction
      spdlog::info("signal {} received, stopping", sig);
      RequestStop();
    }
    impl_->done.store(true);
  });
}

StopSignal::~StopSignal() {
  // Wake the signal thread, telling it first that this is the end, not a stop request.
  impl_->exiting.store(true);
  if (!impl_->done.load()) pthread_kill(impl_->thread.native_handle(), SIGTERM);
  impl_->thread.join();
  delete impl_;
}

int StopSignal::OnStop(std::function<void()> wake) {
  std::lock_guard<std::mutex> lock(mutex_);
  wakes_[next_id_] = std::move(wake);
  return next_id_++;
}

void StopSignal::RemoveOnStop(int id) {
  std::lock_guard<std::mutex> lock(mutex_);
  wakes_.erase(id);
}

void StopSignal::RequestStop() {
  count_.fetch_add(1);
  stop_.store(true);
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& [id, w] : wakes_) w();
}

namespace {

// The options every service shares (ServiceOptions), with --version.
void AddServiceOptions(CLI::App* app, ServiceOptions* o) {
  app->add_option("--config", o->config_path, "TOML config file")->check(CLI::ExistingFile);
  app->add_option("--platform-id", o->platform_id, "platform id (DDS key)")
      ->check(CLI::Range(0LL, 1000000000LL));
  app->add_option("--domain", o->domain, "DDS domain id")->check(CLI::Range(0LL, 230LL));
  app->add_option("--loop", o->loop, "loop timing")->check(CLI::IsMember({"realtime", "lockstep"}));
  app->add_option("--log-level", o->log_level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  app->add_option("--standby-controllers", o->standby_controllers,
                  "hot-standby controllers beside the primary (service.standby_controllers)")
      ->check(CLI::Range(0, 3));
  app->add_option("--ownership-strength", o->ownership_strength,
                  "this controller's ownership strength (controller.ownership_strength)")
      ->check(CLI::Range(0, 1000000000));
  app->add_option("--backend", o->backend,
                  "what stands behind the plant: the in-process simulation or drives over UDP "
                  "(plant.backend)")
      ->check(CLI::IsMember({"sim", "udp"}));
  app->add_option("--drives-address", o->drives_address,
                  "the drives' IPv4-ADDRESS:PORT (drives.address)");
  app->add_option("--secure", o->secure_dir,
                  "DDS Security with the site PKI in DIR (security.enabled, security.dir)");
  app->add_option("--identity", o->identity,
                  "this service's identity in the PKI (security.identity; default by role)");
  app->add_option("--ready-fd", o->ready_fd,
                  "write one byte to this file descriptor once on the DDS domain (stewart-launch "
                  "orders start-up with it)")
      ->check(CLI::Range(0, 1023));
  app->add_option("--health-file", o->health_file,
                  "create this file once on the domain (the plant: once publishing states), "
                  "for container health checks; removed at start and at exit");
  app->set_version_flag("--version", std::string(app->get_name()) + " " + STEWART_VERSION);
}

}  // namespace

namespace {
std::atomic<int> g_ready_fd{-1};
std::string g_health_file;  // set before the service's threads start
std::atomic<bool> g_healthy{false};
}  // namespace

void NotifyHealthy() {
  if (g_health_file.empty() || g_healthy.exchange(true)) return;
  std::ofstream out(g_health_file, std::ios::trunc);
  out << getpid() << '\n';
  out.close();
  if (!out) spdlog::warn("--health-file {}: cannot write it", g_health_file);
}

void NotifyReady(Health health) {
  if (health == Health::kNow) NotifyHealthy();
  const int fd = g_ready_fd.exchange(-1);
  if (fd < 0) return;
  const char byte = 1;
  if (write(fd, &byte, 1) != 1) spdlog::warn("--ready-fd {}: {}", fd, std::strerror(errno));
  close(fd);
}

namespace {

// The config with the shared overrides applied; throws ConfigError.
StewartConfig LoadServiceConfig(const ServiceOptions& o) {
  StewartConfig c = o.config_path.empty() ? DefaultConfig() : LoadConfigFile(o.config_path);
  if (o.platform_id >= 0) c.service.platform_id = static_cast<uint32_t>(o.platform_id);
  if (o.domain >= 0) c.service.domain = static_cast<uint32_t>(o.domain);
  if (o.loop == "realtime") c.service.loop = LoopMode::kRealTime;
  if (o.loop == "lockstep") c.service.loop = LoopMode::kLockstep;
  if (o.standby_controllers >= 0) c.service.standby_controllers = o.standby_controllers;
  if (o.ownership_strength >= 0) c.controller.ownership_strength = o.ownership_strength;
  if (o.backend == "sim") c.plant_backend = PlantBackend::kSim;
  if (o.backend == "udp") c.plant_backend = PlantBackend::kUdp;
  if (!o.drives_address.empty()) {
    if (!IsHostPort(o.drives_address)) {
      throw ConfigError("--drives-address " + o.drives_address +
                        ": expected IPv4-ADDRESS:PORT, e.g. 127.0.0.1:7710");
    }
    c.drives.address = o.drives_address;
  }
  if (!o.secure_dir.empty()) {
    c.security.enabled = true;
    c.security.dir = o.secure_dir;
  }
  if (!o.identity.empty()) c.security.identity = o.identity;
  ValidateConfig(c, "command line");
  return c;
}

}  // namespace

int LoopPriority(const StewartConfig& config) {
  return config.service.loop == LoopMode::kRealTime ? config.service.realtime_priority : 0;
}

std::string PrepareRealTimeThread(int priority) {
  std::string what = prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL) == 0 ? "timer slack 1 ns"
                                                                       : "timer slack unchanged";
  if (priority <= 0) return what + ", normal scheduling";
  sched_param sp{};
  sp.sched_priority = priority;
  if (const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp); rc != 0) {
    throw std::runtime_error(
        "service.realtime_priority: SCHED_FIFO " + std::to_string(priority) + " refused (" +
        std::strerror(rc) +
        "): run as root, or with CAP_SYS_NICE and an RLIMIT_RTPRIO (ulimit -r) of at least " +
        std::to_string(priority) + ", or set service.realtime_priority = 0");
  }
  what += ", SCHED_FIFO " + std::to_string(priority);
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) what += ", memory locked";
  return what;
}

int RunProgram(const std::vector<std::string>& argv) {
  if (argv.empty()) return -1;
  try {
    const ExitStatus status = ChildProcess(argv).Wait();
    return status.exited() ? status.code() : -1;
  } catch (const std::runtime_error&) {
    return -1;  // could not be started
  }
}

std::string GnuplotQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

void RunGnuplotScript(const std::string& path, const std::string& script) {
  {
    std::ofstream out(path);
    if (!(out << script) || !out.flush()) throw std::runtime_error(path + ": cannot write");
  }
  const int rc = RunProgram({"gnuplot", path});
  if (rc != 0) {
    throw std::runtime_error(rc < 0 ? "cannot run gnuplot (install gnuplot-nox)"
                                    : "gnuplot failed on " + path);
  }
}

namespace {

// A service's run statistics to `path`; a failure is logged and returned as false.
bool WriteSummaryFile(const std::string& path, const std::string& text) {
  if (path.empty()) return true;
  std::ofstream out(path);
  out << text << '\n';
  out.close();
  if (!out) {
    spdlog::error("{}: cannot write the run statistics", path);
    return false;
  }
  return true;
}

}  // namespace

namespace {

// Writes s (NUL-terminated) to standard error with write(2): async-signal-safe.
void WriteStderr(const char* s) {
  size_t n = std::strlen(s);
  while (n > 0) {
    const ssize_t w = write(STDERR_FILENO, s, n);
    if (w <= 0) return;
    s += w;
    n -= static_cast<size_t>(w);
  }
}

void OnFatalSignal(int sig) {
  char line[64];
  // No snprintf in a signal handler: the number by hand.
  char digits[12];
  int n = 0;
  for (int v = sig; n == 0 || v > 0; v /= 10) digits[n++] = static_cast<char>('0' + v % 10);
  std::strcpy(line, "fatal signal ");
  size_t at = std::strlen(line);
  while (n > 0) line[at++] = digits[--n];
  std::strcpy(line + at, ", stack:\n");
  WriteStderr(line);
  void* frames[64];
  const int depth = backtrace(frames, 64);
  backtrace_symbols_fd(frames, depth, STDERR_FILENO);
  // Die of the same signal (SA_RESETHAND restored the default action).
  raise(sig);
}

}  // namespace

void InstallCrashReport() {
  // backtrace() loads the unwinder on its first call, which may allocate: do it now.
  void* warm[1];
  backtrace(warm, 1);
  struct sigaction sa {};
  sa.sa_handler = OnFatalSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND | SA_NODEFER;
  for (const int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) sigaction(sig, &sa, nullptr);
}

ServiceMain::ServiceMain(const std::string& name, const std::string& description)
    : app_(name + ": " + description, name) {
  AddServiceOptions(&app_, &options_);
}

void ServiceMain::WriteStatistics(const std::string& help,
                                  std::function<std::string(const StewartConfig&)> statistics) {
  app_.add_option("--summary", statistics_path_, help);
  statistics_ = std::move(statistics);
}

int ServiceMain::Run(int argc, char** argv, const std::function<int(const StewartConfig&)>& body) {
  InstallCrashReport();
  try {
    app_.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every usage error exits 2 (CLI11's own codes vary: 105, 106...).
    return app_.exit(e) == 0 ? 0 : 2;
  }
  spdlog::set_level(spdlog::level::from_str(options_.log_level));
  spdlog::set_pattern(std::string("[%H:%M:%S.%e] [") + app_.get_name() + "] [%l] %v");
  g_ready_fd = options_.ready_fd;
  g_health_file = options_.health_file;
  if (!g_health_file.empty()) {
    std::error_code ec;
    const std::filesystem::path path = std::filesystem::absolute(g_health_file, ec);
    if (ec || std::filesystem::is_directory(path, ec)) {
      spdlog::error("--health-file {}: {}", g_health_file, ec ? ec.message() : "a directory");
      return 2;
    }
    if (std::remove(path.c_str()) != 0 && errno != ENOENT) {
      spdlog::error("--health-file {}: {}", g_health_file, std::strerror(errno));
      return 2;
    }
    if (access(path.parent_path().c_str(), W_OK) != 0) {
      spdlog::error("--health-file {}: directory {}: {}", g_health_file,
                    path.parent_path().string(), std::strerror(errno));
      return 2;
    }
  }
  // Not healthy once the service has ended (the file says "running and on the domain").
  struct RemoveHealthFile {
    ~RemoveHealthFile() {
      if (!g_health_file.empty()) std::remove(g_health_file.c_str());
    }
  } remove_health_file;
  try {
    const StewartConfig config = LoadServiceConfig(options_);
    const int rc = body(config);
    if (statistics_ && !statistics_path_.empty()) {
      const std::string text = statistics_(config);
      if (!text.empty() && !WriteSummaryFile(statistics_path_, text)) return 1;
    }
    return rc;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
}

}  // namespace stewart
