// thread_trace: what every thread of the stewart-* processes did while a real-time run went on
// (availability issue, docs/service.md "What stalls the real-time loop"). Not a test.
//
// Two kinds of evidence, laid beside the silences loop_report finds in the recording:
//   - a heartbeat per online CPU: a thread pinned to that CPU at SCHED_FIFO 99 (when permitted)
//     waking every millisecond on an absolute deadline. Nothing inside the guest delays such a
//     thread by tens of milliseconds (no other task outranks it; sched_rt throttling stops
//     at 95 %), so a late heartbeat names the CPU that was frozen and for how long;
//   - each thread's scheduler accounting, sampled every INTERVAL from /proc/PID/task/TID:
//     schedstat (time on the CPU, time runnable but waiting for it), stat (state, page
//     faults, the CPU it last ran on). A thread that is silent while its wait grows was
//     starved by the guest's scheduler; one whose run time grows was busy (or page-faulting);
//     one with neither was blocked, or on a CPU that was not running at all.
//
// Usage: thread_trace SECONDS [INTERVAL_MS, default 10] > trace.json   (processes named stewart-*,
// rescanned every second). Prints one JSON object: per CPU the heartbeat's lateness (p99, max,
// every lateness over 5 ms with its wall-clock start), per thread its totals and the windows
// in which it waited more than 3 ms, ran for 90 % of the window or took a major fault.

#include <dirent.h>
#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/util/json_writer.h"
#include "tests/bench/percentile.h"

namespace {

long long Clock(clockid_t id) {
  timespec t{};
  clock_gettime(id, &t);
  return static_cast<long long>(t.tv_sec) * 1000000000LL + t.tv_nsec;
}

bool SetFifo(int priority) {
  sched_param sp{};
  sp.sched_priority = priority;
  return pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
}

struct Late {
  long long wall_ns;  // when the heartbeat should have woken
  double ms;
};

struct Heartbeat {
  int cpu = 0;
  bool fifo = false;
  std::vector<double> late_us;
  std::vector<Late> stalls;  // over 5 ms
};

void RunHeartbeat(Heartbeat* hb, long long until_mono) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(hb->cpu, &set);
  pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
  hb->fifo = SetFifo(99);
  prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  long long next = Clock(CLOCK_MONOTONIC) + 1000000;
  while (next < until_mono) {
    timespec t{static_cast<time_t>(next / 1000000000LL), static_cast<long>(next % 1000000000LL)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr);
    const long long now = Clock(CLOCK_MONOTONIC);
    const double late_ms = static_cast<double>(now - next) * 1e-6;
    hb->late_us.push_back(late_ms * 1e3);
    if (late_ms > 5.0) {
      hb->stalls.push_back({Clock(CLOCK_REALTIME) - (now - next), late_ms});
    }
    next += 1000000;
    if (next < now) next = now + 1000000 - (now - next) % 1000000;  // skip missed ticks
  }
}

