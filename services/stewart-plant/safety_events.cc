#include "services/stewart-plant/safety_events.h"

#include <spdlog/spdlog.h>

#include "common/service/clock.h"

namespace stewart {

SafetyEventPublisher::SafetyEventPublisher(const StewartConfig& config,
                                           const dds::Participant& participant,
                                           const dds::Topics& topics,
                                           const dds::ParticipantIds* controllers,
                                           const dds::ParticipantIds* cueings, PlantRunStats* stats)
    : config_(config),
      writer_(participant, topics.safety_event,
              dds::TopicQos(dds::kSafetyEventTopic, dds::Role::kWriter)),
      controllers_(controllers),
      cueings_(cueings),
      stats_(stats) {}

std::string SafetyEventPublisher::Guid(const SupervisorEvent& e, std::uint64_t halves[2]) const {
  const bool reference = e.kind == SupervisorEvent::Kind::kReferenceRefused ||
                         (e.kind == SupervisorEvent::Kind::kBound && e.state_seq == 1);
  const dds::ParticipantIds::Entry* c =
      reference ? cueings_->Find(e.writer) : controllers_->Find(e.writer);
  halves[0] = c != nullptr ? c->writer_halves[0] : 0;
  halves[1] = c != nullptr ? c->writer_halves[1] : 0;
  return c != nullptr ? c->writer_hex : "?";
}

void SafetyEventPublisher::Log(const SupervisorEvent& e) {
  std::uint64_t halves[2];
  switch (e.kind) {
    case SupervisorEvent::Kind::kCommandRefused:
    case SupervisorEvent::Kind::kReferenceRefused: {
      const std::string guid = Guid(e, halves);
      spdlog::warn("{} from writer {} refused: {} (state_seq {})",
                   e.kind == SupervisorEvent::Kind::kCommandRefused ? "command" : "reference", guid,
                   ToString(static_cast<Refusal>(e.reason)), e.state_seq);
      if (static_cast<Refusal>(e.reason) == Refusal::kForeignWriter) {
        stats_->foreign_writers.push_back(guid);
      }
      break;
    }
    case SupervisorEvent::Kind::kEngageRefused:
    case SupervisorEvent::Kind::kResetRefused:
      spdlog::warn("{} refused: {}",
                   e.kind == SupervisorEvent::Kind::kEngageRefused ? "engage" : "reset",
                   ToString(static_cast<RequestRefusal>(e.reason)));
      break;
    case SupervisorEvent::Kind::kBound: {
      spdlog::info("bound {} {}", e.state_seq == 0 ? "controller" : "cueing", Guid(e, halves));
      const std::uint64_t wanted = 1 + config_.service.standby_controllers;
      if (e.state_seq == 1 && e.count < wanted) {
        spdlog::warn(
            "engaged with {} of {} controllers: no hot standby qualified, a stalled "
            "controller now faults the platform",
            e.count, wanted);
      }
      break;
    }
    case SupervisorEvent::Kind::kUnbound:
      spdlog::info("controller and cueing unbound (idle)");
      break;
  }
}

void SafetyEventPublisher::Drain(SafetySupervisor* supervisor, double platform_time) {
  if (supervisor->events() == 0) return;
  const std::int64_t now = MonotonicNs();
  for (int i = 0; i < supervisor->events(); ++i) {
    const SupervisorEvent& e = supervisor->event(i);
    const bool refusal = e.kind == SupervisorEvent::Kind::kCommandRefused ||
                         e.kind == SupervisorEvent::Kind::kReferenceRefused;
    if (refusal) {
      const EventThrottle::Verdict v = throttle_.Admit(e, now);
      if (!v.publish) continue;
      if (v.first) Log(e);
    } else {
      Log(e);
    }
    stewart_msg_SafetyEvent msg{};
    msg.platform_id = config_.service.platform_id;
    msg.seq = seq_++;
    msg.stamp_ns = WallClockNs();
    msg.platform_time = platform_time;
    msg.kind = static_cast<stewart_msg_SafetyEventKind>(e.kind);
    msg.reason = e.reason;
    Guid(e, msg.writer_guid);
    msg.state_seq = e.state_seq;
    msg.count = e.count;
    if (writer_.Write(msg) != DDS_RETCODE_OK) ++stats_->events_unwritten;
  }
  supervisor->ClearEvents();
}

}  // namespace stewart
