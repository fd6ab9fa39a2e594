#include "common/service/child_process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace stewart {

bool ExitStatus::exited() const { return status_ != -1 && WIFEXITED(status_); }
int ExitStatus::code() const { return WEXITSTATUS(status_); }
bool ExitStatus::signaled() const { return status_ != -1 && WIFSIGNALED(status_); }
int ExitStatus::signal() const { return WTERMSIG(status_); }

int ExitStatus::ShellCode() const {
  if (exited()) return code();
  if (signaled()) return 128 + signal();
  return -1;
}

std::string ExitStatus::Text() const {
  if (exited()) return "exit " + std::to_string(code());
  if (signaled()) {
    const char* abbrev = sigabbrev_np(signal());
    return abbrev != nullptr ? std::string("signal SIG") + abbrev
                             : "signal " + std::to_string(signal());
  }
  return "unknown";
}

namespace {

std::string ErrnoText() { return std::strerror(errno); }

// The parent's environment with `extra` added or replacing the variables of the same name.
std::vector<std::string> Environment(
    const std::vector<std::pair<std::string, std::string>>& extra) {
  std::vector<std::string> env;
  for (char** e = environ; e != nullptr && *e != nullptr; ++e) {
    const std::string entry = *e;
    const std::string name = entry.substr(0, entry.find('='));
    const bool replaced =
        std::any_of(extra.begin(), extra.end(), [&](const auto& kv) { return kv.first == name; });
    if (!replaced) env.push_back(entry);
  }
  for (const auto& [name, value] : extra) env.push_back(name + "=" + value);
  return env;
}

std::vector<char*> Pointers(std::vector<std::string>& words) {
  std::vector<char*> p;
  p.reserve(words.size() + 1);
  for (auto& w : words) p.push_back(w.data());
  p.push_back(nullptr);
  return p;
}

// Descriptors opened for one spawn, closed when it is done whatever happens.
struct Descriptors {
  std::vector<int> fds;
  ~Descriptors() {
    for (const int fd : fds) close(fd);
  }
  int Add(int fd) {
    fds.push_back(fd);
    return fd;
  }
};

}  // namespace

