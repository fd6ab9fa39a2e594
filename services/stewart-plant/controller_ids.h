#pragma once

// The controllers the plant hears, known by their DDS participant: a controller's command
// writer and its status writer share one id, so that a hot standby that qualifies by its
// ControllerStatus answers (its commands reach the plant only once it owns the topic) is bound
// as the controller whose commands later arrive. Ids are small integers given in the order
// the participants are first heard; 0 means unknown (no longer matched, or the table is full:
// such samples are refused as foreign, never applied).

#include <dds/dds.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "common/dds/dds.h"
#include "common/plant/safety_supervisor.h"

namespace stewart {

class ControllerIds {
 public:
  static constexpr std::size_t kMaxParticipants = 16;

  struct Entry {
    dds_guid_t participant{};
    std::uint64_t participant_halves[2] = {0, 0};  // PlatformState.controller_guid
    std::string writer_hex;                        // its command writer (or first writer) GUID
    std::uint64_t writer_halves[2] = {0, 0};       // SafetyEvent.writer_guid
    bool command_writer = false;                   // writer_* are its command writer's
  };

  // The id of writer `handle` matched by `reader`; `command` when reader reads commands.
  WriterId Of(dds_entity_t reader, dds_instance_handle_t handle, bool command) {
    for (const auto& [h, id] : handles_) {
      if (h == handle) return id;
    }
    dds_guid_t writer{}, participant{};
    if (!dds::MatchedWriterGuids(reader, handle, &writer, &participant)) return 0;
    WriterId id = 0;
    for (std::size_t i = 0; i < entries_.size(); ++i) {
      if (std::memcmp(entries_[i].participant.v, participant.v, 16) == 0) id = i + 1;
    }
    if (id == 0) {
      if (entries_.size() >= kMaxParticipants) return 0;
      Entry e;
      e.participant = participant;
      dds::GuidHalves(participant, e.participant_halves);
      entries_.push_back(e);
      id = entries_.size();
    }
    Entry& e = entries_[id - 1];
    if (!e.command_writer) {  // the command writer's GUID names it in events and reports
      e.writer_hex = dds::GuidHex(writer);
      dds::GuidHalves(writer, e.writer_halves);
      e.command_writer = command;
    }
    if (handles_.size() >= 64) handles_.clear();  // re-looked up as they come
    handles_.emplace_back(handle, id);
    return id;
  }

  // The entry of `id`, nullptr for 0 or an id never given.
  const Entry* Find(WriterId id) const {
    return id >= 1 && id <= entries_.size() ? &entries_[id - 1] : nullptr;
  }

 private:
  std::vector<Entry> entries_;
  std::vector<std::pair<dds_instance_handle_t, WriterId>> handles_;
};

}  // namespace stewart
