#include "services/stewart-cueing/cueing_node.h"

#include <algorithm>
#include <mutex>
#include <optional>
#include <vector>

#include <spdlog/spdlog.h>

#include "common/cueing/cue_generator.h"
#include "common/dds/telemetry.h"
#include "common/dds/topics.h"
#include "common/dds/translate.h"
#include "common/plant/mode_machine.h"
#include "common/security/identity.h"
#include "common/service/clock.h"
#include "common/trajectory/paper_trajectory.h"
#include "common/util/durations.h"
#include "common/util/json_writer.h"
#include "common/util/watcher_clock.h"
#include "common/util/writer_binding.h"

namespace stewart {
namespace {

using dds::FromIdl6;
using dds::ToIdl;

class CueingNode {
 public:
  CueingNode(const StewartConfig& config, StopSignal* stop, CueingRunStats* stats)
      : config_(config),
        stop_(stop),
        stats_(stats),
        node_(config.service.domain, security::ServiceParticipantOptions(config, "cueing"),
              config.service.telemetry_interval, TelemetryHistoryDepth(config)),
        reference_writer_(node_.participant, node_.topics.reference,
                          dds::TopicQos(dds::kReferenceTopic, dds::Role::kWriter), &node_.telemetry,
                          node_.topics.reference_telemetry),
        stop_wake_(stop, [this] { node_.guard.Trigger(); }),
        cue_(MakeCueGeneratorParams(config)) {
    node_.waitset.Attach(node_.guard.get(), 2);
    node_.telemetry.Start(LoopPriority(config));
    last_.reserve(2);
    // Readers last: their listeners may fire at once, and use everything above. A lockstep
    // host's demands are all kept (each applies at its own platform time), and all reach this
    // reader, those written before it matched the host's writer included: transient-local
    // (the host's writer is, HostWriterQos). A volatile reader starts from the writer's next
    // sample once it has matched; the writer may have matched it, and sent, a moment before
    // (discovery is not symmetric), and those demands never came (a replay under load lost
    // its first second so, the cueing then waited for a horizon that had passed). Otherwise
    // only the newest demand matters.
    if (config.cueing.host_lockstep) {
      dds::Qos lockstep_host_qos = dds::TopicQos(dds::kPoseDemandTopic, dds::Role::kRecorder);
      lockstep_host_qos.TransientLocal();
      demand_reader_.emplace(node_.participant, node_.topics.pose_demand, lockstep_host_qos,
                             [this] { OnHostDemand(); });
    } else {
      demand_reader_.emplace(node_.participant, node_.topics.pose_demand,
                             dds::TopicQos(dds::kPoseDemandTopic, dds::Role::kControl));
    }
    motion_reader_.emplace(node_.participant, node_.topics.vehicle_motion,
                           dds::TopicQos(dds::kVehicleMotionTopic, dds::Role::kControl));
    state_reader_.emplace(node_.participant, node_.topics.platform_state,
                          dds::TopicQos(dds::kPlatformStateTopic, dds::Role::kControl),
                          [this] { OnState(); });
  }

  int Run() {
    NotifyReady();
    spdlog::info("cueing ready (source {}, platform {}, domain {})",
                 ToString(config_.cueing.source), config_.service.platform_id,
                 config_.service.domain);
    // The work happens in the state reader's listener, on DDS's receive thread.
    while (!stop_->stop_requested()) node_.waitset.Wait(std::chrono::milliseconds(200));
    state_reader_.reset();
    demand_reader_.reset();
    motion_reader_.reset();
    const CueCounters& n = cue_.counters();
    stats_->demands = n.demands;
    stats_->rejected_demands = n.rejected_demands;
    stats_->vehicle_motions = n.vehicle_motions;
    stats_->rejected_motions = n.rejected_motions;
    stats_->demand_timeouts = n.demand_timeouts;
    stats_->motion_timeouts = n.motion_timeouts;
    stats_->source_switches = n.source_switches;
    stats_->washout_envelope_clamps = cue_.washout().envelope_clamps;
    stats_->tilt_rate_limited = cue_.washout().tilt_rate_limited;
    stats_->follower_braking_steps = cue_.follower().braking_steps;
    stats_->follower_limit_overrides = cue_.follower().limit_overrides;
    stats_->telemetry_dropped = static_cast<long long>(node_.telemetry.dropped());
    stats_->unwritten = static_cast<long long>(reference_writer_.failed());
    stats_->telemetry_published = node_.telemetry.Published();
    return 0;
  }

 private:
  // To the controller at once, and a copy for telemetry.
  void Write(const stewart_msg_Reference& msg) {
    const dds_return_t rc = reference_writer_.Write(msg);
    if (rc != DDS_RETCODE_OK && reference_writer_.failed() <= 5) {
      spdlog::warn("reference {} not written: {}", msg.seq, dds_strretcode(rc));
    }
  }

