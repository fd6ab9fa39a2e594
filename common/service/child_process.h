#pragma once

// One way to run another program: stewart-launch's services, the integration tests' processes
// and gnuplot all start through ChildProcess, which owns the child until it has been reaped.
//
// The child runs with an empty signal mask and SIGINT/SIGTERM at their default action (a
// service main blocks them in every thread of its own, and a supervisor's SIGTERM must reach
// the child). It stays in the parent's process group. argv[0] is looked up on PATH unless it
// holds a '/'. A program that cannot be started (no such file, not executable) throws
// std::runtime_error naming it and the reason; the constructor never leaves a child behind.
//
// Waiting polls waitpid(WNOHANG) (1 ms, growing to 20 ms): no SIGCHLD handler is installed,
// so any number of children can be supervised from one thread, each on its own pid.

#include <sys/types.h>

#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace stewart {

// How a child ended: waitpid's status word.
class ExitStatus {
 public:
  explicit ExitStatus(int wait_status) : status_(wait_status) {}
  // Ended, but how is not known (reaped by someone else: SIGCHLD ignored).
  static ExitStatus Unknown() { return ExitStatus(-1); }

  bool exited() const;    // by exit() or returning from main
  int code() const;       // exit code (exited() only)
  bool signaled() const;  // killed by a signal
  int signal() const;     // that signal (signaled() only)
  bool success() const { return exited() && code() == 0; }
  // The shell's $?: the exit code, or 128 + the signal.
  int ShellCode() const;
  // "exit 3", "signal SIGKILL", "unknown".
  std::string Text() const;
  int raw() const { return status_; }

 private:
  int status_;
};

// Every member has an initializer: designated initializers may name any of them.
struct ChildProcessOptions {
  // Both stdout and stderr to this file (created or truncated, 0644); "": the parent's.
  std::string log_path{};
  // Added to (or replacing in) the parent's environment for the child alone.
  std::vector<std::pair<std::string, std::string>> env{};
  // Run through `ip netns exec NETNS` (which execs the program: pid() is the program's).
  std::string netns{};
  // (descriptor here, descriptor in the child) pairs handed on (whatever their close-on-exec
  // flag here); other descriptors are inherited only when they are not close-on-exec.
  std::vector<std::pair<int, int>> fds{};
  // >= 0: a pipe whose write end is this descriptor in the child (a service's --ready-fd N:
  // one byte once it is up); WaitReady reads the other end.
  int ready_fd = -1;
};

class ChildProcess {
 public:
  // argv[0] is the program; throws std::runtime_error when it cannot be started.
  explicit ChildProcess(const std::vector<std::string>& argv, ChildProcessOptions options = {});
  // Still running: SIGKILL, then reaped (no zombie, nothing left running).
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  // The moved-from object owns nothing; assigning over a running child kills it first.
  ChildProcess(ChildProcess&& other) noexcept;
  ChildProcess& operator=(ChildProcess&& other) noexcept;

  pid_t pid() const { return pid_; }
  // Reaps the child if it has exited since; false from then on.
  bool running();
  // How it ended, once reaped (running() or a Wait saw it end).
  const std::optional<ExitStatus>& status() const { return status_; }

  // Waits up to `timeout` for it to end: how it ended, or nothing when it is still running.
  std::optional<ExitStatus> Wait(std::chrono::milliseconds timeout);
  // Waits for as long as it takes.
  ExitStatus Wait();
  // Sends `sig`; false when it has already been reaped or kill() fails.
  bool Signal(int sig);
  // SIGKILL, then reaped.
  ExitStatus Kill();
  // As a supervisor stops it: SIGTERM, up to `grace` to end, then SIGKILL. *killed (if given)
  // says whether the SIGKILL was needed.
  ExitStatus Stop(std::chrono::milliseconds grace, bool* killed = nullptr);

  // With options.ready_fd: waits up to `timeout` (or until `cancelled` returns true, checked
  // every 20 ms) for the child's byte on it. False when the time ran out, it was cancelled or
  // the child closed its end without writing (it exited: running() tells). The pipe is closed
  // afterwards either way: readiness is reported once.
  bool WaitReady(std::chrono::milliseconds timeout,
                 const std::function<bool()>& cancelled = nullptr);

 private:
  bool Reap(bool block);
  void Release();  // kills and reaps a running child, closes the ready pipe

  pid_t pid_ = -1;
  int ready_read_fd_ = -1;
  std::optional<ExitStatus> status_;
};

}  // namespace stewart
