#pragma once

// The writers the plant hears, known by their DDS participant (ParticipantIds; the plant's
// controllers and its cueings): a controller's command
// writer and its status writer share one id, so that a hot standby that qualifies by its
// ControllerStatus answers (its commands reach the plant only once it owns the topic) is bound
// as the controller whose commands later arrive. Ids count up from 1 in the order the
// participants are first heard and are never given twice (a restarted controller is a new
// participant and a new id, so no binding passes to it). At most kMaxParticipants are kept:
// when a new one comes to a full table, the entries of participants no longer matched by any
// watched reader are dropped; when every entry is still on the domain the newcomer gets 0,
// which means unknown and is refused as foreign, never applied. The plant keeps a second table
// for the cueings (the reference reader's writers), for the same reason: a participant
// re-discovered after its lease expired has new DDS handles and is still the one bound.

#include <dds/dds.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "common/dds/dds.h"

namespace stewart::dds {

// A participant's id: the safety supervisor's ParticipantId (common/plant/safety_supervisor.h).
using ParticipantId = std::uint64_t;

class ParticipantIds {
 public:
  static constexpr std::size_t kMaxParticipants = 16;

  struct Entry {
    ParticipantId id = 0;
    dds_guid_t participant{};
    std::uint64_t participant_halves[2] = {0, 0};  // PlatformState.controller_guid
    std::string writer_hex;                        // its command writer (or first writer) GUID
    std::uint64_t writer_halves[2] = {0, 0};       // SafetyEvent.writer_guid
    bool command_writer = false;                   // writer_* are its command writer's
  };

  // A reader whose matched writers keep their participants' entries (the command reader and,
  // with hot standby, the status reader).
  void Watch(dds_entity_t reader) { watched_.push_back(reader); }

  // The id of writer `handle` matched by `reader`; `command` when reader reads commands.
  ParticipantId Of(dds_entity_t reader, dds_instance_handle_t handle, bool command) {
    for (const auto& [h, id] : handles_) {
      if (h == handle) return id;
    }
    dds_guid_t writer{}, participant{};
    if (!MatchedWriterGuids(reader, handle, &writer, &participant)) return 0;
    Entry* e = FindParticipant(participant);
    if (e == nullptr) {
      if (entries_.size() >= kMaxParticipants) DropDeparted();
      if (entries_.size() >= kMaxParticipants) return 0;
      Entry fresh;
      fresh.id = next_id_++;
      fresh.participant = participant;
      GuidHalves(participant, fresh.participant_halves);
      entries_.push_back(fresh);
      e = &entries_.back();
    }
    if (!e->command_writer) {  // the command writer's GUID names it in events and reports
      e->writer_hex = GuidHex(writer);
      GuidHalves(writer, e->writer_halves);
      e->command_writer = command;
    }
    if (handles_.size() >= 64) handles_.clear();  // re-looked up as they come
    handles_.emplace_back(handle, e->id);
    return e->id;
  }

  // The entry of `id`, nullptr for 0 or an id not (or no longer) held.
  const Entry* Find(ParticipantId id) const {
    for (const Entry& e : entries_) {
      if (e.id == id && id != 0) return &e;
    }
    return nullptr;
  }

  std::size_t size() const { return entries_.size(); }

 private:
  Entry* FindParticipant(const dds_guid_t& participant) {
    for (Entry& e : entries_) {
      if (std::memcmp(e.participant.v, participant.v, 16) == 0) return &e;
    }
    return nullptr;
  }

  // Drops the entries whose participant no watched reader matches any more.
  void DropDeparted() {
    std::vector<dds_guid_t> present;
    for (const dds_entity_t reader : watched_) {
      // Every matched writer (the count first), so that no live participant is missed.
      const dds_return_t count = dds_get_matched_publications(reader, nullptr, 0);
      std::vector<dds_instance_handle_t> handles(static_cast<std::size_t>(std::max(0, count)));
      const dds_return_t n = dds_get_matched_publications(reader, handles.data(), handles.size());
      for (dds_return_t i = 0; i < std::min<dds_return_t>(n, count); ++i) {
        dds_guid_t writer{}, participant{};
        if (MatchedWriterGuids(reader, handles[static_cast<std::size_t>(i)], &writer,
                               &participant)) {
          present.push_back(participant);
        }
      }
    }
    const auto departed = [&](const Entry& e) {
      return std::none_of(present.begin(), present.end(), [&](const dds_guid_t& p) {
        return std::memcmp(e.participant.v, p.v, 16) == 0;
      });
    };
    for (const Entry& e : entries_) {
      if (!departed(e)) continue;
      std::erase_if(handles_, [&](const auto& hid) { return hid.second == e.id; });
    }
    std::erase_if(entries_, departed);
  }

  std::vector<Entry> entries_;
  std::vector<std::pair<dds_instance_handle_t, ParticipantId>> handles_;
  std::vector<dds_entity_t> watched_;
  ParticipantId next_id_ = 1;
};

}  // namespace stewart::dds
