#include "services/stewart-plant/plant_node.h"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <mutex>

#include <spdlog/spdlog.h>

#include "common/control/sliding_mode_controller.h"
#include "common/dds/telemetry.h"
#include "common/dds/topics.h"
#include "common/dds/translate.h"
#include "common/plant/mode_machine.h"
#include "common/util/json_writer.h"
#include "services/stewart-plant/actuator_backend.h"

namespace stewart {
namespace {

using dds::MonotonicNs;

using dds::FromIdl6;
using dds::ToIdl;
using std::chrono::milliseconds;
using std::chrono::nanoseconds;

void SleepUntilMonotonic(int64_t t_ns) {
  timespec ts{};
  ts.tv_sec = t_ns / 1000000000;
  ts.tv_nsec = t_ns % 1000000000;
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

ModeRequest HighestPriority(const std::vector<stewart_msg_ModeRequest>& requests,
                            uint32_t platform_id) {
  // e-stop > reset > park > engage.
  ModeRequest best = ModeRequest::kNone;
  auto rank = [](ModeRequest r) {
    switch (r) {
      case ModeRequest::kEStop:
        return 4;
      case ModeRequest::kReset:
        return 3;
      case ModeRequest::kPark:
        return 2;
      case ModeRequest::kEngage:
        return 1;
      default:
        return 0;
    }
  };
  for (const auto& r : requests) {
    if (r.platform_id != platform_id || r.request < 0 || r.request > 3) continue;
    const auto req = static_cast<ModeRequest>(r.request);
    if (rank(req) > rank(best)) best = req;
  }
  return best;
}

class PlantNode {
 public:
  PlantNode(const StewartConfig& config, StopSignal* stop, PlantRunStats* stats)
      : config_(config),
        stop_(stop),
        stats_(stats),
        participant_(config.service.domain),
        topics_(participant_),
        state_writer_(participant_, topics_.platform_state,
                      dds::TopicQos(dds::kPlatformStateTopic, dds::Role::kWriter)),
        telemetry_(participant_, config.service.telemetry_interval),
        state_telemetry_(
            telemetry_.Add<stewart_msg_PlatformState>(topics_.platform_state_telemetry)),
        mode_writer_(participant_, topics_.platform_mode,
                     dds::TopicQos(dds::kPlatformModeTopic, dds::Role::kWriter)),
        command_reader_(
            participant_, topics_.actuator_command,
            dds::TopicQos(dds::kActuatorCommandTopic, dds::Role::kControl, CommandDeadline()),
            [this] { OnCommand(); }),
        request_reader_(participant_, topics_.mode_request,
                        dds::TopicQos(dds::kModeRequestTopic, dds::Role::kControl)),
        guard_(participant_),
        waitset_(participant_),
        stop_wake_(stop, [this] {
          guard_.Trigger();
          wake_.notify_all();
        }) {
    waitset_.Attach(command_reader_.condition(), 1);
    waitset_.Attach(guard_.get(), 2);
    telemetry_.Start(LoopPriority(config));

    const ScenarioConfig scenario = MakeScenarioConfig(config);
    backend_ = std::make_unique<SimulatedPlatform>(
        scenario.plant,
        config.modes.start_engaged ? config.geometry.neutral_pose : config.modes.park_pose,
        scenario.disturbance);
    local_law_ = scenario.controller;  // the plant's own law: the nominal model, same gains
    mode_params_ = config.modes;
    mode_params_.startup_timeout = config.service.startup_timeout;
    mode_ = InitialModeState(mode_params_);
    sensed_.pose =
        config.modes.start_engaged ? config.geometry.neutral_pose : config.modes.park_pose;
  }

  int Run(double wall_duration) {
    NotifyReady();
    if (!WaitForPeers()) return 3;
    const bool lockstep = config_.service.loop == LoopMode::kLockstep;
    spdlog::info("plant {} running {} at {} Hz (platform {}, domain {})",
                 lockstep ? "lockstep" : "real time",
                 lockstep ? "for the scenario" : "until stopped", 1.0 / config_.dt,
                 config_.service.platform_id, config_.service.domain);
    const int64_t loop_start = MonotonicNs();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      Sense(0);
      Publish(0);
      PublishModeIfChanged(true);
    }
    if (lockstep) {
      RunLockstep();
    } else {
      RunRealTime(wall_duration);
    }
    std::lock_guard<std::mutex> lock(mutex_);
    stats_->steps = k_;
    stats_->loop_wall_time = static_cast<double>(MonotonicNs() - loop_start) * 1e-9;
    stats_->platform_time = static_cast<double>(k_) * config_.dt;
    stats_->faults = mode_.faults;
    stats_->dds_missed_deadlines = command_reader_.MissedDeadlines();
    stats_->telemetry_dropped = telemetry_.dropped();
    return 0;
  }

 private:
  void RunRealTime(double wall_duration) {
    const int64_t period_ns = static_cast<int64_t>(std::llround(config_.dt * 1e9));
    const int64_t spin_ns = static_cast<int64_t>(std::llround(config_.service.spin_margin * 1e9));
    const int64_t wall_end =
        wall_duration > 0.0 ? MonotonicNs() + static_cast<int64_t>(wall_duration * 1e9) : 0;
    int64_t next_tick = MonotonicNs() + period_ns;
    while (!stop_->stop_requested()) {
      if (wall_end != 0 && MonotonicNs() >= wall_end) break;
      const int64_t now = MonotonicNs();
      if (now > next_tick) {
        ++stats_->overruns;
        if (now > next_tick + period_ns) next_tick = now;  // resynchronise after a stall
      }
      // Sleep to spin_margin before the tick, then poll the clock: the kernel's wake-up
      // latency is taken off the tick, at the cost of spin_margin of CPU per period.
      SleepUntilMonotonic(next_tick - spin_ns);
      while (spin_ns > 0 && MonotonicNs() < next_tick) {
      }
      std::lock_guard<std::mutex> lock(mutex_);
      stats_->jitter_us.Add(static_cast<double>(MonotonicNs() - next_tick) * 1e-3);
      next_tick += period_ns;
      Advance(TakeCommand(k_));
    }
  }

  // Lockstep: while the controller is in charge, the step runs in the command reader's
  // listener on DDS's receive thread the moment the answer to state k arrives (no wake-up of
  // this thread on the critical path). This thread steps the modes where the plant is on its
  // own, re-publishes a state left unanswered for 100 ms (lost during discovery), and gives
  // up after lockstep_timeout without progress.
  void RunLockstep() {
    const std::int64_t steps = StepCount(config_.duration, config_.dt);
    std::unique_lock<std::mutex> lock(mutex_);
    lockstep_steps_ = steps;
    listener_stepping_ = true;
    std::int64_t last_k = k_;
    int64_t last_progress = MonotonicNs();
    while (!stop_->stop_requested() && k_ < steps) {
      if (!RemoteInCharge()) {
        Advance(TakeCommand(k_));
        continue;
      }
      // An answer that came before the listener could act on it.
      if (TakeCommand(k_) && command_.state_seq == static_cast<uint64_t>(k_)) {
        Advance(true);
        continue;
      }
      wake_.wait_for(lock, milliseconds(100), [&] {
        return stop_->stop_requested() || k_ >= steps || !RemoteInCharge() || k_ != last_k;
      });
      const int64_t now = MonotonicNs();
      if (k_ != last_k) {
        last_k = k_;
        last_progress = now;
        continue;
      }
      if (k_ >= steps || !RemoteInCharge() || stop_->stop_requested()) continue;
      if (now - last_progress > static_cast<int64_t>(config_.service.lockstep_timeout * 1e9)) {
        spdlog::warn("lockstep: no command for state {} within {} s", k_,
                     config_.service.lockstep_timeout);
        command_rx_mono_ =
            now - static_cast<int64_t>(1e9 * (config_.service.command_deadline + 1.0));
        Advance(false);  // the stale command faults the mode machine: the plant parks itself
        last_progress = now;
        continue;
      }
      ++stats_->lockstep_retries;  // lost at start-up (discovery): ask again
      Publish(k_);
    }
    listener_stepping_ = false;
  }

  void OnCommand() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!listener_stepping_ || k_ >= lockstep_steps_ || !RemoteInCharge()) return;
    if (!TakeCommand(k_) || command_.state_seq != static_cast<uint64_t>(k_)) return;
    const PlatformMode before = mode_.mode;
    Advance(true);
    // Wake the lockstep thread only when it has something to do.
    if (k_ >= lockstep_steps_ || !RemoteInCharge() || mode_.mode != before) wake_.notify_one();
  }