  // State k is answered with the reference for step k + 1 (and, when state k - 1 was not
  // seen, for step k too): the reference for a step is then waiting at the controller when
  // its state arrives, so the cueing is off the plant -> controller -> plant critical path.
  // The cue depends on the platform's clock and mode, which state k already carries.
  void OnState() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!config_.cueing.host_lockstep) TakeDemands();
    TakeMotion();
    // Only the bound plant's newest state: a spoofed state (another mode, a far seq) would
    // drive the blends.
    stewart_msg_PlatformState state{};
    bool any = false;
    state_reader_->TakeEach([&](const stewart_msg_PlatformState& s, const dds_sample_info_t& info) {
      if (s.platform_id != config_.service.platform_id) return;
      const auto verdict = plant_.AdmitOrRebind(
          info.publication_handle, [&](uint64_t w) { return state_reader_->IsMatchedWriter(w); });
      if (verdict == WriterBinding::Verdict::kRefused) {
        ++stats_->foreign_states;
        if (stats_->foreign_states == 1) {
          spdlog::warn("state from foreign writer {} refused",
                       state_reader_->WriterGuid(info.publication_handle));
        }
        return;
      }
      state = s;
      any = true;
    });
    if (!any) return;
    if (have_state_ && state.seq == last_state_seq_) {
      // The plant asked again (a sample lost at start-up): the same answer.
      for (const auto& msg : last_) Write(msg);
      return;
    }
    if (config_.cueing.host_lockstep) {
      pending_ = state;
      TryAnswerForHost();
      return;
    }
    Answer(state);
  }

  void Answer(const stewart_msg_PlatformState& state) {
    ++stats_->states;
    const bool contiguous = have_state_ && state.seq == last_state_seq_ + 1;
    last_.clear();
    if (!contiguous) PublishFor(state.seq, state.mode);
    PublishFor(state.seq + 1, state.mode);
    last_state_seq_ = state.seq;
    have_state_ = true;
  }

