#include "services/stewart-cueing/cueing_node.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <mutex>
#include <optional>
#include <vector>

#include <spdlog/spdlog.h>

#include "common/cueing/cueing.h"
#include "common/cueing/washout.h"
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
        participant_(config.service.domain, security::ServiceParticipantOptions(config, "cueing")),
        topics_(participant_),
        telemetry_(participant_, config.service.telemetry_interval, TelemetryHistoryDepth(config)),
        reference_writer_(participant_, topics_.reference,
                          dds::TopicQos(dds::kReferenceTopic, dds::Role::kWriter), &telemetry_,
                          topics_.reference_telemetry),
        guard_(participant_),
        waitset_(participant_),
        stop_wake_(stop, [this] { guard_.Trigger(); }) {
    waitset_.Attach(guard_.get(), 2);
    telemetry_.Start(LoopPriority(config));
    follower_params_ = MakeDemandFollowerParams(config);
    ValidateDemandFollowerParams(follower_params_);
    const Vector6d start = InitialPose(config);
    follower_.output = StillReference(start);
    follower_.target = start;
    last_.reserve(2);
    washout_params_ = config.washout;
    washout_params_.neutral_pose = config.geometry.neutral_pose;
    washout_params_.envelope = config.geometry.envelope;
    washout_params_.envelope_margin = config.cueing.envelope_margin;
    washout_ = MakeWashoutState(washout_params_, config.dt);
    washout_ref_ = StillReference(config.geometry.neutral_pose);
    demand_ref_ = follower_.output;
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
      demand_reader_.emplace(participant_, topics_.pose_demand, lockstep_host_qos,
                             [this] { OnHostDemand(); });
    } else {
      demand_reader_.emplace(participant_, topics_.pose_demand,
                             dds::TopicQos(dds::kPoseDemandTopic, dds::Role::kControl));
    }
    motion_reader_.emplace(participant_, topics_.vehicle_motion,
                           dds::TopicQos(dds::kVehicleMotionTopic, dds::Role::kControl));
    state_reader_.emplace(participant_, topics_.platform_state,
                          dds::TopicQos(dds::kPlatformStateTopic, dds::Role::kControl),
                          [this] { OnState(); });
  }

  int Run() {
    NotifyReady();
    spdlog::info("cueing ready (source {}, platform {}, domain {})",
                 config_.cueing.source == CueSource::kPaper ? "paper" : "demand",
                 config_.service.platform_id, config_.service.domain);
    // The work happens in the state reader's listener, on DDS's receive thread.
    while (!stop_->stop_requested()) waitset_.Wait(std::chrono::milliseconds(200));
    state_reader_.reset();
    demand_reader_.reset();
    motion_reader_.reset();
    stats_->washout_envelope_clamps = washout_.envelope_clamps;
    stats_->tilt_rate_limited = washout_.tilt_rate_limited;
    stats_->follower_braking_steps = follower_.braking_steps;
    stats_->follower_limit_overrides = follower_.limit_overrides;
    stats_->telemetry_dropped = static_cast<long long>(telemetry_.dropped());
    stats_->unwritten = static_cast<long long>(reference_writer_.failed());
    stats_->telemetry_published = telemetry_.Published();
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
      if (!DemandFinite(d) || std::isnan(d.platform_time)) {
        ++stats_->rejected_demands;
        continue;
      }
      host_queue_.push_back(d);
      host_horizon_ = std::max(host_horizon_, d.platform_time);
    }
    TryAnswerForHost();
  }

  void TryAnswerForHost() {
    if (!pending_) return;
    const double t_next = static_cast<double>(pending_->seq + 1) * config_.dt;
    if (host_horizon_ < t_next) return;  // the host has not got there yet
    const stewart_msg_PlatformState state = *pending_;
    pending_.reset();
    Answer(state);
  }

  // Lockstep host: the newest demand due by platform time t becomes the target.
  void ApplyHostDemands(double t) {
    const stewart_msg_PoseDemand* due = nullptr;
    while (!host_queue_.empty() && host_queue_.front().platform_time <= t) {
      applied_demand_ = host_queue_.front();
      due = &applied_demand_;
      host_queue_.pop_front();
      ++stats_->demands;
    }
    if (due == nullptr) return;
    follower_.target = ClampDemand(follower_params_, FromIdl6(due->pose), follower_.target);
    demand_seq_ = static_cast<int64_t>(due->seq);
  }

  void PublishFor(uint64_t step, stewart_msg_PlatformModeKind mode) {
    // The same expression as the plant's platform_time, so lockstep times agree bit for bit.
    const double t = static_cast<double>(step) * config_.dt;
    if (config_.cueing.host_lockstep) ApplyHostDemands(t);
    const PoseReference ref = Cue(t, static_cast<PlatformMode>(mode));
    stewart_msg_Reference msg{};
    msg.platform_id = config_.service.platform_id;
    msg.seq = seq_++;
    msg.state_seq = step;
    msg.platform_time = t;
    ToIdl(ref.pose, msg.pose);
    ToIdl(ref.pose_dot, msg.pose_dot);
    ToIdl(ref.pose_ddot, msg.pose_ddot);
    msg.demand_seq = demand_seq_;
    msg.stamp_ns = WallClockNs();
    Write(msg);
    ++stats_->references;
    last_.push_back(msg);
  }

 private:
  // Every field finite: a NaN anywhere (rates included, has_rates or not) rejects the sample.
  static bool DemandFinite(const stewart_msg_PoseDemand& d) {
    return FromIdl6(d.pose).allFinite() && FromIdl6(d.pose_dot).allFinite() &&
           FromIdl6(d.pose_ddot).allFinite();
  }

  // The newest valid demand for this platform among everything taken: samples of other
  // platforms (each platform is its own DDS instance) are not ours and never displace ours.
  void TakeDemands() {
    stewart_msg_PoseDemand d{};
    int n = 0;
    demand_reader_->TakeEach([&](const stewart_msg_PoseDemand& s, const dds_sample_info_t&) {
      if (s.platform_id != config_.service.platform_id) {
        ++stats_->other_platform_demands;
      } else if (!DemandFinite(s)) {
        ++stats_->rejected_demands;
      } else {
        d = s;
        ++n;
      }
    });
    if (n == 0) return;
    stats_->demands += n;
    follower_.target = ClampDemand(follower_params_, FromIdl6(d.pose), follower_.target);
    demand_seq_ = static_cast<int64_t>(d.seq);
    last_demand_wall_ns_ = WallClockNs();
    last_demand_host_time_ = HostTime();
    demand_timed_out_ = false;
  }

  void TakeMotion() {
    VehicleMotionSample sample;
    int n = 0;
    motion_reader_->TakeEach([&](const stewart_msg_VehicleMotion& m, const dds_sample_info_t&) {
      if (m.platform_id != config_.service.platform_id) return;
      const VehicleMotionSample s{dds::FromIdl3(m.specific_force),
                                  dds::FromIdl3(m.angular_velocity)};
      if (!s.specific_force.allFinite() || !s.angular_velocity.allFinite() ||
          !dds::FromIdl3(m.attitude).allFinite()) {
        ++stats_->rejected_motions;
        return;
      }
      sample = s;
      ++n;
    });
    if (n == 0) return;
    stats_->vehicle_motions += n;
    motion_ = sample;
    last_motion_wall_ns_ = WallClockNs();
    last_motion_host_time_ = HostTime();
    motion_timed_out_ = false;
  }

  // The host's cue: demand follower, washout, or (source "host") whichever kind the host sent
  // last, switched with a smoothstep blend between the two live references. A host that
  // stops fades to neutral: the follower is sent to the neutral pose, the washout is fed
  // level flight (its filters wash out), never a jump.
  PoseReference HostCue(double t) {
    const double dt = have_time_ ? t - last_time_ : 0.0;
    const CueSource source = config_.cueing.source;
    const bool uses_demand = source == CueSource::kDemand || source == CueSource::kHost;
    const bool uses_washout = source == CueSource::kWashout || source == CueSource::kHost;
    // Once per state (a lockstep host's demands are timed by platform time, never here).
    const double now = config_.cueing.host_lockstep ? 0.0 : HostTime();
    if (uses_demand && last_demand_wall_ns_ != 0 && !demand_timed_out_ &&
        now - last_demand_host_time_ > config_.cueing.demand_timeout) {
      demand_timed_out_ = true;
      ++stats_->demand_timeouts;
      follower_.target =
          ClampDemand(follower_params_, config_.geometry.neutral_pose, follower_.target);
      spdlog::warn("no pose demand for {} s: fading to neutral", config_.cueing.demand_timeout);
    }
    if (uses_washout && last_motion_wall_ns_ != 0 && !motion_timed_out_ &&
        now - last_motion_host_time_ > config_.cueing.demand_timeout) {
      motion_timed_out_ = true;
      ++stats_->motion_timeouts;
      motion_ = VehicleMotionSample{};  // level flight: the washout returns to neutral
      motion_.specific_force.z() = -washout_params_.gravity;
      spdlog::warn("no vehicle motion for {} s: fading to neutral", config_.cueing.demand_timeout);
    }
    // The follower and the washout step at plant.dt: one step per period (several if states
    // were skipped, none for a repeated time).
    const auto steps = static_cast<int>(std::lround(dt / config_.dt));
    if (uses_demand) {
      for (int i = 0; i < steps; ++i)
        demand_ref_ = StepDemandFollower(follower_params_, &follower_);
    }
    if (uses_washout) {
      for (int i = 0; i < steps; ++i)
        washout_ref_ = StepWashout(washout_params_, motion_, &washout_);
    }
    if (source == CueSource::kDemand) return demand_ref_;
    if (source == CueSource::kWashout) return washout_ref_;
    const bool washout_active =
        last_motion_wall_ns_ != 0 && last_motion_wall_ns_ > last_demand_wall_ns_;
    if (washout_active != washout_active_) {
      washout_active_ = washout_active;
      switch_since_ = t;
      ++stats_->source_switches;
      spdlog::info("t = {:.3f} s: cueing from {}", t,
                   washout_active ? "vehicle motion (washout)" : "pose demands");
    }
    const PoseReference& to = washout_active_ ? washout_ref_ : demand_ref_;
    const PoseReference& from = washout_active_ ? demand_ref_ : washout_ref_;
    if (stats_->source_switches == 0) return to;
    return BlendReferences(from, to, t, switch_since_, config_.cueing.switch_duration);
  }

  PoseReference Cue(double t, PlatformMode mode) {
    PoseReference cue = config_.cueing.source == CueSource::kPaper
                            ? CalcPaperReference(config_.trajectory, t)
                            : HostCue(t);
    last_time_ = t;
    have_time_ = true;

    if (mode != mode_) {
      mode_ = mode;
      mode_since_ = t;
      mode_from_ = last_ref_;
    }
    const PoseReference park = StillReference(config_.modes.park_pose);
    PoseReference ref;
    switch (mode) {
      case PlatformMode::kEngaging:
        ref = BlendReferences(park, cue, t, mode_since_, config_.modes.engage_duration);
        break;
      case PlatformMode::kEngaged:
        ref = cue;
        break;
      case PlatformMode::kParking:
        ref = BlendReferences(mode_from_, park, t, mode_since_, config_.modes.park_duration);
        break;
      default:
        ref = park;
        break;
    }
    last_ref_ = StillReference(ref.pose);
    return ref;
  }

  const StewartConfig& config_;
  StopSignal* stop_;
  CueingRunStats* stats_;
  std::mutex mutex_;
  dds::Participant participant_;
  dds::Topics topics_;
  dds::TelemetryPublisher telemetry_;  // before the readers whose listeners push to it
  dds::TelemetryWriter<stewart_msg_Reference> reference_writer_;
  dds::GuardCondition guard_;
  dds::WaitSet waitset_;
  StopWake stop_wake_;  // after guard_: removed before it is destroyed

  WriterBinding plant_;  // the state writer answered
  DemandFollowerParams follower_params_;
  DemandFollowerState follower_;
  // The host's silence is timed on the cueing's own clock (common/util/watcher_clock.h): a gap
  // of the cueing's own (descheduled, the machine paused, or no platform state to answer)
  // longer than min(timeout / 2, 10 periods) counts one period; the host is judged by the
  // time the cueing ran. Read when a sample is taken and once per state (HostCue).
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
  int64_t last_demand_wall_ns_ = 0;     // when the last demand was taken (0: none yet)
  double last_demand_host_time_ = 0.0;  // the same on host_clock_
  double last_motion_host_time_ = 0.0;
  bool demand_timed_out_ = false;
  double last_time_ = 0.0;
  bool have_time_ = false;
  PlatformMode mode_ = PlatformMode::kPowerUp;
  double mode_since_ = 0.0;
  PoseReference mode_from_;
  PoseReference last_ref_;
  std::vector<stewart_msg_Reference> last_;  // the answer to the last state (1 or 2 samples)
  uint64_t last_state_seq_ = 0;
  bool have_state_ = false;
  uint64_t seq_ = 0;
  int64_t demand_seq_ = -1;  // the demand in effect
  // Washout and source switching.
  WashoutParams washout_params_;
  WashoutState washout_;
  VehicleMotionSample motion_;
  int64_t last_motion_wall_ns_ = 0;
  bool motion_timed_out_ = false;
  PoseReference washout_ref_, demand_ref_;
  bool washout_active_ = false;
  double switch_since_ = 0.0;
  // Lockstep host.
  std::deque<stewart_msg_PoseDemand> host_queue_;
  double host_horizon_ = -std::numeric_limits<double>::infinity();
  std::optional<stewart_msg_PlatformState> pending_;
  stewart_msg_PoseDemand applied_demand_{};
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
