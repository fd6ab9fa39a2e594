#pragma once

// The safety supervisor's events on DDS: each one as a SafetyEvent sample (stewart_safety_event,
// plant -> all) naming the writer by its DDS GUID, and a log line. Refusals are published at
// most every 10 ms per kind, reason and writer (common/plant/event_throttle.h) with the running
// count, and the first of each is logged: a flood from a foreign writer costs a bounded number
// of events and lines.

#include <cstdint>
#include <string>

#include "common/config/stewart_config.h"
#include "common/dds/dds.h"
#include "common/dds/participant_ids.h"
#include "common/dds/topics.h"
#include "common/plant/event_throttle.h"
#include "common/plant/plant_run_stats.h"
#include "common/plant/safety_supervisor.h"

namespace stewart {

class SafetyEventPublisher {
 public:
  // controllers, cueings: the plant's tables of the writers it hears (the supervisor's
  // WriterIds), which name an event's writer.
  SafetyEventPublisher(const StewartConfig& config, const dds::Participant& participant,
                       const dds::Topics& topics, const dds::ParticipantIds* controllers,
                       const dds::ParticipantIds* cueings, PlantRunStats* stats);

  // Publishes and clears the supervisor's pending events (nothing to do, and no clock read,
  // in the common case of none); platform_time: s, the plant's at state k.
  void Drain(SafetySupervisor* supervisor, double platform_time);

 private:
  // The GUID (hex, and as halves) that names the writer of `e`: a controller by its command
  // writer, the cueing by its reference writer.
  std::string Guid(const SupervisorEvent& e, std::uint64_t halves[2]) const;
  void Log(const SupervisorEvent& e);

  const StewartConfig& config_;
  dds::Writer<stewart_msg_SafetyEvent> writer_;
  const dds::ParticipantIds* controllers_;
  const dds::ParticipantIds* cueings_;
  PlantRunStats* stats_;
  EventThrottle throttle_{10'000'000};
  std::uint64_t seq_ = 0;
};

}  // namespace stewart
