#include "services/stewart-recorder/recorder_node.h"

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <google/protobuf/descriptor.pb.h>
#include <spdlog/spdlog.h>

#include "common/dds/proto_convert.h"
#include "common/dds/telemetry.h"
#include "common/dds/topics.h"
#include "common/mcap/recorded_set.h"
#include "common/mcap/rotating_writer.h"
#include "common/mcap/writer_channels.h"
#include "common/security/identity.h"
#include "common/service/clock.h"
#include "common/util/durations.h"
#include "common/util/recorder_stats.h"

namespace stewart {
namespace {

// One recorded topic: its channel and the per-platform sequence tracking of its samples.
// The readers have no listener: the main thread takes from all of them every
// service.telemetry_interval (the cadence at which the telemetry batches arrive). Per-sample
// listeners or waitset wake-ups cost a call or a context switch per sample, at ~10 000
// lockstep steps/s 40 000 of them a second, on the cores the control loop runs on.
class RecordedTopicBase {
 public:
  virtual ~RecordedTopicBase() = default;
  // Takes and writes whatever is waiting; returns the number of samples written.
  virtual long long Drain(mcap::RotatingWriter* writer) = 0;
  // The writers its reader matches now.
  virtual uint32_t MatchedWriters() const = 0;
};

// The channel of the writer of a sample `reader` took (common/mcap/writer_channels.h):
// discovery says who the writer is the first time.
mcap::WriterChannels::Entry& ChannelOf(mcap::WriterChannels* channels, dds_entity_t reader,
                                       dds_instance_handle_t writer) {
  if (mcap::WriterChannels::Entry* e = channels->Find(writer)) return *e;
  dds::WriterIdentity id;
  mcap::WriterInfo info;  // "?": discovery does not say (no longer matched)
  if (dds::MatchedWriterIdentity(reader, writer, &id)) {
    info = {id.writer_guid, id.participant_guid, id.keeps_history};
  }
  return channels->Add(writer, info);
}

// Whether to write sample `seq` of `channel`'s writer (common/util/recorder_stats.h).
bool ShouldWrite(uint64_t seq, const mcap::WriterChannels::Entry& channel,
                 TopicRecordStats* stats) {
  return ShouldRecord(seq, channel.recorded_up_to, channel.seen.get(), stats);
}

template <typename Idl, typename Proto>
class ChannelWriter {
 public:
  explicit ChannelWriter(TopicRecordStats* stats) : counter_(stats) {}

  // One MCAP message: log_time the time it was taken, publish_time `published`.
  void Write(mcap::RotatingWriter* writer, uint16_t channel, const Idl& s, uint64_t now,
             uint64_t published) {
    counter_.Add(channel, s.platform_id, s.seq);
    proto_.Clear();
    dds::IdlToProto(s, &proto_);
    proto_.SerializeToString(&buffer_);
    writer->WriteMessage(channel, static_cast<uint32_t>(s.seq), now, published, buffer_);
  }

 private:
  TopicSequenceCounter counter_;
  Proto proto_;
  std::string buffer_;
};

// A topic published sample by sample (hosts' inputs, mode requests, the platform mode, safety
// events): publish_time is the sample's DDS source timestamp. With `history`, a second reader,
// transient-local, takes the history that hosts' writers keep for late joiners (HostWriterQos:
// a restarted recorder is sent what it missed); the volatile one matches every writer (a
// transient-local reader does not match a foreign host's volatile writer). A writer that keeps
// a history is recorded from the history reader only, in its order (the history, then live);
// what the volatile reader takes of it is a second copy.
template <typename Idl, typename Proto>
class RecordedTopic final : public RecordedTopicBase {
 public:
  RecordedTopic(const dds::Participant& p, const dds::Topic& topic,
                mcap::WriterChannels::MakeChannel make, TopicRecordStats* stats,
                const mcap::RecordedSet* previous, bool history)
      : channels_(std::move(make), /*batched=*/false, topic.name(), previous),
        stats_(stats),
        out_(stats),
        reader_(p, topic, dds::TopicQos(topic.name(), dds::Role::kRecorder)) {
    if (history) {
      dds::Qos q = dds::TopicQos(topic.name(), dds::Role::kRecorder);
      q.TransientLocal();
      history_reader_.emplace(p, topic, q);
    }
  }

