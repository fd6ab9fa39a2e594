#pragma once

// Telemetry batches of a service's high-rate outputs.
//
// The services write their control outputs (reference, platform state, actuator command,
// controller status) at once, one DDS sample each, to the processes that act on them. Each
// such sample is also pushed here: a copy goes into a bounded in-process queue, and one thread
// per process sends the queued copies every `interval` as batches (the *Batch types of
// idl/stewart.idl, up to kTelemetryBatchMax samples of one platform each) on the topic
// "<topic>_telemetry", from reliable transient-local writers that keep the last history_depth
// batches for late joiners (TelemetryQos). The recorder and other telemetry subscribers read
// those topics. A sample then costs the control loop one copy instead of a send (and the
// subscriber a receive, a delivery and a wake-up); a DDS sample and a datagram carry ~20 of
// them in a lockstep run. A slow subscriber can make the sending thread wait (up to the 1 s
// max blocking time), never the control loop.
//
// What is lost: a queue that reaches its capacity (the batch writer blocked that long by a
// subscriber that does not acknowledge) drops new copies and counts them (dropped()); a
// subscriber further behind than the history loses the oldest batches; the recorder sees both
// as gaps in the sequence numbers. What a recorder never saw at all (the tail of a run after
// its final death) is told by Published(): the samples each queue's topic carried, which the
// services write into their statistics files for stewart-telemetry summary to compare.

#include <pthread.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/dds/dds.h"
#include "common/dds/topics.h"
#include "common/util/durations.h"
#include "common/util/telemetry_published.h"
#include "stewart.h"

namespace stewart::dds {

// The IDL bound of every *Batch sequence.
inline constexpr size_t kTelemetryBatchMax = 32;

// The batch type of a topic type.
template <typename T>
struct TelemetryBatch;
template <>
struct TelemetryBatch<stewart_msg_Reference> {
  using type = stewart_msg_ReferenceBatch;
};
template <>
struct TelemetryBatch<stewart_msg_PlatformState> {
  using type = stewart_msg_PlatformStateBatch;
};
template <>
struct TelemetryBatch<stewart_msg_ActuatorCommand> {
  using type = stewart_msg_ActuatorCommandBatch;
};
template <>
struct TelemetryBatch<stewart_msg_ControllerStatus> {
  using type = stewart_msg_ControllerStatusBatch;
};

// The QoS of the batch writers: reliable (a write may wait up to 1 s for acknowledgements),
// transient-local with the last `history_depth` batches per platform kept for late joiners: a
// recorder restarted within that window is sent every batch it missed (TelemetryHistoryDepth
// in common/config sizes it to recorder.catch_up seconds). A subscriber that falls further
// behind than the history loses the oldest batches, which it sees as gaps in the sequence
// numbers; the writer does not wait for it.
Qos TelemetryQos(int32_t history_depth);
// The subscribers' QoS: reliable, transient-local (the history on joining), keep-all.
Qos TelemetryReaderQos();

// A mutex with priority inheritance: a SCHED_FIFO control thread that finds it held by the
// lower-priority sending thread lends it its priority until it is released, instead of
// waiting for the scheduler to run the sender (priority inversion).
class PiMutex {
 public:
  PiMutex() {
    pthread_mutexattr_t a;
    pthread_mutexattr_init(&a);
    pthread_mutexattr_setprotocol(&a, PTHREAD_PRIO_INHERIT);
    pthread_mutex_init(&m_, &a);
    pthread_mutexattr_destroy(&a);
  }
  ~PiMutex() { pthread_mutex_destroy(&m_); }
  PiMutex(const PiMutex&) = delete;
  PiMutex& operator=(const PiMutex&) = delete;
  void lock() { pthread_mutex_lock(&m_); }
  void unlock() { pthread_mutex_unlock(&m_); }

 private:
  pthread_mutex_t m_;
};

// What each queue's topic carried (common/util/telemetry_published.h).
using ::stewart::TelemetryPublished;
using ::stewart::WriteTelemetryPublished;

class TelemetryQueueBase {
 public:
  virtual ~TelemetryQueueBase() = default;
  // Writes everything queued as batches; called by the sending thread only.
  virtual void Send() = 0;
  virtual uint64_t dropped() const = 0;
  // Nothing when no sample was pushed.
  virtual void AddPublished(std::vector<TelemetryPublished>* out) const = 0;
};

template <typename T>
class TelemetryQueue final : public TelemetryQueueBase {
 public:
  using Batch = typename TelemetryBatch<T>::type;

