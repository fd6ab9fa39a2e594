#include "common/dds/telemetry.h"

#include <pthread.h>
#include <sched.h>

#include <algorithm>

namespace stewart::dds {

Qos TelemetryQos() {
  Qos q;
  q.Reliable(std::chrono::seconds(1)).KeepAll().Volatile();
  return q;
}

TelemetryPublisher::TelemetryPublisher(const Participant& participant,
                                       std::chrono::nanoseconds interval)
    : participant_(participant), interval_(interval) {}

TelemetryPublisher::~TelemetryPublisher() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  SendAll();
}

void TelemetryPublisher::Start() {
  if (thread_.joinable()) return;
  thread_ = std::thread([this] { Run(); });
}

uint64_t TelemetryPublisher::dropped() const {
  uint64_t n = 0;
  for (const auto& q : queues_) n += q->dropped();
  return n;
}

void TelemetryPublisher::Run() {
  // Telemetry never competes with a SCHED_FIFO control loop: normal priority, whatever the
  // thread that started it runs at.
  sched_param normal{};
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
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