  uint32_t MatchedWriters() const override { return reader_.MatchedWriters(); }

  long long Drain(mcap::RotatingWriter* writer) override {
    long long total = Drain(writer, &reader_, history_reader_.has_value());
    if (history_reader_) total += Drain(writer, &*history_reader_, false);
    return total;
  }

 private:
  // other_reader_keeps_history: the writers that keep a history are the other reader's.
  long long Drain(mcap::RotatingWriter* writer, dds::Reader<Idl>* reader,
                  bool other_reader_keeps_history) {
    long long total = 0;
    for (;;) {
      const int n = reader->Take(&samples_, &infos_, kTake);
      if (n < 0) break;
      const auto now = static_cast<uint64_t>(WallClockNs());
      for (size_t i = 0; i < static_cast<size_t>(n); ++i) {
        const mcap::WriterChannels::Entry& channel =
            ChannelOf(&channels_, reader->get(), infos_[i].publication_handle);
        if (other_reader_keeps_history && channel.seen != nullptr) {
          ++stats_->second_copies;
          continue;
        }
        if (!ShouldWrite(samples_[i].seq, channel, stats_)) continue;
        out_.Write(writer, channel.channel, samples_[i], now,
                   static_cast<uint64_t>(infos_[i].source_timestamp));
        ++total;
      }
      if (static_cast<size_t>(n) < kTake) break;
    }
    return total;
  }

  static constexpr size_t kTake = 64;
  mcap::WriterChannels channels_;
  TopicRecordStats* stats_;
  ChannelWriter<Idl, Proto> out_;
  std::vector<Idl> samples_;
  std::vector<dds_sample_info_t> infos_;
  dds::Reader<Idl> reader_;
  std::optional<dds::Reader<Idl>> history_reader_;
};

// A service output, recorded from its telemetry batches (common/dds/telemetry.h) on the
// channels of the output's own topic, one message per sample: publish_time is the sample's
// stamp_ns (taken just before the service published it), not the batch's time.
template <typename Idl, typename Proto>
class RecordedBatchTopic final : public RecordedTopicBase {
 public:
  using Batch = typename dds::TelemetryBatch<Idl>::type;

  RecordedBatchTopic(const dds::Participant& p, const dds::Topic& topic,
                     const dds::Topic& batch_topic, mcap::WriterChannels::MakeChannel make,
                     TopicRecordStats* stats, const mcap::RecordedSet* previous)
      : channels_(std::move(make), /*batched=*/true, topic.name(), previous),
        stats_(stats),
        out_(stats),
        reader_(p, batch_topic, dds::TelemetryReaderQos()) {}

  uint32_t MatchedWriters() const override { return reader_.MatchedWriters(); }

  long long Drain(mcap::RotatingWriter* writer) override {
    long long total = 0;
    for (;;) {
      const auto now = static_cast<uint64_t>(WallClockNs());
      const int n = reader_.TakeLoaned(kTake, [&](const Batch& b, const dds_sample_info_t& info) {
        const mcap::WriterChannels::Entry& channel =
            ChannelOf(&channels_, reader_.get(), info.publication_handle);
        for (uint32_t i = 0; i < b.samples._length; ++i) {
          const Idl& s = b.samples._buffer[i];
          if (!ShouldWrite(s.seq, channel, stats_)) continue;
          out_.Write(writer, channel.channel, s, now, static_cast<uint64_t>(s.stamp_ns));
          ++total;
        }
      });
      if (n < static_cast<int>(kTake)) break;
    }
    return total;
  }