  bool RemoteInCharge() const {
    return mode_.mode == PlatformMode::kEngaging || mode_.mode == PlatformMode::kEngaged ||
           (mode_.mode == PlatformMode::kParking && !mode_.local_parking);
  }

  // One period from state k_: mode machine, forces, the backend for dt, then state k_ + 1
  // (not sensed or published past the end of a lockstep run: states 0 .. N-1, as stewart-sim).
  void Advance(bool received) {
    const double dt = config_.dt;
    const std::int64_t k = k_;
    request_reader_.Take(&requests_, &request_infos_, 16);  // buffers reused: no allocation
    ModeInputs in;
    in.t = static_cast<double>(k) * dt;
    in.request = HighestPriority(requests_, config_.service.platform_id);
    in.sensing_ok = sensed_.valid;
    in.command_received = received;
    // The newest command's age, measured once: the same value decides and is reported.
    tick_command_age_ = have_command_ ? CommandAge() : -1.0;
    in.command_fresh = have_command_ && tick_command_age_ <= config_.service.command_deadline;
    in.command_bad = have_command_ && !FromIdl6(command_.leg_force).allFinite();
    in.pose = sensed_.pose;
    in.pose_dot = sensed_.pose_dot;
    const PlatformMode before = mode_.mode;
    step_ = k;
    const ModeOutputs out = StepModeMachine(mode_params_, in, &mode_);
    if (out.changed) OnModeChange(before, in.t);
    previous_tick_command_age_ = tick_command_age_;

    Vector6d forces = Vector6d::Zero();
    bool brakes = false;
    switch (out.source) {
      case ForceSource::kBrakes:
        brakes = true;
        break;
      case ForceSource::kRemote:
        forces = FromIdl6(command_.leg_force);
        break;
      case ForceSource::kLocal: {
        const SmcInput law_in{sensed_.pose, sensed_.pose_dot, out.local_reference.pose,
                              out.local_reference.pose_dot, out.local_reference.pose_ddot};
        const SmcOutput law = CalcSlidingModeControl(local_law_, law_in);
        if (law.status == SmcStatus::kOk) {
          forces = law.leg_forces;
        } else {
          brakes = true;
        }
        break;
      }
    }
    if (!forces.allFinite()) {
      ++stats_->nonfinite_forces;
      forces.setZero();
      brakes = true;
    }
    forces = ClampLegForces(forces, backend_->LegForceLimit(), nullptr);
    applied_ = brakes ? Vector6d::Zero() : forces;
    stats_->peak_applied_force =
        std::max(stats_->peak_applied_force, applied_.cwiseAbs().maxCoeff());

    backend_->Apply(applied_, brakes, dt);
    k_ = k + 1;
    if (config_.service.loop == LoopMode::kLockstep && k_ >= lockstep_steps_) return;
    Sense(k_);
    Publish(k_);
    PublishModeIfChanged(false);
  }