std::string ReadFile(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

struct Sample {
  bool ok = false;
  long long run_ns = 0, wait_ns = 0;
  long long minflt = 0, majflt = 0;
  char state = '?';
  int cpu = -1;
};

// The whole of a /proc file kept open (pread from 0 re-reads it without an open per sample).
std::string Reread(int fd) {
  char buf[1024];
  const ssize_t n = pread(fd, buf, sizeof(buf) - 1, 0);
  return n > 0 ? std::string(buf, static_cast<size_t>(n)) : std::string();
}

// /proc/PID/task/TID: schedstat "run wait slices"; stat fields after the ")" of the name:
// 3 state, 10 minflt, 12 majflt, 39 processor.
Sample ReadThread(int schedstat_fd, int stat_fd) {
  Sample s;
  const std::string sched = Reread(schedstat_fd);
  if (std::sscanf(sched.c_str(), "%lld %lld", &s.run_ns, &s.wait_ns) != 2) return s;
  const std::string stat = Reread(stat_fd);
  const size_t close = stat.rfind(')');
  if (close == std::string::npos || close + 2 >= stat.size()) return s;
  const char* p = stat.c_str() + close + 2;
  s.state = *p;
  // Fields 3.. after the name: count spaces to 10, 12 and 39.
  int field = 3;
  for (; *p != '\0'; ++p) {
    if (*p != ' ') continue;
    ++field;
    if (field == 10) s.minflt = std::atoll(p + 1);
    if (field == 12) s.majflt = std::atoll(p + 1);
    if (field == 39) {
      s.cpu = std::atoi(p + 1);
      s.ok = true;
      break;
    }
  }
  return s;
}

struct Window {
  long long wall_ns;
  double wait_ms, run_ms;
  long long majflt;
  int cpu;
};

struct ThreadTrace {
  std::string process, thread;
  int pid = 0, tid = 0;
  int schedstat_fd = -1, stat_fd = -1;
  Sample first, last;
  double max_wait_ms = 0, max_run_ms = 0;  // in one window
  std::vector<Window> windows;             // waited over 3 ms, ran 90 % of it, or a major fault
};

std::string Trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

// The stewart-* processes now: pid -> name.
std::map<int, std::string> Processes() {
  std::map<int, std::string> out;
  DIR* d = opendir("/proc");
  if (d == nullptr) return out;
  while (dirent* e = readdir(d)) {
    const int pid = std::atoi(e->d_name);
    if (pid <= 0) continue;
    const std::string comm = Trim(ReadFile("/proc/" + std::to_string(pid) + "/comm"));
    if (comm.rfind("stewart-", 0) == 0) out[pid] = comm;
  }
  closedir(d);
  return out;
}

std::vector<int> Tasks(int pid) {
  std::vector<int> out;
  const std::string dir = "/proc/" + std::to_string(pid) + "/task";
  DIR* d = opendir(dir.c_str());
  if (d == nullptr) return out;
  while (dirent* e = readdir(d)) {
    const int tid = std::atoi(e->d_name);
    if (tid > 0) out.push_back(tid);
  }
  closedir(d);
  return out;
}

}  // namespace

