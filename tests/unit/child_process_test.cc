// ChildProcess (common/service/child_process.h): how a child ended, waiting with a timeout,
// output to a file, the environment and descriptors handed on, the ready pipe, and that
// nothing is left behind (no zombie, nothing running) whatever the owner does.

#include "common/service/child_process.h"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "common/service/service.h"

namespace stewart {
namespace {

using namespace std::chrono_literals;

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "child_process_test_" + std::to_string(getpid()) + "_" + name;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

ChildProcess Shell(const std::string& script, ChildProcessOptions options = {}) {
  return ChildProcess({"/bin/sh", "-c", script}, std::move(options));
}

// No process of that pid is ours to reap any more, and none runs under it.
void ExpectGone(pid_t pid) {
  int status = 0;
  errno = 0;
  EXPECT_EQ(waitpid(pid, &status, WNOHANG), -1);
  EXPECT_EQ(errno, ECHILD);
  EXPECT_FALSE(std::filesystem::exists("/proc/" + std::to_string(pid)));
}

TEST(ChildProcessTest, ExitCode) {
  ChildProcess p = Shell("exit 3");
  EXPECT_GT(p.pid(), 0);
  const ExitStatus s = p.Wait();
  EXPECT_TRUE(s.exited());
  EXPECT_FALSE(s.signaled());
  EXPECT_EQ(s.code(), 3);
  EXPECT_FALSE(s.success());
  EXPECT_EQ(s.ShellCode(), 3);
  EXPECT_EQ(s.Text(), "exit 3");
  EXPECT_FALSE(p.running());
  ASSERT_TRUE(p.status().has_value());
  EXPECT_EQ(p.status()->code(), 3);
  EXPECT_TRUE(Shell("exit 0").Wait().success());
}

TEST(ChildProcessTest, DeathBySignal) {
  const ExitStatus s = Shell("kill -KILL $$").Wait();
  EXPECT_FALSE(s.exited());
  EXPECT_TRUE(s.signaled());
  EXPECT_EQ(s.signal(), SIGKILL);
  EXPECT_EQ(s.ShellCode(), 128 + SIGKILL);
  EXPECT_EQ(s.Text(), "signal SIGKILL");
  EXPECT_EQ(Shell("kill -SEGV $$").Wait().Text(), "signal SIGSEGV");
}

TEST(ChildProcessTest, WaitTimesOutOnASleepingChildThenKillEndsIt) {
  ChildProcess p({"sleep", "30"});  // found on PATH
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(p.Wait(100ms).has_value());
  const auto waited = std::chrono::steady_clock::now() - start;
  EXPECT_GE(waited, 100ms);
  EXPECT_LT(waited, 2s);
  EXPECT_TRUE(p.running());
  EXPECT_FALSE(p.status().has_value());
  const ExitStatus s = p.Kill();
  EXPECT_TRUE(s.signaled());
  EXPECT_EQ(s.signal(), SIGKILL);
  EXPECT_FALSE(p.running());
  EXPECT_FALSE(p.Signal(SIGTERM));  // reaped: the pid is no longer its
  ExpectGone(p.pid());
}

TEST(ChildProcessTest, SignalReachesTheChildThoughTheParentBlocksIt) {
  // A service main blocks SIGINT/SIGTERM in all its threads; its children must not inherit that.
  sigset_t term, old;
  sigemptyset(&term);
  sigaddset(&term, SIGTERM);
  ASSERT_EQ(pthread_sigmask(SIG_BLOCK, &term, &old), 0);
  ChildProcess p({"sleep", "30"});
  ASSERT_EQ(pthread_sigmask(SIG_SETMASK, &old, nullptr), 0);
  EXPECT_TRUE(p.Signal(SIGTERM));
  const auto s = p.Wait(5s);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->Text(), "signal SIGTERM");
}

TEST(ChildProcessTest, StopTerminatesAndKillsOnlyWhenItMust) {
  bool killed = true;
  ChildProcess polite({"sleep", "30"});
  EXPECT_EQ(polite.Stop(5s, &killed).Text(), "signal SIGTERM");
  EXPECT_FALSE(killed);
  // SIGTERM ignored (an ignored signal stays ignored across exec): SIGKILL after the grace.
  ChildProcess stubborn = Shell("trap '' TERM; exec sleep 30");
  std::this_thread::sleep_for(200ms);  // the trap is set
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(stubborn.Stop(300ms, &killed).Text(), "signal SIGKILL");
  EXPECT_TRUE(killed);
  EXPECT_GE(std::chrono::steady_clock::now() - start, 300ms);
  // Already ended: its status, nothing sent.
  ChildProcess done = Shell("exit 5");
  done.Wait();
  EXPECT_EQ(done.Stop(1s, &killed).Text(), "exit 5");
  EXPECT_FALSE(killed);
}

TEST(ChildProcessTest, StdoutAndStderrGoToTheLogFile) {
  const std::string log = TempPath("out.log");
  {
    std::ofstream old(log);
    old << "a previous run's log, longer than the new one\n";
  }
  EXPECT_TRUE(Shell("echo out; echo err >&2", {.log_path = log}).Wait().success());
  EXPECT_EQ(ReadText(log), "out\nerr\n");  // truncated first
  std::filesystem::remove(log);
}

TEST(ChildProcessTest, ExtraEnvironmentIsAddedOrReplacesTheParents) {
  const std::string log = TempPath("env.log");
  ASSERT_EQ(setenv("STEWART_CHILD_TEST_OLD", "parent", 1), 0);
  ASSERT_EQ(setenv("STEWART_CHILD_TEST_KEPT", "kept", 1), 0);
  const ExitStatus s =
      Shell("env | grep '^STEWART_CHILD_TEST_' | sort",
            {.log_path = log,
             .env = {{"STEWART_CHILD_TEST_NEW", "a b=c"}, {"STEWART_CHILD_TEST_OLD", "child"}}})
          .Wait();
  EXPECT_TRUE(s.success());
  EXPECT_EQ(ReadText(log),
            "STEWART_CHILD_TEST_KEPT=kept\nSTEWART_CHILD_TEST_NEW=a b=c\n"
            "STEWART_CHILD_TEST_OLD=child\n");
  EXPECT_STREQ(getenv("STEWART_CHILD_TEST_OLD"), "parent");  // the parent's is untouched
  unsetenv("STEWART_CHILD_TEST_OLD");
  unsetenv("STEWART_CHILD_TEST_KEPT");
  std::filesystem::remove(log);
}

TEST(ChildProcessTest, DescriptorsAreHandedOnUnderTheirNumberInTheChild) {
  int fds[2];
  ASSERT_EQ(pipe2(fds, O_CLOEXEC), 0);
  // Descriptor 5 in the child, whatever the write end's number here (and its close-on-exec).
  ChildProcess p = Shell("echo hi >&5", {.fds = {{fds[1], 5}}});
  close(fds[1]);
  EXPECT_TRUE(p.Wait().success());
  char buf[8] = {};
  EXPECT_EQ(read(fds[0], buf, sizeof buf), 3);
  EXPECT_STREQ(buf, "hi\n");
  close(fds[0]);
}

TEST(ChildProcessTest, ReadyPipe) {
  ChildProcess ready = Shell("printf x >&3; exec sleep 30", {.ready_fd = 3});
  EXPECT_TRUE(ready.WaitReady(10s));
  EXPECT_TRUE(ready.running());
  EXPECT_FALSE(ready.WaitReady(10ms));  // reported once: the pipe is closed
  // Ended without a byte: not ready, at once.
  ChildProcess died = Shell("exit 2", {.ready_fd = 3});
  auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(died.WaitReady(10s));
  EXPECT_LT(std::chrono::steady_clock::now() - start, 5s);
  EXPECT_EQ(died.Wait().code(), 2);
  // Neither: the time runs out, or the caller gives up.
  ChildProcess silent({"sleep", "30"}, {.ready_fd = 3});
  start = std::chrono::steady_clock::now();
  EXPECT_FALSE(silent.WaitReady(100ms));
  EXPECT_GE(std::chrono::steady_clock::now() - start, 100ms);
  ChildProcess cancelled({"sleep", "30"}, {.ready_fd = 3});
  start = std::chrono::steady_clock::now();
  EXPECT_FALSE(cancelled.WaitReady(10s, [] { return true; }));
  EXPECT_LT(std::chrono::steady_clock::now() - start, 5s);
  EXPECT_TRUE(cancelled.running());
  // Without a ready pipe there is nothing to wait for.
  ChildProcess none({"sleep", "30"});
  EXPECT_FALSE(none.WaitReady(10s));
}

TEST(ChildProcessTest, DestructorKillsAndReapsARunningChild) {
  pid_t pid = -1;
  {
    ChildProcess p({"sleep", "30"});
    pid = p.pid();
    ASSERT_TRUE(std::filesystem::exists("/proc/" + std::to_string(pid)));
  }
  ExpectGone(pid);
}

TEST(ChildProcessTest, DestructorReapsAChildThatEndedUnwatched) {
  pid_t pid = -1;
  {
    ChildProcess p = Shell("exit 0");
    pid = p.pid();
    std::this_thread::sleep_for(200ms);  // a zombie by now, nobody having waited
  }
  ExpectGone(pid);
}

TEST(ChildProcessTest, AMovedFromObjectOwnsNothing) {
  ChildProcess a({"sleep", "30"});
  const pid_t pid = a.pid();
  ChildProcess b = std::move(a);
  EXPECT_EQ(a.pid(), -1);  // NOLINT(bugprone-use-after-move): what the test is about
  EXPECT_FALSE(a.running());
  EXPECT_FALSE(a.Signal(SIGTERM));
  EXPECT_EQ(b.pid(), pid);
  EXPECT_TRUE(b.running());
  // Assigning over a running child ends it first.
  ChildProcess c = Shell("exit 0");
  c = std::move(b);
  EXPECT_EQ(c.pid(), pid);
  c = Shell("exit 7");
  ExpectGone(pid);
  EXPECT_EQ(c.Wait().code(), 7);
}

TEST(ChildProcessTest, AProgramThatDoesNotExistIsAClearError) {
  try {
    ChildProcess p({"/no/such/program", "--flag"});
    ADD_FAILURE() << "started " << p.pid();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "cannot start /no/such/program: No such file or directory");
  }
  try {
    ChildProcess p({"stewart-no-such-program-on-path"});
    ADD_FAILURE() << "started " << p.pid();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "cannot start stewart-no-such-program-on-path: No such file or directory");
  }
  try {
    ChildProcess p({"/bin/true"}, {.log_path = "/no/such/dir/x.log"});
    ADD_FAILURE() << "started " << p.pid();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "/no/such/dir/x.log: cannot open: No such file or directory");
  }
  EXPECT_THROW(ChildProcess(std::vector<std::string>{}), std::invalid_argument);
}

TEST(ChildProcessTest, UnknownStatusWhenReapedElsewhere) {
  const ExitStatus s = ExitStatus::Unknown();
  EXPECT_FALSE(s.exited());
  EXPECT_FALSE(s.signaled());
  EXPECT_FALSE(s.success());
  EXPECT_EQ(s.ShellCode(), -1);
  EXPECT_EQ(s.Text(), "unknown");
}

TEST(RunProgramTest, ExitCodeOrMinusOne) {
  EXPECT_EQ(RunProgram({"sh", "-c", "exit 4"}), 4);
  EXPECT_EQ(RunProgram({"sh", "-c", "kill -KILL $$"}), -1);
  EXPECT_EQ(RunProgram({"/no/such/program"}), -1);
  EXPECT_EQ(RunProgram({}), -1);
}

}  // namespace
}  // namespace stewart
