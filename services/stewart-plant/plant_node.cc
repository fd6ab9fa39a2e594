#include "services/stewart-plant/plant_node.h"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <type_traits>

#include <spdlog/spdlog.h>

#include "common/plant/safety_supervisor.h"
#include "common/plant/stop_sequence.h"
#include "common/service/clock.h"
#include "common/util/durations.h"
#include "common/util/json_writer.h"
#include "services/stewart-plant/actuator_backend.h"
#include "services/stewart-plant/plant_topics.h"
#include "services/stewart-plant/udp_drive_backend.h"

namespace stewart {
namespace {

using std::chrono::milliseconds;

// How long after a stop request the plant waits for the park before it sets the brakes
// anyway (s beyond modes.park_duration or fallback_duration, whichever is longer).
constexpr double kStopMargin = 2.0;

class PlantNode {
 public:
  PlantNode(const StewartConfig& config, StopSignal* stop, PlantRunStats* stats)
      : config_(config),
        stop_(stop),
        stats_(stats),
        supervisor_(MakeSupervisorParams(config)),
        topics_(config, stats, [this] { OnCommand(); }),
        stop_wake_(stop, [this] {
          topics_.Wake();
          wake_.notify_all();
        }) {
    const ScenarioConfig scenario = MakeScenarioConfig(config);
    if (config.plant_backend == PlantBackend::kUdp) {
      backend_ =
          std::make_unique<UdpDriveBackend>(config, config.service.loop == LoopMode::kLockstep);
    } else {
      backend_ = std::make_unique<SimulatedPlatform>(
          scenario.plant, InitialPose(config), scenario.disturbance, scenario.effects, config.dt);
    }
  }

  int Run(double wall_duration) {
    NotifyReady(Health::kLater);  // healthy once it publishes states
    const std::optional<std::vector<WriterId>> bind = topics_.WaitForPeers(*stop_);
    if (!bind) return 3;
    if (!bind->empty()) {
      std::lock_guard<std::mutex> lock(mutex_);
      for (const WriterId id : *bind) supervisor_.BindController(id);
      DrainEvents();
    }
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
    NotifyHealthy();  // publishing states
    if (lockstep) {
      RunLockstep();
    } else {
      RunRealTime(wall_duration);
    }
    std::lock_guard<std::mutex> lock(mutex_);
    stats_->loop_wall_time = NsToSeconds(MonotonicNs() - loop_start);
    if (!lockstep) stats_->steps = k_;
    stats_->platform_time = static_cast<double>(stats_->steps) * config_.dt;
    stats_->faults = supervisor_.mode().faults;
    stats_->dds_missed_deadlines = topics_.MissedDeadlines();
    stats_->telemetry_dropped = topics_.telemetry().dropped();
    stats_->states_unwritten = topics_.states_unwritten();
    stats_->telemetry_published = topics_.telemetry().Published();
    stats_->supervisor = supervisor_.counters();
    stats_->final_mode = ToString(supervisor_.mode().mode);
    stats_->final_pose = sensing_.state().pose;
    stats_->final_pose_dot = sensing_.state().pose_dot;
    stats_->fk_failures = sensing_.failures();
    stats_->fk_max_iterations = sensing_.max_iterations();
    stats_->fk_max_residual = sensing_.max_residual();
    stats_->braked_at_exit = supervisor_.Stopped() || stats_->stop_immediate;
    backend_->Shutdown();
    JsonWriter backend_stats;
    backend_stats.BeginObject();
    backend_->WriteStats(&backend_stats);
    backend_stats.EndObject();
    stats_->backend_json = backend_stats.str();
    return 0;
  }

