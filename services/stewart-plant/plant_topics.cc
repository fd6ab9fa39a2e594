#include "services/stewart-plant/plant_topics.h"

#include <algorithm>

#include <spdlog/spdlog.h>

#include "common/dds/translate.h"
#include "common/security/identity.h"
#include "common/service/clock.h"
#include "common/util/durations.h"

namespace stewart {

using dds::FromIdl6;
using dds::ToIdl;
static_assert(std::is_same_v<WriterId, dds::ParticipantId>);

PlantTopics::PlantTopics(const StewartConfig& config, PlantRunStats* stats,
                         std::function<void()> on_command)
    : config_(config),
      node_(config.service.domain, security::ServiceParticipantOptions(config, "plant"),
            config.service.telemetry_interval, TelemetryHistoryDepth(config)),
      state_writer_(node_.participant, node_.topics.platform_state,
                    dds::TopicQos(dds::kPlatformStateTopic, dds::Role::kWriter), &node_.telemetry,
                    node_.topics.platform_state_telemetry),
      mode_writer_(node_.participant, node_.topics.platform_mode,
                   dds::TopicQos(dds::kPlatformModeTopic, dds::Role::kWriter)),
      events_(config, node_.participant, node_.topics, &controller_ids_, &cueing_ids_, stats),
      command_reader_(node_.participant, node_.topics.actuator_command, CommandReaderQos(),
                      std::move(on_command)),
      reference_reader_(node_.participant, node_.topics.reference,
                        dds::TopicQos(dds::kReferenceTopic, dds::Role::kControl)),
      request_reader_(node_.participant, node_.topics.mode_request,
                      dds::TopicQos(dds::kModeRequestTopic, dds::Role::kControl)) {
  if (config_.service.standby_controllers > 0) {
    // Hot standby: every controller's status, to qualify the standbys for ENGAGE (their
    // commands reach this reader only once they own the topic). Keep 16: several writers
    // share the platform's instance.
    dds::Qos q;
    q.Reliable().KeepLast(16).Volatile();
    status_reader_.emplace(node_.participant, node_.topics.controller_status, q);
    controller_ids_.Watch(status_reader_->get());
  }
  controller_ids_.Watch(command_reader_.get());
  cueing_ids_.Watch(reference_reader_.get());
  node_.waitset.Attach(command_reader_.condition(), 1);
  node_.waitset.Attach(node_.guard.get(), 2);
  node_.telemetry.Start(LoopPriority(config));
}

// With hot standbys the commands are OWNERSHIP EXCLUSIVE: this reader takes the strongest live
// controller's (docs/service.md, "Hot standby").
dds::Qos PlantTopics::CommandReaderQos() const {
  dds::Qos q = dds::TopicQos(dds::kActuatorCommandTopic, dds::Role::kControl,
                             ToNanoseconds(config_.service.command_deadline));
  if (config_.service.standby_controllers > 0) q.ExclusiveOwnership(0);
  return q;
}

int PlantTopics::TakeCommands(SafetySupervisor* supervisor, std::int64_t k, double now) {
  int accepted = 0;
  command_reader_.TakeEach([&](const stewart_msg_ActuatorCommand& cmd,
                               const dds_sample_info_t& info) {
    if (cmd.platform_id != config_.service.platform_id) return;
    const WriterId id = controller_ids_.Of(command_reader_.get(), info.publication_handle, true);
    if (supervisor->OfferCommand(id, cmd.state_seq, FromIdl6(cmd.leg_force), k, now)) {
      ++accepted;
    }
  });
  return accepted;
}

void PlantTopics::TakeStatuses(SafetySupervisor* supervisor, std::int64_t k) {
  if (!status_reader_) return;
  status_reader_->TakeEach(
      [&](const stewart_msg_ControllerStatus& st, const dds_sample_info_t& info) {
        if (st.platform_id != config_.service.platform_id) return;
        supervisor->OfferControllerStatus(
            controller_ids_.Of(status_reader_->get(), info.publication_handle, false), st.state_seq,
            st.status == stewart_msg_STATUS_OK, k);
      });
}

void PlantTopics::TakeReferences(SafetySupervisor* supervisor, std::int64_t k) {
  reference_reader_.TakeEach([&](const stewart_msg_Reference& r, const dds_sample_info_t& info) {
    if (r.platform_id != config_.service.platform_id) return;
    PoseReference ref;
    ref.pose = FromIdl6(r.pose);
    ref.pose_dot = FromIdl6(r.pose_dot);
    ref.pose_ddot = FromIdl6(r.pose_ddot);
    supervisor->OfferReference(
        cueing_ids_.Of(reference_reader_.get(), info.publication_handle, true), r.state_seq,
        r.platform_time, ref, k);
  });
}

ModeRequest PlantTopics::TakeRequest() {
  ModeRequest request = ModeRequest::kNone;
  request_reader_.TakeEach([&](const stewart_msg_ModeRequest& r, const dds_sample_info_t&) {
    if (r.platform_id != config_.service.platform_id) return;
    request = MoreUrgent(request, ModeRequestFromWire(r.request));
  });
  return request;
}

void PlantTopics::PublishState(std::int64_t k, const SensedState& sensed, const Vector6d& applied,
                               AppliedSource source, const ModeMachineState& mode,
                               WriterId controller) {
  stewart_msg_PlatformState msg{};
  msg.platform_id = config_.service.platform_id;
  msg.seq = static_cast<uint64_t>(k);
  msg.stamp_ns = WallClockNs();
  msg.platform_time = static_cast<double>(k) * config_.dt;
  ToIdl(sensed.pose, msg.pose);
  ToIdl(sensed.pose_dot, msg.pose_dot);
  ToIdl(sensed.legs.length, msg.leg_length);
  ToIdl(sensed.legs.rate, msg.leg_rate);
  ToIdl(applied, msg.leg_force);
  msg.fk_iterations = static_cast<uint32_t>(std::max(0, sensed.fk.iterations));
  msg.fk_residual = sensed.fk.residual;
  msg.mode = static_cast<stewart_msg_PlatformModeKind>(mode.mode);
  msg.fault_bits = mode.faults;
  msg.force_source = static_cast<stewart_msg_ForceSourceKind>(source);
  if (const dds::ParticipantIds::Entry* c = controller_ids_.Find(controller)) {
    msg.controller_guid[0] = c->participant_halves[0];
    msg.controller_guid[1] = c->participant_halves[1];
  }
  const dds_return_t rc = state_writer_.Write(msg);
  if (rc != DDS_RETCODE_OK) spdlog::warn("state {} not written: {}", k, dds_strretcode(rc));
}

void PlantTopics::PublishMode(const ModeMachineState& m, bool force) {
  if (!force && published_mode_ && published_mode_->mode == m.mode &&
      published_mode_->faults == m.faults) {
    return;
  }
  stewart_msg_PlatformMode msg{};
  msg.platform_id = config_.service.platform_id;
  msg.seq = mode_seq_++;
  msg.stamp_ns = WallClockNs();
  msg.mode = static_cast<stewart_msg_PlatformModeKind>(m.mode);
  msg.fault_bits = m.faults;
  // Not written: tried again next period (hosts act on the mode).
  if (mode_writer_.Write(msg) != DDS_RETCODE_OK) return;
  published_mode_ = m;
}

std::optional<std::vector<WriterId>> PlantTopics::WaitForPeers(const StopSignal& stop) {
  const int64_t deadline = MonotonicNs() + SecondsToNs(config_.service.startup_timeout);
  const auto wanted = static_cast<uint32_t>(config_.service.wait_for_readers);
  const bool need_controller =
      config_.service.loop == LoopMode::kLockstep || config_.modes.start_engaged;
  // Readers of the state (cueing, controller) and of its telemetry batches (recorder).
  auto state_readers = [this] {
    return state_writer_.MatchedReaders() + state_writer_.MatchedTelemetryReaders();
  };
  while (!stop.stop_requested()) {
    const bool readers = state_readers() >= wanted;
    const auto handles = command_reader_.MatchedWriterHandles();
    const auto writers = static_cast<uint32_t>(handles.size());
    const bool controller = !need_controller || writers >= 1;
    // Started engaged, the plant binds the controllers on the domain now: the one, or the
    // primary and its standby_controllers hot standbys; with another number it waits (and
    // gives up at the timeout) rather than guess.
    const uint32_t controllers = 1 + static_cast<uint32_t>(config_.service.standby_controllers);
    const bool unique = !config_.modes.start_engaged || writers == controllers;
    if (readers && controller && unique) {
      spdlog::info("peers discovered: {} state readers ({} telemetry), {} command writers",
                   state_readers(), state_writer_.MatchedTelemetryReaders(), writers);
      std::vector<WriterId> bind;
      if (config_.modes.start_engaged) {
        for (const auto h : handles) {  // the same handles the count was taken from
          bind.push_back(controller_ids_.Of(command_reader_.get(), h, true));
        }
      }
      return bind;
    }
    if (MonotonicNs() > deadline) {
      spdlog::error("startup timeout: {} of {} state readers, {} command writers after {} s{}",
                    state_readers(), wanted, writers, config_.service.startup_timeout,
                    unique ? "" : " (started engaged: exactly 1 + standby_controllers are needed)");
      if (config_.service.loop == LoopMode::kRealTime && !need_controller) {
        return std::vector<WriterId>{};
      }
      return std::nullopt;
    }
    node_.waitset.Wait(std::chrono::milliseconds(20));
  }
  return std::nullopt;
}

}  // namespace stewart