using stewart::bench::Percentile;

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 0.0;
  const int interval_ms = argc > 2 ? std::atoi(argv[2]) : 10;
  if (argc < 2 || argc > 3 || !(seconds > 0.0) || interval_ms < 1 || interval_ms > 1000) {
    std::fprintf(stderr, "usage: thread_trace SECONDS > 0 [INTERVAL_MS in 1..1000]\n");
    return 2;
  }
  const long long until = Clock(CLOCK_MONOTONIC) + static_cast<long long>(seconds * 1e9);
  const int cpus = static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN));
  std::vector<Heartbeat> beats(static_cast<size_t>(cpus));
  std::vector<std::thread> beat_threads;
  for (int c = 0; c < cpus; ++c) {
    beats[static_cast<size_t>(c)].cpu = c;
    beat_threads.emplace_back(RunHeartbeat, &beats[static_cast<size_t>(c)], until);
  }
  // The sampler stays at normal priority: a sweep of /proc reads every thread's files (about a
  // millisecond of CPU), which at a real-time priority would preempt the loop it measures.
  std::map<int, ThreadTrace> threads;  // by tid
  std::vector<ThreadTrace> ended;      // threads that ended during the trace
  std::map<int, std::string> procs;
  std::map<int, std::vector<int>> tasks;
  std::vector<double> sweep_cpu_us;  // what the sampler itself costs, per sweep
  long long next_scan = 0;
  long long next = Clock(CLOCK_MONOTONIC);
  while (next < until) {
    const long long now = Clock(CLOCK_MONOTONIC);
    if (now >= next_scan) {  // processes and their threads, once a second
      procs = Processes();
      tasks.clear();
      for (const auto& [pid, name] : procs) tasks[pid] = Tasks(pid);
      next_scan = now + 1000000000LL;
    }
    const long long wall = Clock(CLOCK_REALTIME);
    const long long sweep_start = Clock(CLOCK_THREAD_CPUTIME_ID);
    for (const auto& [pid, name] : procs) {
      for (const int tid : tasks[pid]) {
        auto [it, fresh] = threads.try_emplace(tid);
        ThreadTrace& t = it->second;
        const std::string dir = "/proc/" + std::to_string(pid) + "/task/" + std::to_string(tid);
        if (fresh) {
          t.schedstat_fd = open((dir + "/schedstat").c_str(), O_RDONLY | O_CLOEXEC);
          t.stat_fd = open((dir + "/stat").c_str(), O_RDONLY | O_CLOEXEC);
        }
        const Sample s = ReadThread(t.schedstat_fd, t.stat_fd);
        if (!s.ok) {  // the thread is gone: its files closed, a reused tid opens them again
          if (t.schedstat_fd >= 0) close(t.schedstat_fd);
          if (t.stat_fd >= 0) close(t.stat_fd);
          if (t.first.ok) {
            ended.push_back(std::move(t));
          }
          threads.erase(it);
          continue;
        }
        if (!t.first.ok) {
          t.process = name;
          t.thread = Trim(ReadFile(dir + "/comm"));
          t.pid = pid;
          t.tid = tid;
          t.first = s;
        } else {
          const double wait_ms = static_cast<double>(s.wait_ns - t.last.wait_ns) * 1e-6;
          const double run_ms = static_cast<double>(s.run_ns - t.last.run_ns) * 1e-6;
          const long long majflt = s.majflt - t.last.majflt;
          t.max_wait_ms = std::max(t.max_wait_ms, wait_ms);
          t.max_run_ms = std::max(t.max_run_ms, run_ms);
          const bool busy = run_ms > 0.9 * interval_ms;
          if ((wait_ms > 3.0 || majflt > 0 || busy) && t.windows.size() < 2000) {
            t.windows.push_back({wall, wait_ms, run_ms, majflt, s.cpu});
          }
        }
        t.last = s;
      }
    }
    sweep_cpu_us.push_back(static_cast<double>(Clock(CLOCK_THREAD_CPUTIME_ID) - sweep_start) *
                           1e-3);
    next += static_cast<long long>(interval_ms) * 1000000LL;
    timespec ts{static_cast<time_t>(next / 1000000000LL), static_cast<long>(next % 1000000000LL)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
  }
  for (auto& t : beat_threads) t.join();
  for (auto& [tid, t] : threads) ended.push_back(std::move(t));

  stewart::JsonWriter w;
  w.BeginObject();
  w.Key("seconds").Value(seconds);
  w.Key("interval_ms").Value(interval_ms);
  w.Key("sweep_cpu_us_p50").Value(Percentile(sweep_cpu_us, 0.5));
  w.Key("sweep_cpu_us_max").Value(Percentile(sweep_cpu_us, 1.0));
  w.Key("cpus").BeginArray();
  for (const Heartbeat& hb : beats) {
    w.BeginObject();
    w.Key("cpu").Value(hb.cpu).Key("fifo99").Value(hb.fifo);
    w.Key("ticks").Value(static_cast<long long>(hb.late_us.size()));
    w.Key("late_p99_us").Value(Percentile(hb.late_us, 0.99));
    w.Key("late_max_us").Value(Percentile(hb.late_us, 1.0));
    w.Key("stalls").BeginArray();
    for (const Late& l : hb.stalls) {
      w.BeginObject().Key("start_ns").Value(l.wall_ns).Key("ms").Value(l.ms).EndObject();
    }
    w.EndArray();
    w.EndObject();
  }
  w.EndArray();
  w.Key("threads").BeginArray();
  for (const ThreadTrace& t : ended) {
    if (!t.first.ok) continue;
    w.BeginObject();
    w.Key("process").Value(t.process).Key("pid").Value(t.pid);
    w.Key("thread").Value(t.thread).Key("tid").Value(t.tid);
    w.Key("run_ms").Value(static_cast<double>(t.last.run_ns - t.first.run_ns) * 1e-6);
    w.Key("wait_ms").Value(static_cast<double>(t.last.wait_ns - t.first.wait_ns) * 1e-6);
    w.Key("max_wait_window_ms").Value(t.max_wait_ms);
    w.Key("max_run_window_ms").Value(t.max_run_ms);
    w.Key("minflt").Value(t.last.minflt - t.first.minflt);
    w.Key("majflt").Value(t.last.majflt - t.first.majflt);
    w.Key("windows").BeginArray();
    for (const Window& x : t.windows) {
      w.BeginObject();
      w.Key("end_ns").Value(x.wall_ns).Key("wait_ms").Value(x.wait_ms);
      w.Key("run_ms").Value(x.run_ms).Key("majflt").Value(x.majflt).Key("cpu").Value(x.cpu);
      w.EndObject();
    }
    w.EndArray();
    w.EndObject();
  }
  w.EndArray();
  w.EndObject();
  std::printf("%s\n", w.str().c_str());
  return 0;
}
