#include "services/stewart-recorder/recorder_node.h"

#include <time.h>

#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include <google/protobuf/descriptor.pb.h>
#include <spdlog/spdlog.h>

#include "common/dds/topics.h"
#include "common/mcap/mcap_writer.h"
#include "common/util/sequence_tracker.h"
#include "services/stewart-recorder/proto_translate.h"

namespace stewart {
namespace {

using dds::MonotonicNs;

// What the topics' listeners share: the file, the run's counts, and the mutex around both
// (listeners of different topics may run on different Cyclone threads; the main thread
// flushes).
struct RecordingSink {
  std::mutex mutex;
  mcap::McapWriter* writer;
  RecorderRunStats* stats;
  bool closed = false;  // the file is closed: listeners still running write nothing
};

// One recorded topic: its reader, its channel, and the per-platform sequence tracking. Samples
// are taken and written in the reader's data-available listener, on the Cyclone thread that
// delivered them: no wake-up of another thread per sample (at ~10 000 lockstep steps/s the
// recorder takes 40 000 samples/s; a waitset wake-up for each cost a context switch each and
// took CPU from the control loop on a 2-core machine).
class RecordedTopicBase {
 public:
  virtual ~RecordedTopicBase() = default;
  // Takes and writes whatever is waiting (the caller holds the sink's mutex).
  virtual void DrainLocked() = 0;
};

template <typename Idl, typename Proto>
class RecordedTopic final : public RecordedTopicBase {
 public:
  // `channel` and `stats` are made before any reader exists (listeners start at once).
  RecordedTopic(const dds::Participant& p, const dds::Topic& topic, RecordingSink* sink,
                uint16_t channel, TopicRecordStats* stats)
      : sink_(sink),
        stats_(stats),
        channel_(channel),
        reader_(p, topic, dds::TopicQos(topic.name(), dds::Role::kRecorder), [this] {
          const std::lock_guard<std::mutex> lock(sink_->mutex);
          DrainLocked();
        }) {}

  void DrainLocked() override {
    if (sink_->closed) return;
    for (;;) {
      const int n = reader_.Take(&samples_, &infos_, kBatch);
      if (n < 0) break;
      const auto now = static_cast<uint64_t>(dds::WallClockNs());
      for (size_t i = 0; i < static_cast<size_t>(n); ++i) {
        const Idl& s = samples_[i];
        Track(s.platform_id, s.seq);
        proto_.Clear();
        ToProto(s, &proto_);
        proto_.SerializeToString(&buffer_);
        const auto published = static_cast<uint64_t>(infos_[i].source_timestamp);
        sink_->writer->WriteMessage(channel_, static_cast<uint32_t>(s.seq), now, published,
                                    buffer_);
      }
      sink_->stats->messages += n;
      if (static_cast<size_t>(n) < kBatch) break;
    }
  }

 private:
  static constexpr size_t kBatch = 64;

  void Track(uint32_t platform_id, uint64_t seq) {
    SequenceTracker& t = trackers_[platform_id];
    const SequenceCounts before = t.counts();
    t.Add(seq);
    const SequenceCounts& after = t.counts();
    ++stats_->samples;
    stats_->lost += after.lost - before.lost;
    stats_->duplicates += after.duplicates - before.duplicates;
    stats_->restarts += after.restarts - before.restarts;
  }

  RecordingSink* sink_;
  TopicRecordStats* stats_;
  uint16_t channel_;
  std::vector<Idl> samples_;
  std::vector<dds_sample_info_t> infos_;
  Proto proto_;
  std::string buffer_;
  std::map<uint32_t, SequenceTracker> trackers_;  // per platform id
  dds::Reader<Idl> reader_;                       // last: its listener uses everything above
};

}  // namespace

int RunRecorder(const StewartConfig& config, const std::string& path, StopSignal* stop,
                RecorderRunStats* stats) {
  dds::Participant participant(config.service.domain);
  dds::Topics topics(participant);
  dds::GuardCondition guard(participant);
  dds::WaitSet waitset(participant);
  const StopWake stop_wake(stop, [&guard] { guard.Trigger(); });

  mcap::McapWriter writer(path, "", std::string("stewart-recorder ") + STEWART_VERSION);
  writer.WriteMetadata(
      "stewart_run",
      {{"software_version", STEWART_VERSION},
       {"config_source", config.source},
       {"config_toml", config.text},
       {"domain", std::to_string(config.service.domain)},
       {"loop", config.service.loop == LoopMode::kLockstep ? "lockstep" : "realtime"}});
  // One schema per message type, as MCAP readers expect: name = the full protobuf type name,
  // data = the FileDescriptorSet of idl/stewart.proto (it has no imports).
  auto schema_for = [&](const google::protobuf::Descriptor* d) {
    google::protobuf::FileDescriptorSet set;
    d->file()->CopyTo(set.add_file());
    return writer.AddSchema(d->full_name(), "protobuf", set.SerializeAsString());
  };
  // Every channel (and its counts) exists before the first reader, whose listener may run at
  // once on a Cyclone thread.
  RecordingSink sink{{}, &writer, stats};
  std::vector<std::function<std::unique_ptr<RecordedTopicBase>()>> readers;
  auto add = [&]<typename Idl, typename Proto>(const dds::Topic& t) {
    const uint16_t channel = writer.AddChannel(
        schema_for(Proto::descriptor()), t.name(), "protobuf",
        {{"dds_topic", t.name()}, {"proto_type", Proto::descriptor()->full_name()}});
    TopicRecordStats* topic_stats = &stats->topics[t.name()];
    readers.push_back([&participant, &t, &sink, channel, topic_stats] {
      return std::make_unique<RecordedTopic<Idl, Proto>>(participant, t, &sink, channel,
                                                         topic_stats);
    });
  };
  add.operator()<stewart_msg_PoseDemand, msg::PoseDemand>(topics.pose_demand);
  add.operator()<stewart_msg_VehicleMotion, msg::VehicleMotion>(topics.vehicle_motion);
  add.operator()<stewart_msg_Reference, msg::Reference>(topics.reference);
  add.operator()<stewart_msg_PlatformState, msg::PlatformState>(topics.platform_state);
  add.operator()<stewart_msg_ActuatorCommand, msg::ActuatorCommand>(topics.actuator_command);
  add.operator()<stewart_msg_ControllerStatus, msg::ControllerStatus>(topics.controller_status);
  add.operator()<stewart_msg_ModeRequest, msg::ModeRequest>(topics.mode_request);
  add.operator()<stewart_msg_PlatformMode, msg::PlatformMode>(topics.platform_mode);
  writer.Flush();
  std::vector<std::unique_ptr<RecordedTopicBase>> recorded;
  for (const auto& make : readers) recorded.push_back(make());
  waitset.Attach(guard.get(), -1);
  spdlog::info("recording domain {} to {}", config.service.domain, path);

  // The main thread only flushes: every flush_interval, and at a stop.
  const auto flush_interval =
      std::chrono::nanoseconds(static_cast<int64_t>(config.recorder.flush_interval * 1e9));
  while (!stop->stop_requested()) {
    waitset.Wait(flush_interval);
    const std::lock_guard<std::mutex> lock(sink.mutex);
    writer.Flush();
  }
  const std::lock_guard<std::mutex> lock(sink.mutex);
  for (auto& r : recorded) r->DrainLocked();  // what arrived last
  writer.Close();
  sink.closed = true;
  stats->bytes = writer.bytes_written();
  return 0;
}

}  // namespace stewart