  // batch_topic: the "<topic>_telemetry" topic of Batch.
  TelemetryQueue(const Participant& participant, const Topic& batch_topic, size_t capacity,
                 int32_t history_depth)
      : writer_(participant, batch_topic, TelemetryQos(history_depth)),
        capacity_(capacity),
        topic_(ControlTopicOf(batch_topic.name())) {
    pending_.reserve(capacity);
    sending_.reserve(capacity);
  }

  // Queues a copy of `sample`: no allocation, no system call, never blocks for long (the
  // sending thread holds the lock only to swap buffers). Returns false when the queue is
  // full and the copy was dropped.
  bool Push(const T& sample) {
    const std::lock_guard<PiMutex> lock(mutex_);
    // One platform per service: the count is the first platform's (another platform's
    // samples are sent all the same, but not counted here).
    if (!pushed_any_) {
      pushed_any_ = true;
      platform_id_ = sample.platform_id;
    }
    if (sample.platform_id == platform_id_) {
      published_ = std::max<uint64_t>(published_, sample.seq + 1);
    }
    if (pending_.size() >= capacity_) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    pending_.push_back(sample);
    return true;
  }

  void Send() override {
    {
      const std::lock_guard<PiMutex> lock(mutex_);
      pending_.swap(sending_);
    }
    size_t i = 0;
    while (i < sending_.size()) {
      // A run of at most kTelemetryBatchMax consecutive samples of one platform.
      size_t n = 1;
      while (i + n < sending_.size() && n < kTelemetryBatchMax &&
             sending_[i + n].platform_id == sending_[i].platform_id) {
        ++n;
      }
      Batch batch{};
      batch.platform_id = sending_[i].platform_id;
      batch.samples._buffer = &sending_[i];
      batch.samples._length = static_cast<uint32_t>(n);
      batch.samples._maximum = static_cast<uint32_t>(n);
      batch.samples._release = false;  // the buffer is ours
      // Reliable: a write may wait (up to the QoS max blocking time) while the subscribers'
      // acknowledgements lag; one that still fails loses its samples.
      if (writer_.Write(batch) != DDS_RETCODE_OK) {
        dropped_.fetch_add(n, std::memory_order_relaxed);
      }
      i += n;
    }
    sending_.clear();
  }

  uint64_t dropped() const override { return dropped_.load(std::memory_order_relaxed); }
  void AddPublished(std::vector<TelemetryPublished>* out) const override {
    const std::lock_guard<PiMutex> lock(mutex_);
    if (pushed_any_) out->push_back({topic_, platform_id_, published_});
  }
  // Telemetry subscribers currently matched.
  uint32_t MatchedReaders() const { return writer_.MatchedReaders(); }

 private:
  static std::string ControlTopicOf(const std::string& batch_topic) {
    const std::string suffix = kTelemetrySuffix;
    return batch_topic.ends_with(suffix) ? batch_topic.substr(0, batch_topic.size() - suffix.size())
                                         : batch_topic;
  }

  Writer<Batch> writer_;
  const size_t capacity_;
  const std::string topic_;
  mutable PiMutex mutex_;
  bool pushed_any_ = false;  // these three under mutex_
  uint32_t platform_id_ = 0;
  uint64_t published_ = 0;  // the highest seq pushed + 1
  std::vector<T> pending_;  // filled by Push
  std::vector<T> sending_;  // emptied by Send
  std::atomic<uint64_t> dropped_{0};
};

class TelemetryPublisher {
 public:
  // Queues hold `capacity` copies each: with the defaults, 2 s of a lockstep run (~15 000
  // steps/s) or 32 s at 1 kHz before a stalled subscriber costs a copy.
  static constexpr size_t kDefaultCapacity = 32768;

