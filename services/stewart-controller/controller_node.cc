#include "services/stewart-controller/controller_node.h"

#include <array>
#include <cmath>
#include <mutex>
#include <optional>

#include <spdlog/spdlog.h>

#include "common/control/control_laws.h"
#include "common/dds/telemetry.h"
#include "common/dds/topics.h"
#include "common/dds/translate.h"
#include "common/security/identity.h"
#include "common/service/clock.h"
#include "common/sim/tracking_metrics.h"
#include "common/trajectory/reference.h"
#include "common/util/durations.h"
#include "common/util/writer_binding.h"

namespace stewart {
namespace {

using dds::FromIdl6;
using dds::ToIdl;
using std::chrono::milliseconds;

// The law's statuses are the first of the wire's (ControllerStatusKind).
static_assert(static_cast<int>(SmcStatus::kOk) == stewart_msg_STATUS_OK);
static_assert(static_cast<int>(SmcStatus::kNonFiniteInput) == stewart_msg_STATUS_NON_FINITE_INPUT);
static_assert(static_cast<int>(SmcStatus::kSingularJacobian) ==
              stewart_msg_STATUS_SINGULAR_JACOBIAN);
static_assert(static_cast<int>(SmcStatus::kNonFiniteOutput) ==
              stewart_msg_STATUS_NON_FINITE_OUTPUT);

class ControllerNode {
 public:
  ControllerNode(const StewartConfig& config, StopSignal* stop, ControllerRunStats* stats)
      : config_(config),
        stop_(stop),
        stats_(stats),
        model_(MakeScenarioConfig(config).controller),
        metrics_(config.metrics_start),
        node_(config.service.domain, security::ServiceParticipantOptions(config, "controller"),
              config.service.telemetry_interval, TelemetryHistoryDepth(config)),
        command_writer_(node_.participant, node_.topics.actuator_command, CommandWriterQos(config),
                        &node_.telemetry, node_.topics.actuator_command_telemetry),
        status_writer_(node_.participant, node_.topics.controller_status,
                       dds::TopicQos(dds::kControllerStatusTopic, dds::Role::kWriter),
                       &node_.telemetry, node_.topics.controller_status_telemetry),
        stop_wake_(stop, [this] { node_.guard.Trigger(); }),
        // Readers last: their listeners may fire as soon as they exist, and everything they
        // touch is constructed before them (and destroyed after them).
        state_reader_(std::in_place, node_.participant, node_.topics.platform_state,
                      dds::TopicQos(dds::kPlatformStateTopic, dds::Role::kControl),
                      [this] { OnState(); }),
        reference_reader_(std::in_place, node_.participant, node_.topics.reference,
                          dds::TopicQos(dds::kReferenceTopic, dds::Role::kControl),
                          [this] { OnReference(); }) {
    node_.waitset.Attach(node_.guard.get(), 1);
    node_.telemetry.Start(LoopPriority(config));
  }

  int Run() {
    NotifyReady();
    spdlog::info("controller ready (platform {}, domain {}, {} switching)",
                 config_.service.platform_id, config_.service.domain,
                 ToString(model_.gains.switching));
    // The work happens in the readers' listeners, on DDS's receive thread.
    while (!stop_->stop_requested()) node_.waitset.Wait(std::chrono::milliseconds(200));
    // No answer after this: the readers' deletion waits for a listener still running.
    reference_reader_.reset();
    state_reader_.reset();
    std::lock_guard<std::mutex> lock(mutex_);
    stats_->tracking.summary = metrics_.Summary();
    stats_->telemetry_dropped = static_cast<long long>(node_.telemetry.dropped());
    stats_->unwritten = static_cast<long long>(command_writer_.failed() + status_writer_.failed());
    stats_->telemetry_published = node_.telemetry.Published();
    stats_->foreign_states = static_cast<long long>(plant_.refused());
    stats_->foreign_references = static_cast<long long>(cueing_.refused());
    return 0;
  }

 private:
  // Only the bound plant's states (the first plant writer heard, until it leaves the domain):
  // a spoofed state is refused and counted, never answered.
  void OnState() {
    std::lock_guard<std::mutex> lock(mutex_);
    bool fresh = false;
    state_reader_->TakeEach([&](const stewart_msg_PlatformState& s, const dds_sample_info_t& info) {
      if (s.platform_id != config_.service.platform_id) return;
      if (!Admit(&plant_, *state_reader_, info.publication_handle, "state")) return;
      pending_ = s;
      fresh = true;
    });
    if (!fresh) return;
    have_pending_ = true;
    TryAnswer();
  }