  nanoseconds CommandDeadline() const {
    return nanoseconds(static_cast<int64_t>(config_.service.command_deadline * 1e9));
  }

  bool WaitForPeers() {
    const int64_t deadline =
        MonotonicNs() + static_cast<int64_t>(config_.service.startup_timeout * 1e9);
    const auto wanted = static_cast<uint32_t>(config_.service.wait_for_readers);
    const bool need_controller =
        config_.service.loop == LoopMode::kLockstep || config_.modes.start_engaged;
    // Readers of the state (cueing, controller) and of its telemetry batches (recorder).
    auto state_readers = [this] {
      return state_writer_.MatchedReaders() + state_telemetry_.MatchedReaders();
    };
    while (!stop_->stop_requested()) {
      const bool readers = state_readers() >= wanted;
      const bool controller = !need_controller || command_reader_.MatchedWriters() >= 1;
      if (readers && controller) {
        spdlog::info("peers discovered: {} state readers ({} telemetry), {} command writers",
                     state_readers(), state_telemetry_.MatchedReaders(),
                     command_reader_.MatchedWriters());
        return true;
      }
      if (MonotonicNs() > deadline) {
        spdlog::error("startup timeout: {} of {} state readers, {} command writers after {} s",
                      state_readers(), wanted, command_reader_.MatchedWriters(),
                      config_.service.startup_timeout);
        return config_.service.loop == LoopMode::kRealTime && !need_controller;
      }
      waitset_.Wait(milliseconds(20));
    }
    return false;
  }

  double CommandAge() const { return static_cast<double>(MonotonicNs() - command_rx_mono_) * 1e-9; }