  // history_depth: batches each writer keeps for late joiners (TelemetryQos).
  TelemetryPublisher(const Participant& participant, std::chrono::nanoseconds interval,
                     int32_t history_depth);
  // interval_s: seconds (the config's service.telemetry_interval).
  TelemetryPublisher(const Participant& participant, double interval_s, int32_t history_depth)
      : TelemetryPublisher(participant, ToNanoseconds(interval_s), history_depth) {}
  // Stops the sending thread and sends what is still queued.
  ~TelemetryPublisher();
  TelemetryPublisher(const TelemetryPublisher&) = delete;
  TelemetryPublisher& operator=(const TelemetryPublisher&) = delete;

  // A queue of T sent on `batch_topic` (add them all before Start).
  template <typename T>
  TelemetryQueue<T>& Add(const Topic& batch_topic, size_t capacity = kDefaultCapacity) {
    auto q =
        std::make_unique<TelemetryQueue<T>>(participant_, batch_topic, capacity, history_depth_);
    TelemetryQueue<T>& ref = *q;
    queues_.push_back(std::move(q));
    return ref;
  }
  // Starts the sending thread. realtime_priority > 1 (the services' service.realtime_priority):
  // it runs under SCHED_FIFO one below that, i.e. below every control thread of every service
  // (the plant's run 5 above it), but never behind ordinary threads while it holds a lock (its
  // own queues' or Cyclone's) that a control thread needs. Otherwise it runs at normal
  // priority.
  void Start(int realtime_priority = 0);
  // Copies dropped so far, over all queues.
  uint64_t dropped() const;
  // What each queue's topic carried so far.
  std::vector<TelemetryPublished> Published() const;

 private:
  void Run(int realtime_priority);
  void SendAll();

  const Participant& participant_;
  std::chrono::nanoseconds interval_;
  int32_t history_depth_;
  std::vector<std::unique_ptr<TelemetryQueueBase>> queues_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread thread_;
};

// A control topic's writer with its telemetry copy, as the services write their outputs: Write
// sends the sample to the processes that act on it, counts a send that failed, and pushes the
// copy to `telemetry`'s queue for `batch_topic` whether or not the send succeeded (the seq is
// used: a recording should hold the sample, and Published() counts it). Construct it before
// `telemetry` is started; it must outlive none of `telemetry`'s queues (declare it after).
template <typename T>
class TelemetryWriter {
 public:
  TelemetryWriter(const Participant& participant, const Topic& topic, const Qos& qos,
                  TelemetryPublisher* telemetry, const Topic& batch_topic)
      : writer_(participant, topic, qos), copy_(telemetry->Add<T>(batch_topic)) {}

  // DDS_RETCODE_OK or the send's error (counted in failed()).
  [[nodiscard]] dds_return_t Write(const T& sample) {
    const dds_return_t rc = writer_.Write(sample);
    if (rc != DDS_RETCODE_OK) failed_.fetch_add(1, std::memory_order_relaxed);
    copy_.Push(sample);
    return rc;
  }
  // Sends that failed so far.
  uint64_t failed() const { return failed_.load(std::memory_order_relaxed); }
  // Readers of the control topic, and telemetry subscribers, currently matched.
  uint32_t MatchedReaders() const { return writer_.MatchedReaders(); }
  uint32_t MatchedTelemetryReaders() const { return copy_.MatchedReaders(); }
  dds_entity_t get() const { return writer_.get(); }

 private:
  Writer<T> writer_;
  TelemetryQueue<T>& copy_;
  std::atomic<uint64_t> failed_{0};
};

// What every service node stands on: its participant on the domain, the topic table, the
// telemetry publisher of its outputs' copies (started by the node once its TelemetryWriters
// exist), and a guard condition attached to a waitset, which the stop signal triggers to wake
// the node's waits. Declare it before the node's writers and readers.
struct NodeEndpoint {
  // telemetry_interval: s (service.telemetry_interval); history_depth: TelemetryQos's.
  NodeEndpoint(uint32_t domain, const ParticipantOptions& options, double telemetry_interval,
               int32_t history_depth)
      : participant(domain, options),
        topics(participant),
        telemetry(participant, telemetry_interval, history_depth),
        guard(participant),
        waitset(participant) {}

  Participant participant;
  Topics topics;
  TelemetryPublisher telemetry;
  GuardCondition guard;
  WaitSet waitset;
};

}  // namespace stewart::dds