  // Admits a sample of `writer` through `binding`, rebinding when the bound writer has left.
  template <typename Reader>
  bool Admit(WriterBinding* binding, const Reader& reader, uint64_t writer, const char* what) {
    const uint64_t was = binding->bound();
    const auto verdict =
        binding->AdmitOrRebind(writer, [&](uint64_t w) { return reader.IsMatchedWriter(w); });
    if (verdict == WriterBinding::Verdict::kAdmitted) return true;
    if (verdict == WriterBinding::Verdict::kRebound) {
      spdlog::info("{} writer {} gone: bound to {}", what, reader.WriterGuid(was),
                   reader.WriterGuid(writer));
      return true;
    }
    if (binding->refused() == 1 || binding->refused() % 1000 == 0) {
      spdlog::warn("{} from foreign writer {} refused ({} so far)", what, reader.WriterGuid(writer),
                   binding->refused());
    }
    return false;
  }

  void OnReference() {
    std::lock_guard<std::mutex> lock(mutex_);
    // Every sample, not just the newest: the cueing runs a step ahead, so the references for
    // steps k and k + 1 can arrive together and step k's is still the one state k needs.
    reference_reader_->TakeEach(
        [&](const stewart_msg_Reference& ref, const dds_sample_info_t& info) {
          if (ref.platform_id != config_.service.platform_id) return;
          if (!Admit(&cueing_, *reference_reader_, info.publication_handle, "reference")) return;
          const size_t slot = ref.state_seq % kReferenceRing;
          references_[slot] = ref;
          reference_filled_[slot] = true;
          newest_reference_ = &references_[slot];
        });
    TryAnswer();
  }

  void TryAnswer() {
    if (!have_pending_) return;
    if (have_answered_ && pending_.seq == answered_seq_) {
      // The plant asked again (lost at start-up): answer again, identically.
      if (last_command_valid_) WriteCommand(last_command_);
      have_pending_ = false;
      return;
    }
    const bool lockstep = config_.service.loop == LoopMode::kLockstep;
    const stewart_msg_Reference* exact = ReferenceFor(pending_.seq);
    if (lockstep && exact == nullptr) return;
    Answer(pending_, exact != nullptr ? exact : newest_reference_);
    have_pending_ = false;
  }

  // The reference computed for state seq, if it has arrived.
  const stewart_msg_Reference* ReferenceFor(uint64_t seq) const {
    const size_t slot = seq % kReferenceRing;
    return reference_filled_[slot] && references_[slot].state_seq == seq ? &references_[slot]
                                                                         : nullptr;
  }

 private:
  // Hot standby (service.standby_controllers > 0): OWNERSHIP EXCLUSIVE with this instance's
  // strength, and MANUAL_BY_TOPIC liveliness with a short lease (every command asserts it), so
  // that the plant's reader moves to the next strongest controller within the lease of this
  // one's last command.
  static dds::Qos CommandWriterQos(const StewartConfig& c) {
    dds::Qos q = dds::TopicQos(dds::kActuatorCommandTopic, dds::Role::kWriter,
                               ToNanoseconds(c.service.command_deadline));
    if (c.service.standby_controllers > 0) {
      q.ExclusiveOwnership(c.controller.ownership_strength)
          .ManualByTopicLiveliness(ToNanoseconds(c.controller.liveliness_lease));
    }
    return q;
  }