 private:
  // The controlled stop (common/plant/stop_sequence.h): the first request parks on the local
  // law, a second one or a park past its time sets the brakes at once.
  StopSequence::State UpdateStop(bool end_of_run) {
    const double now = NsToSeconds(MonotonicNs());
    const int requests = stop_->stop_count();
    if (stop_sequence_.Begin(now, requests, end_of_run)) {
      supervisor_.RequestStop();
      spdlog::info("stopping: parking on the local law, then the brakes ({})",
                   requests > 0 ? "signal" : "end of the run");
    }
    if (stop_sequence_.BrakeNow(now, requests, supervisor_.Stopped())) {
      spdlog::warn("{}: brakes now",
                   requests > 1 ? "second stop request" : "the park took too long");
      stats_->stop_immediate = true;
      backend_->Apply(Vector6d::Zero(), true, config_.dt);
    }
    if (stop_sequence_.park_time() >= 0.0) stats_->stop_park_time = stop_sequence_.park_time();
    return stop_sequence_.state();
  }

  void RunRealTime(double wall_duration) {
    const int64_t wall_end = wall_duration > 0.0 ? MonotonicNs() + SecondsToNs(wall_duration) : 0;
    PeriodicTicker ticker(SecondsToNs(config_.dt), SecondsToNs(config_.service.spin_margin));
    for (;;) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (UpdateStop(wall_end != 0 && MonotonicNs() >= wall_end) == StopSequence::State::kDone) {
          break;
        }
      }
      ticker.Wait();  // spinning the last spin_margin
      std::lock_guard<std::mutex> lock(mutex_);
      stats_->jitter_us.Add(static_cast<double>(MonotonicNs() - ticker.tick_ns()) * 1e-3);
      stats_->overruns = ticker.overruns();
      ticker.Next();
      TakeCommands();
      Advance();
    }
  }

  // Lockstep: while the controller is in charge, the step runs in the command reader's
  // listener on DDS's receive thread the moment the answer to state k arrives (no wake-up of
  // this thread on the critical path). This thread steps the modes where the plant is on its
  // own, re-publishes a state left unanswered for 100 ms (lost during discovery), and gives
  // up after lockstep_timeout without progress. After the scenario the platform parks on the
  // local law in simulated time (states no longer published: the run is states 0 .. N-1, as
  // stewart-sim's).
  void RunLockstep() {
    const std::int64_t steps = StepCount(config_.duration, config_.dt);
    std::unique_lock<std::mutex> lock(mutex_);
    lockstep_steps_ = steps;
    listener_stepping_ = true;
    std::int64_t last_k = k_;
    int64_t last_progress = MonotonicNs();
    while (k_ < steps) {
      if (UpdateStop(false) == StopSequence::State::kDone) break;
      if (!supervisor_.RemoteInCharge()) {
        TakeCommands();
        Advance();
        continue;
      }
      // An answer that came before the listener could act on it.
      if (TakeCommands()) {
        Advance();
        continue;
      }
      wake_.wait_for(lock, milliseconds(100), [&] {
        return stop_->stop_requested() || k_ >= steps || !supervisor_.RemoteInCharge() ||
               k_ != last_k;
      });
      const int64_t now = MonotonicNs();
      if (k_ != last_k) {
        last_k = k_;
        last_progress = now;
        continue;
      }
      if (k_ >= steps || !supervisor_.RemoteInCharge() || stop_->stop_requested()) continue;
      if (now - last_progress > SecondsToNs(config_.service.lockstep_timeout)) {
        spdlog::warn("lockstep: no command for state {} within {} s", k_,
                     config_.service.lockstep_timeout);
        command_timed_out_ = true;  // the supervisor faults: the plant parks itself
        Advance();
        command_timed_out_ = false;
        last_progress = now;
        continue;
      }
      ++stats_->lockstep_retries;  // lost at start-up (discovery): ask again
      Publish(k_);
    }
    listener_stepping_ = false;
    stats_->steps = k_;
    // The end of the scenario: park in simulated time, unpublished.
    publish_ = false;
    const std::int64_t park_limit =
        k_ + StepCount(config_.modes.park_duration + config_.modes.fallback_duration + kStopMargin,
                       config_.dt);
    supervisor_.RequestStop();
    while (!supervisor_.Stopped() && k_ < park_limit) Advance();
    stats_->stop_park_time = static_cast<double>(k_ - stats_->steps) * config_.dt;
    if (!supervisor_.Stopped()) stats_->stop_immediate = true;
    PublishModeIfChanged(false);
  }