  // Takes the newest command; true when it answers state k (real time: any newer command).
  bool TakeCommand(std::int64_t k) {
    stewart_msg_ActuatorCommand cmd{};
    if (command_reader_.TakeLatest(&cmd) == 0) return false;
    if (cmd.platform_id != config_.service.platform_id) return false;
    if (have_command_ && cmd.state_seq <= command_.state_seq) {
      ++stats_->stale_commands;
      return false;
    }
    command_ = cmd;
    have_command_ = true;
    command_rx_mono_ = MonotonicNs();
    command_rx_step_ = k;
    ++stats_->commands;
    return true;
  }

  void Sense(std::int64_t k) {
    const LegMeasurement legs = backend_->ReadLegs();
    const Vector6d guess = PredictPose(sensed_, config_.dt);
    SensedState s = SensePlatform(config_.geometry, legs, guess);
    if (!s.valid) {
      spdlog::error("forward kinematics failed at step {}: {}", k, ToString(s.fk.status));
      s.pose = sensed_.pose;  // keep the last good pose for the record; mode machine faults
      s.pose_dot.setZero();
    }
    sensed_ = s;
    stats_->fk_max_iterations = std::max(stats_->fk_max_iterations, s.fk.iterations);
    stats_->fk_max_residual = std::max(stats_->fk_max_residual, s.fk.residual);
  }

  void Publish(std::int64_t k) {
    stewart_msg_PlatformState msg{};
    msg.platform_id = config_.service.platform_id;
    msg.seq = static_cast<uint64_t>(k);
    msg.stamp_ns = dds::WallClockNs();
    msg.platform_time = static_cast<double>(k) * config_.dt;
    ToIdl(sensed_.pose, msg.pose);
    ToIdl(sensed_.pose_dot, msg.pose_dot);
    ToIdl(sensed_.legs.length, msg.leg_length);
    ToIdl(sensed_.legs.rate, msg.leg_rate);
    ToIdl(applied_, msg.leg_force);
    msg.fk_iterations = static_cast<uint32_t>(std::max(0, sensed_.fk.iterations));
    msg.fk_residual = sensed_.fk.residual;
    msg.mode = static_cast<stewart_msg_PlatformModeKind>(mode_.mode);
    msg.fault_bits = mode_.faults;
    const dds_return_t rc = state_writer_.Write(msg);
    if (rc != DDS_RETCODE_OK) spdlog::warn("state {} not written: {}", k, dds_strretcode(rc));
    state_telemetry_.Push(msg);
  }

  void PublishModeIfChanged(bool force) {
    if (!force && published_mode_ == mode_.mode && published_faults_ == mode_.faults) return;
    stewart_msg_PlatformMode msg{};
    msg.platform_id = config_.service.platform_id;
    msg.seq = mode_seq_++;
    msg.stamp_ns = dds::WallClockNs();
    msg.mode = static_cast<stewart_msg_PlatformModeKind>(mode_.mode);
    msg.fault_bits = mode_.faults;
    mode_writer_.Write(msg);
    published_mode_ = mode_.mode;
    published_faults_ = mode_.faults;
  }

  void OnModeChange(PlatformMode before, double t) {
    if (before != mode_.mode) {
      spdlog::info("t = {:.3f} s: {} -> {} (faults 0x{:x})", t, ToString(before),
                   ToString(mode_.mode), mode_.faults);
      stats_->mode_changes.emplace_back(t, ToString(mode_.mode));
    }
    if (mode_.mode == PlatformMode::kFault && before != PlatformMode::kFault && have_command_) {
      stats_->fault_detect_latency = tick_command_age_;
      stats_->fault_previous_tick_age = previous_tick_command_age_;
      stats_->fault_detect_ticks = step_ - command_rx_step_;
      spdlog::warn("fault detected {:.1f} ms after the last actuator command",
                   stats_->fault_detect_latency * 1e3);
    }
  }

  const StewartConfig& config_;
  StopSignal* stop_;
  PlantRunStats* stats_;
  // Before the readers: the command listener takes the mutex and reads the flag from the
  // moment the reader exists, and steps only while listener_stepping_ is set.
  std::mutex mutex_;
  std::condition_variable wake_;
  bool listener_stepping_ = false;
  std::int64_t lockstep_steps_ = 0;
  std::int64_t k_ = 0;  // the state last published
  dds::Participant participant_;
  dds::Topics topics_;
  dds::Writer<stewart_msg_PlatformState> state_writer_;
  dds::TelemetryPublisher telemetry_;  // before the readers whose listeners push to it
  dds::TelemetryQueue<stewart_msg_PlatformState>& state_telemetry_;
  dds::Writer<stewart_msg_PlatformMode> mode_writer_;
  dds::Reader<stewart_msg_ActuatorCommand> command_reader_;
  dds::Reader<stewart_msg_ModeRequest> request_reader_;
  dds::GuardCondition guard_;
  dds::WaitSet waitset_;
  StopWake stop_wake_;  // after guard_: removed before it is destroyed