  // reference: the one for this state (lockstep: always), else the newest (may be null).
  void Answer(const stewart_msg_PlatformState& state, const stewart_msg_Reference* reference) {
    ++stats_->states;
    stewart_msg_ControllerStatus status{};
    status.platform_id = config_.service.platform_id;
    status.seq = status_seq_++;
    status.state_seq = state.seq;
    status.platform_time = state.platform_time;

    const bool lockstep = config_.service.loop == LoopMode::kLockstep;
    const double state_age = NsToSeconds(WallClockNs() - state.stamp_ns);
    if (!lockstep && state_age > config_.service.state_max_age) {
      ++stats_->stale_states;
      status.status = stewart_msg_STATUS_STALE_STATE;
    } else if (reference == nullptr || std::abs(reference->platform_time - state.platform_time) >
                                           config_.service.reference_max_age) {
      ++stats_->stale_references;
      status.status = stewart_msg_STATUS_STALE_REFERENCE;
    } else {
      // The reference for this state, or the newest carried on to the state's time (the
      // cueing is late; at most reference_max_age).
      PoseReference r;
      r.pose = FromIdl6(reference->pose);
      r.pose_dot = FromIdl6(reference->pose_dot);
      r.pose_ddot = FromIdl6(reference->pose_ddot);
      if (reference->state_seq != state.seq) {
        r = ExtrapolateReference(r, state.platform_time - reference->platform_time);
        ++stats_->extrapolated_references;
      }
      const SmcInput in{FromIdl6(state.pose), FromIdl6(state.pose_dot), r.pose, r.pose_dot,
                        r.pose_ddot};
      // A law's state (integral, twisting, adaptive gain) lives while a controller drives the
      // legs: the brakes, the plant's own law parking, a state from the past or a gap of more
      // than kLawGap states start it afresh, as stewart-sim's loop starts at its first step.
      // A ride-through tick (one late answer) keeps it: the learned integral would otherwise
      // be lost for a transient. A hot standby computes on the same states as the primary,
      // so its state follows the primary's and a failover is bumpless.
      const bool driven = state.force_source == stewart_msg_FORCE_CONTROLLER ||
                          state.force_source == stewart_msg_FORCE_RIDE_THROUGH;
      if (!have_law_seq_ || state.seq <= law_seq_ || state.seq - law_seq_ > kLawGap || !driven) {
        law_state_.Reset();
      }
      law_seq_ = state.seq;
      have_law_seq_ = true;
      const SmcOutput out = CalcControlLaw(model_, in, config_.dt, &law_state_);
      ToIdl(out.error, status.error);
      ToIdl(out.sliding, status.sliding);
      status.saturated_mask = out.saturated_mask;
      status.status = static_cast<stewart_msg_ControllerStatusKind>(out.status);
      if (out.status == SmcStatus::kOk) {
        stewart_msg_ActuatorCommand cmd{};
        cmd.platform_id = config_.service.platform_id;
        cmd.seq = command_seq_++;
        cmd.state_seq = state.seq;
        ToIdl(out.leg_forces, cmd.leg_force);
        cmd.stamp_ns = WallClockNs();
        WriteCommand(cmd);
        last_command_ = cmd;
        last_command_valid_ = true;
        ++stats_->commands;
        metrics_.Add(state.platform_time, out.error, out.sliding, out.leg_forces,
                     FromIdl6(state.leg_length), out.saturated_mask != 0);
        stats_->tracking.fk_max_iterations =
            std::max(stats_->tracking.fk_max_iterations, static_cast<int>(state.fk_iterations));
        stats_->tracking.fk_max_residual =
            std::max(stats_->tracking.fk_max_residual, state.fk_residual);
      } else {
        ++stats_->law_faults;
        if (stats_->law_faults <= 5) spdlog::warn("no command: {}", ToString(out.status));
      }
    }
    answered_seq_ = state.seq;
    have_answered_ = true;
    status.stamp_ns = WallClockNs();
    if (status_writer_.Write(status) != DDS_RETCODE_OK && status_writer_.failed() <= 5) {
      spdlog::warn("status {} not written", status.seq);
    }
  }

  // To the plant at once, and a copy for telemetry.
  void WriteCommand(const stewart_msg_ActuatorCommand& cmd) {
    const dds_return_t rc = command_writer_.Write(cmd);
    if (rc != DDS_RETCODE_OK) spdlog::warn("command not written: {}", dds_strretcode(rc));
  }

  const StewartConfig& config_;
  StopSignal* stop_;
  ControllerRunStats* stats_;
  ControllerModel model_;
  static constexpr uint64_t kLawGap = 50;  // states (50 ms at 1 kHz)
  ControlLawState law_state_;
  uint64_t law_seq_ = 0;
  bool have_law_seq_ = false;
  TrackingMetrics metrics_;
  std::mutex mutex_;  // the two listeners may run on different receive threads

  static constexpr size_t kReferenceRing = 4;
  std::array<stewart_msg_Reference, kReferenceRing> references_{};  // by state_seq % 4
  std::array<bool, kReferenceRing> reference_filled_{};
  const stewart_msg_Reference* newest_reference_ = nullptr;
  WriterBinding plant_;   // the state writer answered
  WriterBinding cueing_;  // the reference writer followed
  stewart_msg_PlatformState pending_{};
  bool have_pending_ = false;
  uint64_t answered_seq_ = 0;
  bool have_answered_ = false;
  stewart_msg_ActuatorCommand last_command_{};
  bool last_command_valid_ = false;
  uint64_t command_seq_ = 0;
  uint64_t status_seq_ = 0;

  dds::NodeEndpoint node_;  // participant, topics, telemetry, guard, waitset
  dds::TelemetryWriter<stewart_msg_ActuatorCommand> command_writer_;
  dds::TelemetryWriter<stewart_msg_ControllerStatus> status_writer_;
  StopWake stop_wake_;  // after node_: removed before its guard is destroyed
  // Optional only to be deleted at the end of Run(), which waits for their listeners: what
  // the statistics then say was published is all that was.
  std::optional<dds::Reader<stewart_msg_PlatformState>> state_reader_;
  std::optional<dds::Reader<stewart_msg_Reference>> reference_reader_;
};

}  // namespace

int RunController(const StewartConfig& config, StopSignal* stop, ControllerRunStats* stats) {
  if (config.service.loop == LoopMode::kRealTime) {
    spdlog::info("real-time: {}", PrepareRealTimeThread(config.service.realtime_priority));
  }
  ControllerNode node(config, stop, stats);
  return node.Run();
}

}  // namespace stewart