ChildProcess::ChildProcess(const std::vector<std::string>& argv, ChildProcessOptions options) {
  if (argv.empty() || argv[0].empty()) throw std::invalid_argument("ChildProcess: no program");
  std::vector<std::string> words;
  if (!options.netns.empty()) words = {"ip", "netns", "exec", options.netns};
  words.insert(words.end(), argv.begin(), argv.end());

  Descriptors opened;
  std::vector<std::pair<int, int>> fds;  // (here, in the child)
  if (!options.log_path.empty()) {
    const int log = open(options.log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (log < 0) throw std::runtime_error(options.log_path + ": cannot open: " + ErrnoText());
    opened.Add(log);
    fds.push_back({log, STDOUT_FILENO});
    fds.push_back({log, STDERR_FILENO});
  }
  fds.insert(fds.end(), options.fds.begin(), options.fds.end());
  int ready_read = -1;
  if (options.ready_fd >= 0) {
    int p[2];
    if (pipe2(p, O_CLOEXEC) != 0) throw std::runtime_error("pipe: " + ErrnoText());
    ready_read = p[0];
    opened.Add(p[1]);
    fds.push_back({p[1], options.ready_fd});
  }
  // Each source copied above every target first: no dup2 then overwrites a source still to
  // be handed on, and none is a dup2 onto itself (which would leave it close-on-exec).
  int above = STDERR_FILENO + 1;
  for (const auto& fd : fds) above = std::max(above, fd.second + 1);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  std::string error;
  for (const auto& [here, there] : fds) {
    const int copy = fcntl(here, F_DUPFD_CLOEXEC, above);
    if (copy < 0) {
      error = "descriptor " + std::to_string(here) + ": " + ErrnoText();
      break;
    }
    posix_spawn_file_actions_adddup2(&actions, opened.Add(copy), there);
  }

  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t signals;
  sigemptyset(&signals);
  posix_spawnattr_setsigmask(&attr, &signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  posix_spawnattr_setsigdefault(&attr, &signals);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);

  std::vector<std::string> env = Environment(options.env);
  std::vector<char*> argp = Pointers(words), envp = Pointers(env);
  if (error.empty()) {
    const int rc = posix_spawnp(&pid_, argp[0], &actions, &attr, argp.data(),
                                options.env.empty() ? environ : envp.data());
    if (rc != 0) {
      pid_ = -1;
      error = std::strerror(rc);
    }
  }
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  if (!error.empty()) {
    if (ready_read >= 0) close(ready_read);
    throw std::runtime_error("cannot start " + words[0] + ": " + error);
  }
  ready_read_fd_ = ready_read;
}

ChildProcess::~ChildProcess() { Release(); }

ChildProcess::ChildProcess(ChildProcess&& other) noexcept
    : pid_(std::exchange(other.pid_, -1)),
      ready_read_fd_(std::exchange(other.ready_read_fd_, -1)),
      status_(std::exchange(other.status_, std::nullopt)) {}

ChildProcess& ChildProcess::operator=(ChildProcess&& other) noexcept {
  if (this != &other) {
    Release();
    pid_ = std::exchange(other.pid_, -1);
    ready_read_fd_ = std::exchange(other.ready_read_fd_, -1);
    status_ = std::exchange(other.status_, std::nullopt);
  }
  return *this;
}

void ChildProcess::Release() {
  if (ready_read_fd_ >= 0) close(ready_read_fd_);
  ready_read_fd_ = -1;
  if (pid_ > 0 && !status_) Kill();
}

bool ChildProcess::Reap(bool block) {
  if (status_) return true;
  if (pid_ <= 0) return false;
  for (;;) {
    int status = 0;
    const pid_t r = waitpid(pid_, &status, block ? 0 : WNOHANG);
    if (r == pid_) {
      status_ = ExitStatus(status);
      return true;
    }
    if (r == 0) return false;
    if (errno == EINTR) continue;
    status_ = ExitStatus::Unknown();  // ECHILD: not ours to reap any more
    return true;
  }
}

bool ChildProcess::running() { return pid_ > 0 && !Reap(false); }

std::optional<ExitStatus> ChildProcess::Wait(std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  auto nap = std::chrono::milliseconds(1);
  while (!Reap(false)) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= until || pid_ <= 0) return std::nullopt;
    std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(nap, until - now));
    nap = std::min(nap * 2, std::chrono::milliseconds(20));
  }
  return status_;
}

ExitStatus ChildProcess::Wait() {
  if (pid_ <= 0) return ExitStatus::Unknown();
  Reap(true);
  return *status_;
}

bool ChildProcess::Signal(int sig) {
  // Until it is reaped the pid is still this child's (a zombie at worst), never another's.
  if (pid_ <= 0 || status_) return false;
  return kill(pid_, sig) == 0;
}

ExitStatus ChildProcess::Kill() {
  Signal(SIGKILL);
  return Wait();
}

ExitStatus ChildProcess::Stop(std::chrono::milliseconds grace, bool* killed) {
  if (killed != nullptr) *killed = false;
  if (!running()) return Wait();
  Signal(SIGTERM);
  if (const auto s = Wait(grace)) return *s;
  if (killed != nullptr) *killed = true;
  return Kill();
}

bool ChildProcess::WaitReady(std::chrono::milliseconds timeout,
                             const std::function<bool()>& cancelled) {
  if (ready_read_fd_ < 0) return false;
  const auto until = std::chrono::steady_clock::now() + timeout;
  bool ready = false;
  while (!(cancelled && cancelled())) {
    const auto left =
        std::chrono::ceil<std::chrono::milliseconds>(until - std::chrono::steady_clock::now());
    if (left.count() <= 0) break;
    pollfd p{ready_read_fd_, POLLIN, 0};
    const int n = poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 20)));
    if (n < 0 && errno != EINTR) break;
    if (n > 0) {
      char byte = 0;
      ready = read(ready_read_fd_, &byte, 1) == 1;
      break;  // a byte, or closed without one (it exited)
    }
  }
  close(ready_read_fd_);
  ready_read_fd_ = -1;
  return ready;
}

}  // namespace stewart
