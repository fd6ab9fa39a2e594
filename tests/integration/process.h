#pragma once

// Running the project's executables from tests: bounded in time, never left behind.

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "common/service/child_process.h"

namespace stewart::testing {

// Test traffic stays on the loopback: a test binary run by hand (without ctest's environment)
// still uses the loopback Cyclone configuration, for its own participants and its children.
inline const bool kLoopbackOnly = [] {
  setenv("CYCLONEDDS_URI", "file://" STEWART_SOURCE_DIR "/deploy/cyclonedds-loopback.xml", 0);
  return true;
}();

// A ChildProcess (common/service/child_process.h) with the tests' conventions: output to a log
// file, Wait returns the shell's $? and never waits beyond its timeout.
class Process {
 public:
  // dup_fds: (descriptor here, descriptor in the child) pairs passed on.
  Process(const std::vector<std::string>& argv, const std::string& log_path,
          const std::vector<std::pair<int, int>>& dup_fds = {})
      : child_(argv, {.log_path = log_path, .fds = dup_fds}) {}
  // A process still running (a failed assertion left it) gets SIGTERM first, so that a
  // launcher stops its own children, then SIGKILL after 10 s.
  ~Process() { child_.Stop(std::chrono::seconds(10)); }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  // Waits up to `timeout`: the exit code, or 128 + the signal that ended it. On timeout sends
  // SIGTERM, then SIGKILL after `grace`, and returns -1.
  int Wait(std::chrono::seconds timeout, std::chrono::seconds grace = std::chrono::seconds(2)) {
    if (const auto status = child_.Wait(timeout)) return status->ShellCode();
    child_.Stop(grace);
    return -1;
  }
  pid_t pid() const { return child_.pid(); }

 private:
  ChildProcess child_;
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
