#pragma once

// Running the project's executables from tests: bounded in time, never left behind.

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>
#include <chrono>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

extern char** environ;

namespace stewart::testing {

// Test traffic stays on the loopback: a test binary run by hand (without ctest's environment)
// still uses the loopback Cyclone configuration, for its own participants and its children.
inline const bool kLoopbackOnly = [] {
  setenv("CYCLONEDDS_URI", "file://" STEWART_SOURCE_DIR "/deploy/cyclonedds-loopback.xml", 0);
  return true;
}();

class Process {
 public:
  // dup_fds: (descriptor here, descriptor in the child) pairs passed on.
  Process(const std::vector<std::string>& argv, const std::string& log_path,
          const std::vector<std::pair<int, int>>& dup_fds = {}) {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log_path.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
    for (const auto& [from, to] : dup_fds) posix_spawn_file_actions_adddup2(&fa, from, to);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    const int rc = posix_spawn(&pid_, args[0], &fa, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) throw std::runtime_error("cannot start " + argv[0]);
  }
  // A process still running (a failed assertion left it) gets SIGTERM first, so that a
  // launcher stops its own children, then SIGKILL after 10 s.
  ~Process() {
    if (!done_) Wait(std::chrono::seconds(0), std::chrono::seconds(10));
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  // Waits up to `timeout`; on timeout sends SIGTERM, then SIGKILL, and returns -1.
  int Wait(std::chrono::seconds timeout, std::chrono::seconds grace = std::chrono::seconds(2)) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      if (waitpid(pid_, &status_, WNOHANG) == pid_) {
        done_ = true;
        return WIFEXITED(status_) ? WEXITSTATUS(status_) : 128 + WTERMSIG(status_);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    kill(pid_, SIGTERM);
    const auto kill_at = std::chrono::steady_clock::now() + grace;
    while (std::chrono::steady_clock::now() < kill_at && waitpid(pid_, &status_, WNOHANG) != pid_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    kill(pid_, SIGKILL);
    waitpid(pid_, &status_, 0);
    done_ = true;
    return -1;
  }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  int status_ = 0;
  bool done_ = false;
};

inline std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A fresh directory under the test's working directory.
inline std::string FreshDir(const std::string& name) {
  const std::string d = std::string(STEWART_TEST_WORK_DIR) + "/" + name;
  std::system(("rm -rf '" + d + "' && mkdir -p '" + d + "'").c_str());
  return d;
}

inline std::string Exe(const std::string& name) {
  return std::string(STEWART_SERVICES_DIR) + "/" + name + "/" + name;
}

}  // namespace stewart::testing