  // Lockstep host: a demand stream ordered in platform time. The reference for step k + 1
  // is computed once the host has published up to t_{k+1} (then every demand that applies to
  // it has arrived), so the run does not depend on when the samples happened to arrive.
  void OnHostDemand() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (demand_reader_->Take(&host_batch_, &host_infos_, 256) <= 0) return;
    for (const auto& d : host_batch_) {
      if (d.platform_id != config_.service.platform_id) {
        ++stats_->other_platform_demands;
        continue;
      }
      cue_.QueueHostDemand(FromIdl6(d.pose), FromIdl6(d.pose_dot), FromIdl6(d.pose_ddot),
                           static_cast<int64_t>(d.seq), d.platform_time);
    }
    TryAnswerForHost();
  }

  void TryAnswerForHost() {
    if (!pending_) return;
    const double t_next = static_cast<double>(pending_->seq + 1) * config_.dt;
    if (!cue_.HostReached(t_next)) return;  // the host has not got there yet
    const stewart_msg_PlatformState state = *pending_;
    pending_.reset();
    Answer(state);
  }

  void PublishFor(uint64_t step, stewart_msg_PlatformModeKind mode) {
    // The same expression as the plant's platform_time, so lockstep times agree bit for bit.
    const double t = static_cast<double>(step) * config_.dt;
    // Once per state: a host's silence is judged by the time the cueing ran (no host to judge
    // with the paper's trajectory; a lockstep host's demands are timed by platform time).
    const bool judged = config_.cueing.source != CueSource::kPaper && !config_.cueing.host_lockstep;
    const double host_time = judged ? HostTime() : 0.0;
    CueEvents events;
    const PoseReference ref = cue_.Step(t, static_cast<PlatformMode>(mode), host_time, &events);
    LogEvents(t, events);
    stewart_msg_Reference msg{};
    msg.platform_id = config_.service.platform_id;
    msg.seq = seq_++;
    msg.state_seq = step;
    msg.platform_time = t;
    ToIdl(ref.pose, msg.pose);
    ToIdl(ref.pose_dot, msg.pose_dot);
    ToIdl(ref.pose_ddot, msg.pose_ddot);
    msg.demand_seq = cue_.demand_seq();
    msg.stamp_ns = WallClockNs();
    Write(msg);
    ++stats_->references;
    last_.push_back(msg);
  }

 private:
  // Every demand and vehicle motion for this platform taken goes to the cue generator (which
  // refuses a non-finite field anywhere, rates included, has_rates or not); samples of other
  // platforms (each platform is its own DDS instance) are not ours and never displace ours.
  void TakeDemands() {
    std::optional<double> host_time;  // read once, at the first sample
    demand_reader_->TakeEach([&](const stewart_msg_PoseDemand& s, const dds_sample_info_t&) {
      if (s.platform_id != config_.service.platform_id) {
        ++stats_->other_platform_demands;
        return;
      }
      if (!host_time) host_time = HostTime();
      cue_.OfferDemand(FromIdl6(s.pose), FromIdl6(s.pose_dot), FromIdl6(s.pose_ddot),
                       static_cast<int64_t>(s.seq), *host_time);
    });
  }

  void TakeMotion() {
    std::optional<double> host_time;
    motion_reader_->TakeEach([&](const stewart_msg_VehicleMotion& m, const dds_sample_info_t&) {
      if (m.platform_id != config_.service.platform_id) return;
      if (!host_time) host_time = HostTime();
      cue_.OfferMotion({dds::FromIdl3(m.specific_force), dds::FromIdl3(m.angular_velocity)},
                       dds::FromIdl3(m.attitude), *host_time);
    });
  }

  void LogEvents(double t, const CueEvents& e) {
    if (e.demand_timed_out) {
      spdlog::warn("no pose demand for {} s: fading to neutral", config_.cueing.demand_timeout);
    }
    if (e.motion_timed_out) {
      spdlog::warn("no vehicle motion for {} s: fading to neutral", config_.cueing.demand_timeout);
    }
    if (e.source_switched) {
      spdlog::info("t = {:.3f} s: cueing from {}", t,
                   e.washout_active ? "vehicle motion (washout)" : "pose demands");
    }
  }

  const StewartConfig& config_;
  StopSignal* stop_;
  CueingRunStats* stats_;
  std::mutex mutex_;
  dds::NodeEndpoint node_;  // participant, topics, telemetry, guard, waitset
  dds::TelemetryWriter<stewart_msg_Reference> reference_writer_;
  StopWake stop_wake_;  // after node_: removed before its guard is destroyed
  CueGenerator cue_;    // the decisions (common/cueing/cue_generator.h)

  WriterBinding plant_;  // the state writer answered
  // The host's silence is timed on the cueing's own clock (common/util/watcher_clock.h): a gap
  // of the cueing's own (descheduled, the machine paused, or no platform state to answer)
  // longer than min(timeout / 2, 10 periods) counts one period; the host is judged by the
  // time the cueing ran. Read when samples are taken and once per state.
  double HostTime() {
    const double t = host_clock_.Read(NsToSeconds(MonotonicNs()));
    if (host_clock_.stalls() != logged_stalls_) {
      logged_stalls_ = host_clock_.stalls();
      ++stats_->stalls;
      if (host_clock_.last_stall() >= config_.cueing.demand_timeout) {
        spdlog::warn(
            "the cueing stalled {:.1f} ms (past the demand timeout): not charged to "
            "the host",
            host_clock_.last_stall() * 1e3);
      }
    }
    return t;
  }
  WatcherClock host_clock_{std::min(config_.cueing.demand_timeout / 2.0, 10.0 * config_.dt),
                           config_.dt};
  std::uint64_t logged_stalls_ = 0;
  std::vector<stewart_msg_Reference> last_;  // the answer to the last state (1 or 2 samples)
  uint64_t last_state_seq_ = 0;
  bool have_state_ = false;
  uint64_t seq_ = 0;
  // Lockstep host: the state waiting for the host's stream to reach its time.
  std::optional<stewart_msg_PlatformState> pending_;
  std::vector<stewart_msg_PoseDemand> host_batch_;
  std::vector<dds_sample_info_t> host_infos_;
  // Created last (their listeners use everything above), destroyed first.
  std::optional<dds::Reader<stewart_msg_PoseDemand>> demand_reader_;
  std::optional<dds::Reader<stewart_msg_VehicleMotion>> motion_reader_;
  std::optional<dds::Reader<stewart_msg_PlatformState>> state_reader_;
};

}  // namespace

int RunCueing(const StewartConfig& config, StopSignal* stop, CueingRunStats* stats) {
  if (config.service.loop == LoopMode::kRealTime) {
    spdlog::info("real-time: {}", PrepareRealTimeThread(config.service.realtime_priority));
  }
  CueingNode node(config, stop, stats);
  return node.Run();
}

std::string FormatCueingStatsJson(const CueingRunStats& s) {
  const std::pair<const char*, long long> counts[] = {
      {"states", s.states},
      {"references", s.references},
      {"demands", s.demands},
      {"rejected_demands", s.rejected_demands},
      {"other_platform_demands", s.other_platform_demands},
      {"foreign_states", s.foreign_states},
      {"follower_braking_steps", s.follower_braking_steps},
      {"follower_limit_overrides", s.follower_limit_overrides},
      {"demand_timeouts", s.demand_timeouts},
      {"stalls", s.stalls},
      {"vehicle_motions", s.vehicle_motions},
      {"rejected_motions", s.rejected_motions},
      {"motion_timeouts", s.motion_timeouts},
      {"source_switches", s.source_switches},
      {"washout_envelope_clamps", s.washout_envelope_clamps},
      {"tilt_rate_limited", s.tilt_rate_limited},
      {"telemetry_dropped", s.telemetry_dropped},
      {"unwritten", s.unwritten},
  };
  JsonWriter w;
  w.BeginObject();
  for (const auto& [key, n] : counts) w.Key(key).Value(n);
  dds::WriteTelemetryPublished(&w, s.telemetry_published);
  w.EndObject();
  return w.str();
}

}  // namespace stewart
