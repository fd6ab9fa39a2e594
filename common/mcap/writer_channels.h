#pragma once

// The recorder's channels of one topic, one per writer, each named by the topic and carrying
// the writer's identity in its metadata: every message's writer is its channel's
// `dds_writer_guid` (topics read directly) or `dds_participant_guid` (service outputs read
// from telemetry batches, which the participant's own writer of the topic published; the
// batch writer is `dds_batch_writer_guid`). Pure bookkeeping: the caller asks discovery who a
// writer is (common/dds MatchedWriterIdentity) and makes the channels (RotatingWriter).

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/mcap/recorded_set.h"
#include "common/util/seq_window.h"

namespace stewart::mcap {

// What discovery says of a writer.
struct WriterInfo {
  std::string writer_guid = "?";  // "?": unknown; such a writer is never taken for another
  std::string participant_guid = "?";
  bool keeps_history = false;  // it offers TRANSIENT_LOCAL: it may deliver a sample twice
};

class WriterChannels {
 public:
  // Makes a channel of the topic with this writer metadata; returns its id.
  using MakeChannel = std::function<std::uint16_t(const std::map<std::string, std::string>&)>;

  // batched: the topic is read from telemetry batches. previous (may be null): what the set's
  // earlier files hold (the writers' history is sent to a recorder that joins late), whose
  // channels carry the topic as `dds_topic` in their metadata.
  WriterChannels(MakeChannel make, bool batched, std::string topic, const RecordedSet* previous)
      : make_(std::move(make)), batched_(batched), topic_(std::move(topic)), previous_(previous) {}

  struct Entry {
    std::uint64_t writer;  // the matched writer's DDS instance handle (one per writer)
    std::uint16_t channel;
    std::int64_t recorded_up_to;  // -1: nothing of this writer recorded before
    std::string writer_guid;
    // A writer that keeps a history (transient-local) can deliver a sample twice: on both of
    // a host topic's readers, or its history again once re-discovered (its lease expired in a
    // network outage or a paused machine: a new DDS handle). Its sequence numbers taken so far
    // (shared by its entries); nullptr: a volatile writer, every sample kept (a foreign host's
    // seq need not even count up).
    std::shared_ptr<SeqWindow> seen;
  };

  // The entry of the writer with handle `writer`, nullptr before Add (valid until Add).
  Entry* Find(std::uint64_t writer);
  // The entry of a writer seen for the first time: a re-discovered one (its GUID known under
  // another handle) shares that one's channel and window; any other gets a new channel.
  // Valid until the next Add.
  Entry& Add(std::uint64_t writer, const WriterInfo& info);

 private:
  MakeChannel make_;
  bool batched_;
  std::string topic_;
  const RecordedSet* previous_;
  std::vector<Entry> channels_;
};

}  // namespace stewart::mcap
