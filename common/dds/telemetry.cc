#include "common/dds/telemetry.h"

#include <pthread.h>
#include <sched.h>

#include <algorithm>

namespace stewart::dds {

Qos TelemetryQos(int32_t history_depth) {
  Qos q;
  const int32_t depth = std::max(history_depth, 1);
  q.Reliable(std::chrono::seconds(1)).TransientLocal(depth).KeepLast(depth);
  return q;
}

Qos TelemetryReaderQos() {
  Qos q;
  q.Reliable(std::chrono::seconds(1)).TransientLocal().KeepAll();
  return q;
}

TelemetryPublisher::TelemetryPublisher(const Participant& participant,
                                       std::chrono::nanoseconds interval, int32_t history_depth)
    : participant_(participant), interval_(interval), history_depth_(history_depth) {}

TelemetryPublisher::~TelemetryPublisher() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  SendAll();
}

void TelemetryPublisher::Start(int realtime_priority) {
  if (thread_.joinable()) return;
  thread_ = std::thread([this, realtime_priority] { Run(realtime_priority); });
}

uint64_t TelemetryPublisher::dropped() const {
  uint64_t n = 0;
  for (const auto& q : queues_) n += q->dropped();
  return n;
}

std::vector<TelemetryPublished> TelemetryPublisher::Published() const {
  std::vector<TelemetryPublished> out;
  for (const auto& q : queues_) q->AddPublished(&out);
  return out;
}

void TelemetryPublisher::Run(int realtime_priority) {
  pthread_setname_np(pthread_self(), "telemetry");  // as ps, top and thread_trace show it
  // Set, not inherited: the thread that starts it may run at any priority.
  sched_param sp{};
  if (realtime_priority > 1) {
    sp.sched_priority = realtime_priority - 1;
    if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) != 0) {
      sp.sched_priority = 0;
      pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp);
    }
  } else {
    pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp);
  }
  auto next = std::chrono::steady_clock::now() + interval_;
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stop_) {
    wake_.wait_until(lock, next, [this] { return stop_; });
    if (stop_) break;
    lock.unlock();
    SendAll();
    lock.lock();
    next = std::max(next + interval_, std::chrono::steady_clock::now());
  }
}

void TelemetryPublisher::SendAll() {
  for (auto& q : queues_) q->Send();
}

}  // namespace stewart::dds