 private:
  static constexpr size_t kTake = 16;
  mcap::WriterChannels channels_;
  TopicRecordStats* stats_;
  ChannelWriter<Idl, Proto> out_;
  dds::Reader<Batch> reader_;
};

}  // namespace

int RunRecorder(const StewartConfig& config, const std::string& path, StopSignal* stop,
                RecorderRunStats* stats, int wait_for_controllers) {
  dds::Participant participant(config.service.domain,
                               security::ServiceParticipantOptions(config, "recorder"));
  dds::Topics topics(participant);
  dds::GuardCondition guard(participant);
  dds::WaitSet waitset(participant);
  const StopWake stop_wake(stop, [&guard] { guard.Trigger(); });

  // A restarted recorder continues the set: what its predecessor recorded is not recorded again.
  const mcap::RecordedSet previous =
      mcap::ScanRecordedSet(path, static_cast<uint64_t>(SecondsToNs(config.recorder.catch_up)));
  for (const auto& f : previous.files) {
    spdlog::info("continuing the set of {}: {} holds {} messages{}", path, f.path, f.messages,
                 f.ok ? "" : " (" + f.error + ")");
  }
  mcap::RotationLimits limits;
  limits.max_bytes = static_cast<uint64_t>(config.recorder.max_file_bytes);
  limits.max_duration_ns = static_cast<uint64_t>(SecondsToNs(config.recorder.max_file_seconds));
  const auto wall_ns = [] { return static_cast<uint64_t>(WallClockNs()); };
  mcap::RotatingWriter writer(path, "", std::string("stewart-recorder ") + STEWART_VERSION, limits,
                              wall_ns());
  writer.WriteMetadata(
      "stewart_run",
      {{"software_version", STEWART_VERSION},
       {"config_source", config.source},
       {"config_toml", config.text},
       {"domain", std::to_string(config.service.domain)},
       {"loop", config.service.loop == LoopMode::kLockstep ? "lockstep" : "realtime"}},
      /*every_file=*/true);
  // One schema per message type, as MCAP readers expect: name = the full protobuf type name,
  // data = the FileDescriptorSet of idl/stewart.proto (it has no imports).
  auto schema_for = [&](const google::protobuf::Descriptor* d) {
    google::protobuf::FileDescriptorSet set;
    d->file()->CopyTo(set.add_file());
    return writer.AddSchema(d->full_name(), "protobuf", set.SerializeAsString());
  };
  // The services' high-rate outputs are recorded from their telemetry batches
  // (common/dds/telemetry.h); the inputs from hosts and operators and the platform mode from
  // their own topics.
  std::vector<std::unique_ptr<RecordedTopicBase>> recorded;
  // A topic's channels are made as its writers appear (mcap::WriterChannels).
  auto channels_of = [&](const dds::Topic& t, const google::protobuf::Descriptor* d) {
    const uint16_t schema = schema_for(d);
    return [&writer, schema, topic = t.name(),
            type = d->full_name()](const std::map<std::string, std::string>& writer_meta) {
      std::map<std::string, std::string> meta = writer_meta;
      meta["dds_topic"] = topic;
      meta["proto_type"] = type;
      return writer.AddChannel(schema, topic, "protobuf", meta);
    };
  };
  auto add = [&]<typename Idl, typename Proto>(const dds::Topic& t, bool history = false) {
    recorded.push_back(std::make_unique<RecordedTopic<Idl, Proto>>(
        participant, t, channels_of(t, Proto::descriptor()), &stats->topics[t.name()], &previous,
        history));
  };
  auto add_batched = [&]<typename Idl, typename Proto>(const dds::Topic& t,
                                                       const dds::Topic& batch_topic) {
    recorded.push_back(std::make_unique<RecordedBatchTopic<Idl, Proto>>(
        participant, t, batch_topic, channels_of(t, Proto::descriptor()), &stats->topics[t.name()],
        &previous));
    return recorded.back().get();
  };
  // The hosts' inputs: with the history their writers keep (HostWriterQos).
  add.operator()<stewart_msg_PoseDemand, msg::PoseDemand>(topics.pose_demand, true);
  add.operator()<stewart_msg_VehicleMotion, msg::VehicleMotion>(topics.vehicle_motion, true);
  const RecordedTopicBase* reference_batches =
      add_batched.operator()<stewart_msg_Reference, msg::Reference>(topics.reference,
                                                                    topics.reference_telemetry);
  add_batched.operator()<stewart_msg_PlatformState, msg::PlatformState>(
      topics.platform_state, topics.platform_state_telemetry);
  const RecordedTopicBase* command_batches =
      add_batched.operator()<stewart_msg_ActuatorCommand, msg::ActuatorCommand>(
          topics.actuator_command, topics.actuator_command_telemetry);
  const RecordedTopicBase* status_batches =
      add_batched.operator()<stewart_msg_ControllerStatus, msg::ControllerStatus>(
          topics.controller_status, topics.controller_status_telemetry);
  add.operator()<stewart_msg_ModeRequest, msg::ModeRequest>(topics.mode_request, true);
  add.operator()<stewart_msg_PlatformMode, msg::PlatformMode>(topics.platform_mode);
  add.operator()<stewart_msg_SafetyEvent, msg::SafetyEvent>(topics.safety_event);
  // Every writer of a stewart_ topic that discovery reports, as one "dds_writer" metadata
  // record each (first seen): the writers whose samples the plant refused (and so the recorder
  // never sees on the telemetry topics) are listed too.
  dds::PublicationWatch publications(participant.get(), "stewart_");
  auto record_writers = [&] {
    publications.Poll([&](const dds::WriterIdentity& id) {
      writer.WriteMetadata("dds_writer",
                           {{"writer_guid", id.writer_guid},
                            {"participant_guid", id.participant_guid},
                            {"topic", id.topic},
                            {"type_name", id.type_name},
                            {"participant", id.participant_user_data},
                            {"first_seen_ns", std::to_string(WallClockNs())}},
                           /*every_file=*/true);
      ++stats->writers_seen;
    });
  };
  writer.Flush();
  waitset.Attach(guard.get(), -1);
  if (wait_for_controllers > 0) {
    const auto matched = [&] {
      return reference_batches->MatchedWriters() >= 1 &&
             command_batches->MatchedWriters() >= static_cast<uint32_t>(wait_for_controllers) &&
             status_batches->MatchedWriters() >= static_cast<uint32_t>(wait_for_controllers);
    };
    const int64_t until = MonotonicNs() + SecondsToNs(config.service.startup_timeout);
    while (!matched() && MonotonicNs() < until && !stop->stop_requested()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (!matched()) {
      spdlog::warn(
          "ready without every writer: {} reference, {} command, {} status batch "
          "writers matched of 1, {}, {}",
          reference_batches->MatchedWriters(), command_batches->MatchedWriters(),
          status_batches->MatchedWriters(), wait_for_controllers, wait_for_controllers);
    }
  }
  spdlog::info("recording domain {} to {}", config.service.domain, writer.path());
  NotifyReady();

  const auto poll = ToNanoseconds(config.service.telemetry_interval);
  const auto flush_ns = SecondsToNs(config.recorder.flush_interval);
  int64_t next_flush = MonotonicNs() + flush_ns;
  // Between drains: a file that reached its limit is ended and the next one opened.
  const auto rotate = [&] {
    const std::string was = writer.path();
    if (writer.MaybeRotate(wall_ns()))
      spdlog::info("{} ended; recording to {}", was, writer.path());
  };
  while (!stop->stop_requested() && writer.ok()) {
    waitset.Wait(poll);  // only the stop's guard condition wakes it early
    for (auto& r : recorded) stats->messages += r->Drain(&writer);
    record_writers();
    if (MonotonicNs() >= next_flush) {
      writer.Flush();
      next_flush = MonotonicNs() + flush_ns;
    }
    rotate();
  }
  if (writer.ok()) {
    for (auto& r : recorded) stats->messages += r->Drain(&writer);  // what arrived last
    record_writers();
  }
  const bool closed = writer.Close();
  stats->bytes = writer.bytes_written();
  stats->files = writer.files();
  stats->unwritten = static_cast<long long>(writer.messages_unwritten());
  stats->last_file = writer.path();
  if (!closed) {
    // The disk failed (full, an I/O error, the file-size limit): what is in the files stays
    // readable; the platform does not depend on the recorder, so it stops here, loudly.
    stats->error = writer.error();
    spdlog::error(
        "recording stopped: {}; {} messages taken are in no file; the files so far "
        "end at their last complete record",
        stats->error, stats->unwritten);
    return 4;
  }
  return 0;
}

}  // namespace stewart