  void OnCommand() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!listener_stepping_ || k_ >= lockstep_steps_ || !supervisor_.RemoteInCharge()) return;
    if (!TakeCommands()) return;
    const PlatformMode before = supervisor_.mode().mode;
    Advance();
    // Wake the lockstep thread only when it has something to do.
    if (k_ >= lockstep_steps_ || !supervisor_.RemoteInCharge() ||
        supervisor_.mode().mode != before) {
      wake_.notify_one();
    }
  }

  // Offers every command taken to the supervisor; true when the bound controller's answer to
  // state k_ is among them.
  bool TakeCommands() {
    const int accepted = topics_.TakeCommands(&supervisor_, k_, NsToSeconds(MonotonicNs()));
    if (accepted > 0) {
      stats_->commands += accepted;
      command_rx_step_ = k_;
    }
    DrainEvents();
    return supervisor_.HasCommandFor(k_);
  }

  // One period from state k_: the supervisor decides the force, the backend holds it for dt,
  // then state k_ + 1 (not sensed or published past the end of a lockstep run: states 0 .. N-1,
  // as stewart-sim).
  void Advance() {
    const double dt = config_.dt;
    const std::int64_t k = k_;
    topics_.TakeReferences(&supervisor_, k);
    DrainEvents();
    topics_.TakeStatuses(&supervisor_, k);
    SupervisorTick tick;
    tick.t = static_cast<double>(k) * dt;
    tick.k = k;
    tick.now = NsToSeconds(MonotonicNs());
    tick.request = topics_.TakeRequest();
    const SensedState& sensed = sensing_.state();
    tick.sensing_ok = sensed.valid;
    tick.pose = sensed.pose;
    tick.pose_dot = sensed.pose_dot;
    tick.command_timed_out = command_timed_out_;
    tick.drives_ok = backend_->Healthy(nullptr);
    if (tick.drives_ok != drives_ok_) {  // logged on change, and only then the reason formatted
      if (tick.drives_ok) {
        spdlog::info("drives ok again at step {}", k);
      } else {
        std::string problem;
        backend_->Healthy(&problem);
        spdlog::error("drives at step {}: {}; brakes until a reset", k, problem);
      }
      drives_ok_ = tick.drives_ok;
    }
    const PlatformMode before = supervisor_.mode().mode;
    const SupervisorOutput out = supervisor_.Tick(tick);
    if (supervisor_.counters().plant_stalls != logged_stalls_) {
      // Counted always (plant_stalls), logged when it reached the deadline: without the
      // excuse that one would have faulted the platform.
      logged_stalls_ = supervisor_.counters().plant_stalls;
      if (supervisor_.counters().last_plant_stall >= config_.service.command_deadline) {
        spdlog::warn(
            "step {}: the plant's loop stalled {:.1f} ms (past the command deadline): not "
            "charged to the controller",
            k, supervisor_.counters().last_plant_stall * 1e3);
      }
    }
    if (out.acknowledge_drive_faults) backend_->AcknowledgeFaults();
    DrainEvents();
    if (out.mode_changed) OnModeChange(before, tick.t, k, out.command_age);
    previous_tick_command_age_ = out.command_age;

    applied_ = out.leg_forces;
    source_ = out.source;
    applied_controller_ = out.controller;
    stats_->peak_applied_force =
        std::max(stats_->peak_applied_force, applied_.cwiseAbs().maxCoeff());
    if (config_.service.loop == LoopMode::kRealTime && source_ == AppliedSource::kController) {
      stats_->state_to_apply_us.Add(static_cast<double>(MonotonicNs() - published_ns_) * 1e-3);
    }
    backend_->Apply(applied_, out.brakes, dt);
    k_ = k + 1;
    Sense(k_);
    const bool past_end = config_.service.loop == LoopMode::kLockstep && k_ >= lockstep_steps_;
    if (!publish_ || past_end) return;
    Publish(k_);
    PublishModeIfChanged(false);
  }

  void Sense(std::int64_t k) {
    const PlatformSensing::Change change = sensing_.Sense(backend_->ReadLegs());
    if (change == PlatformSensing::Change::kLost) {  // logged once per loss, not every tick
      spdlog::error("forward kinematics failed at step {}: {}; brakes until a reset", k,
                    ToString(sensing_.state().fk.status));
    } else if (change == PlatformSensing::Change::kRecovered) {
      spdlog::info("forward kinematics recovered at step {} (re-seeded from the parked pose)", k);
    }
  }

  void Publish(std::int64_t k) {
    topics_.PublishState(k, sensing_.state(), applied_, source_, supervisor_.mode(),
                         applied_controller_);
    published_ns_ = MonotonicNs();
  }

  void PublishModeIfChanged(bool force) { topics_.PublishMode(supervisor_.mode(), force); }

  void DrainEvents() { topics_.DrainEvents(&supervisor_, static_cast<double>(k_) * config_.dt); }

  void OnModeChange(PlatformMode before, double t, std::int64_t step, double command_age) {
    const ModeMachineState& m = supervisor_.mode();
    if (before != m.mode) {
      spdlog::info("t = {:.3f} s: {} -> {} (faults 0x{:x})", t, ToString(before), ToString(m.mode),
                   m.faults);
      stats_->mode_changes.emplace_back(t, ToString(m.mode));
    }
    if (m.mode == PlatformMode::kFault && before != PlatformMode::kFault && command_age >= 0.0) {
      stats_->fault_detect_latency = command_age;
      stats_->fault_previous_tick_age = previous_tick_command_age_;
      stats_->fault_detect_ticks = step - command_rx_step_;
      spdlog::warn("fault detected {:.1f} ms after the last accepted actuator command",
                   stats_->fault_detect_latency * 1e3);
    }
  }

  const StewartConfig& config_;
  StopSignal* stop_;
  PlantRunStats* stats_;
  SafetySupervisor supervisor_;
  // Before the readers: the command listener takes the mutex and reads the flag from the
  // moment the reader exists, and steps only while listener_stepping_ is set.
  std::mutex mutex_;
  std::condition_variable wake_;
  bool listener_stepping_ = false;
  std::int64_t lockstep_steps_ = 0;
  std::int64_t k_ = 0;  // the state last published
  PlantTopics topics_;  // after the mutex and the flags its command listener reads
  StopWake stop_wake_;  // after topics_: removed before it is destroyed

  std::unique_ptr<ActuatorBackend> backend_;
  PlatformSensing sensing_{config_.geometry, config_.dt, InitialPose(config_),
                           config_.modes.park_pose};
  Vector6d applied_ = Vector6d::Zero();
  AppliedSource source_ = AppliedSource::kBrakes;
  WriterId applied_controller_ = 0;  // whose command source_ == kController applied
  bool publish_ = true;
  bool command_timed_out_ = false;
  bool drives_ok_ = true;
  int64_t published_ns_ = 0;  // when the newest state was written
  // Parked within the longer of the two ramps, with a margin, or the brakes anyway.
  StopSequence stop_sequence_{
      std::max(config_.modes.park_duration, config_.modes.fallback_duration) + kStopMargin};
  std::int64_t command_rx_step_ = 0;
  double previous_tick_command_age_ = -1.0;  // s, the newest accepted command's age last tick
  std::uint64_t logged_stalls_ = 0;          // the supervisor's plant_stalls last logged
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

}  // namespace stewart
