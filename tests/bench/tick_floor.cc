// tick_floor: the wake-up jitter floor of this machine for a 1 kHz absolute-deadline loop,
// measured by a loop that does nothing else (SCHED_FIFO 85 when permitted, timer slack 1 ns).
// deploy/bench-loop.sh prints it beside the plant's jitter so the two can be compared.

#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace {
long long Now() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<long long>(t.tv_sec) * 1000000000LL + t.tv_nsec;
}
}  // namespace

int main(int argc, char** argv) {
  const int ticks = argc > 1 ? std::atoi(argv[1]) : 10000;
  prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  sched_param sp{};
  sp.sched_priority = 85;
  pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  std::vector<double> jitter_us;
  jitter_us.reserve(static_cast<size_t>(ticks));
  long long next = Now() + 1000000;
  for (int i = 0; i < ticks; ++i) {
    timespec t{static_cast<time_t>(next / 1000000000LL), static_cast<long>(next % 1000000000LL)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr);
    jitter_us.push_back(static_cast<double>(Now() - next) * 1e-3);
    next += 1000000;
  }
  std::sort(jitter_us.begin(), jitter_us.end());
  std::printf("{\"ticks\":%d,\"p50\":%.1f,\"p99\":%.1f,\"max\":%.1f}\n", ticks,
              jitter_us[jitter_us.size() / 2], jitter_us[jitter_us.size() * 99 / 100],
              jitter_us.back());
  return 0;
}