  std::unique_ptr<ActuatorBackend> backend_;
  ControllerModel local_law_;
  ModeParams mode_params_;
  ModeMachineState mode_;
  SensedState sensed_;
  Vector6d applied_ = Vector6d::Zero();
  stewart_msg_ActuatorCommand command_{};
  std::vector<stewart_msg_ModeRequest> requests_;
  std::vector<dds_sample_info_t> request_infos_;
  bool have_command_ = false;
  int64_t command_rx_mono_ = 0;
  std::int64_t command_rx_step_ = 0;
  double tick_command_age_ = -1.0;           // s, this tick's newest-command age (-1: none)
  double previous_tick_command_age_ = -1.0;  // s, the same at the previous tick
  std::int64_t step_ = 0;
  uint64_t mode_seq_ = 0;
  PlatformMode published_mode_ = PlatformMode::kPowerUp;
  uint32_t published_faults_ = 0;
};

}  // namespace

int RunPlant(const StewartConfig& config, StopSignal* stop, double wall_duration,
             PlantRunStats* stats) {
  if (config.service.loop == LoopMode::kRealTime) {
    // Before the participant exists, so that DDS's own threads inherit the policy. The tick
    // runs a step above the controller and cueing (equal SCHED_FIFO priorities do not preempt
    // each other), so their work never delays a deadline wake-up.
    const int priority = config.service.realtime_priority > 0
                             ? std::min(99, config.service.realtime_priority + 5)
                             : 0;
    spdlog::info("real-time loop: {}", PrepareRealTimeThread(priority));
  }
  PlantNode node(config, stop, stats);
  return node.Run(wall_duration);
}

std::string FormatPlantStatsJson(const PlantRunStats& s) {
  JsonWriter w;
  w.BeginObject();
  w.Key("steps").Value(static_cast<long long>(s.steps));
  w.Key("platform_time").Value(s.platform_time);
  w.Key("loop_wall_time").Value(s.loop_wall_time);
  w.Key("steps_per_second")
      .Value(s.loop_wall_time > 0 ? static_cast<double>(s.steps) / s.loop_wall_time : 0.0);
  w.Key("overruns").Value(static_cast<long long>(s.overruns));
  w.Key("jitter_us").BeginObject();
  w.Key("p50").Value(s.jitter_us.Quantile(0.50));
  w.Key("p99").Value(s.jitter_us.Quantile(0.99));
  w.Key("max").Value(s.jitter_us.max());
  w.Key("ticks").Value(static_cast<long long>(s.jitter_us.count()));
  w.EndObject();
  w.Key("dds_missed_deadlines").Value(static_cast<long long>(s.dds_missed_deadlines));
  w.Key("telemetry_dropped").Value(static_cast<long long>(s.telemetry_dropped));
  w.Key("lockstep_retries").Value(static_cast<long long>(s.lockstep_retries));
  w.Key("commands").Value(static_cast<long long>(s.commands));
  w.Key("stale_commands").Value(static_cast<long long>(s.stale_commands));
  w.Key("fault_bits").Value(static_cast<long long>(s.faults));
  w.Key("fault_detect_latency").Value(s.fault_detect_latency);
  w.Key("fault_detect_ticks").Value(s.fault_detect_ticks);
  w.Key("fault_previous_tick_age").Value(s.fault_previous_tick_age);
  w.Key("peak_applied_force").Value(s.peak_applied_force);
  w.Key("nonfinite_forces").Value(static_cast<long long>(s.nonfinite_forces));
  w.Key("fk_max_iterations").Value(s.fk_max_iterations);
  w.Key("fk_max_residual").Value(s.fk_max_residual);
  w.Key("mode_changes").BeginArray();
  for (const auto& [t, m] : s.mode_changes) {
    w.BeginObject().Key("t").Value(t).Key("mode").Value(m).EndObject();
  }
  w.EndArray();
  w.EndObject();
  return w.str();
}

}  // namespace stewart
