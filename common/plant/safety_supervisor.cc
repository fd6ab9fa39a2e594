#include "common/plant/safety_supervisor.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "common/plant/platform_plant.h"
#include "common/trajectory/blend.h"

namespace stewart {
namespace {

bool IsBrakedMode(PlatformMode m) {
  return m == PlatformMode::kPowerUp || m == PlatformMode::kIdle;
}

std::int64_t AsState(std::uint64_t seq) {
  return seq > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())
             ? std::numeric_limits<std::int64_t>::max()
             : static_cast<std::int64_t>(seq);
}

}  // namespace

const char* ToString(Refusal r) {
  switch (r) {
    case Refusal::kForeignWriter:
      return "foreign writer";
    case Refusal::kFutureState:
      return "future state";
    case Refusal::kLate:
      return "late";
    case Refusal::kNonFinite:
      return "non-finite";
    case Refusal::kOverLimit:
      return "over the force limit";
    case Refusal::kCount:
      break;
  }
  return "unknown";
}

const char* ToString(AppliedSource s) {
  switch (s) {
    case AppliedSource::kBrakes:
      return "brakes";
    case AppliedSource::kController:
      return "controller";
    case AppliedSource::kLocalLaw:
      return "local law";
    case AppliedSource::kRideThrough:
      return "ride-through";
  }
  return "unknown";
}

const char* ToString(RequestRefusal r) {
  switch (r) {
    case RequestRefusal::kNotIdle:
      return "not idle";
    case RequestRefusal::kNoController:
      return "no controller answering";
    case RequestRefusal::kSeveralControllers:
      return "more than one controller answering";
    case RequestRefusal::kNoCueing:
      return "no cueing answering";
    case RequestRefusal::kSeveralCueings:
      return "more than one cueing answering";
    case RequestRefusal::kStopping:
      return "stopping";
    case RequestRefusal::kNotBraked:
      return "brakes not holding";
    case RequestRefusal::kDrivesNotReady:
      return "drives did not clear their fault";
  }
  return "unknown";
}

void ValidateSupervisorParams(const SupervisorParams& p) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(p.command_deadline)) {
    throw std::invalid_argument("command_deadline must be finite and > 0 s, got " +
                                std::to_string(p.command_deadline));
  }
  if (!positive(p.period) || p.period > p.command_deadline) {
    throw std::invalid_argument("period must be finite, > 0 s and at most command_deadline, got " +
                                std::to_string(p.period));
  }
  if (!(std::isfinite(p.own_stall_threshold) && p.own_stall_threshold >= 0.0 &&
        p.own_stall_threshold <= p.command_deadline)) {
    throw std::invalid_argument(
        "own_stall_threshold must be finite, >= 0 s and at most command_deadline, got " +
        std::to_string(p.own_stall_threshold));
  }
  if (!positive(p.reference_max_age)) {
    throw std::invalid_argument("reference_max_age must be finite and > 0 s, got " +
                                std::to_string(p.reference_max_age));
  }
  if (!positive(p.leg_force_limit)) {
    throw std::invalid_argument("leg_force_limit must be finite and > 0 N, got " +
                                std::to_string(p.leg_force_limit));
  }
  if (p.standby_controllers < 0 || p.standby_controllers >= AnswerCandidates::kCapacity) {
    throw std::invalid_argument("standby_controllers must be in [0, " +
                                std::to_string(AnswerCandidates::kCapacity - 1) + "], got " +
                                std::to_string(p.standby_controllers));
  }
  if (p.engage_answers < 1 || p.engage_answers > 100000) {
    throw std::invalid_argument("engage_answers must be in [1, 100000], got " +
                                std::to_string(p.engage_answers));
  }
  if (p.drive_reset_ticks < 1) {
    throw std::invalid_argument("drive_reset_ticks must be >= 1, got " +
                                std::to_string(p.drive_reset_ticks));
  }
}

bool AnswerCandidates::Note(WriterId writer, std::int64_t answered, std::int64_t newest) {
  for (AnswerRun& r : runs_) {
    if (r.writer != writer) continue;
    if (answered == r.last_state + 1) {
      ++r.run;
      r.last_state = answered;
    } else if (answered > r.last_state) {
      r.run = 1;
      r.last_state = answered;
    }  // the same state again, or an older one: no change
    return true;
  }
  for (AnswerRun& r : runs_) {
    if (r.writer == 0 || r.last_state < newest - 2) {
      r = AnswerRun{writer, answered, 1};
      return true;
    }
  }
  return false;
}

int AnswerCandidates::Qualified(int n, std::int64_t newest,
                                std::array<WriterId, kCapacity>* writers) const {
  int count = 0;
  for (const AnswerRun& r : runs_) {
    if (r.writer == 0 || r.run < n || r.last_state < newest - 1) continue;
    (*writers)[static_cast<std::size_t>(count++)] = r.writer;
  }
  return count;
}

SafetySupervisor::SafetySupervisor(const SupervisorParams& params)
    : params_(params),
      mode_(InitialModeState(params.modes)),
      clock_(params.own_stall_threshold > 0.0 ? params.own_stall_threshold
                                              : std::numeric_limits<double>::infinity(),
             params.period) {
  ValidateSupervisorParams(params_);
  braked_ = !params_.modes.start_engaged;
}

void SafetySupervisor::Emit(SupervisorEvent::Kind kind, std::uint8_t reason, WriterId writer,
                            std::uint64_t state_seq, std::uint64_t count) {
  if (event_count_ >= kEventCapacity) {
    ++counters_.events_dropped;
    return;
  }
  events_[static_cast<std::size_t>(event_count_++)] =
      SupervisorEvent{kind, reason, writer, state_seq, count};
}

bool SafetySupervisor::RefuseCommand(Refusal why, WriterId writer, std::uint64_t state_seq) {
  const std::uint64_t n = ++counters_.commands_refused[static_cast<std::size_t>(why)];
  if (why != Refusal::kLate) {
    Emit(SupervisorEvent::Kind::kCommandRefused, static_cast<std::uint8_t>(why), writer, state_seq,
         n);
  }
  return false;
}

void SafetySupervisor::RefuseReference(Refusal why, WriterId writer, std::uint64_t state_seq) {
  const std::uint64_t n = ++counters_.references_refused[static_cast<std::size_t>(why)];
  if (why != Refusal::kLate) {
    Emit(SupervisorEvent::Kind::kReferenceRefused, static_cast<std::uint8_t>(why), writer,
         state_seq, n);
  }
}

bool SafetySupervisor::IsBoundController(WriterId writer) const {
  if (writer == 0) return false;
  for (int i = 0; i < n_controllers_; ++i) {
    if (controllers_[static_cast<std::size_t>(i)] == writer) return true;
  }
  return false;
}

void SafetySupervisor::BindController(WriterId writer) {
  if (writer == 0 || IsBoundController(writer) || n_controllers_ > params_.standby_controllers) {
    return;
  }
  controllers_[static_cast<std::size_t>(n_controllers_++)] = writer;
  if (controller_ == 0) controller_ = writer;
  Emit(SupervisorEvent::Kind::kBound, 0, writer, 0, 0);
}

void SafetySupervisor::OfferControllerStatus(WriterId writer, std::uint64_t state_seq, bool ok,
                                             std::int64_t k) {
  // Only a candidate while nothing is bound; statuses never drive the legs. A status without a
  // command (stale state or reference, a law fault) breaks the run like a missing answer.
  if (n_controllers_ > 0 || writer == 0 || !ok) return;
  const std::int64_t answered = AsState(state_seq);
  if (answered > k || answered < k - 1) return;
  controller_candidates_.Note(writer, answered, k);
}

bool SafetySupervisor::OfferCommand(WriterId writer, std::uint64_t state_seq,
                                    const Vector6d& leg_forces, std::int64_t k, double now) {
  // Writer 0: the node could not tell who wrote it (no longer matched): nobody's command.
  if (writer == 0) return RefuseCommand(Refusal::kForeignWriter, writer, state_seq);
  const bool bound_writer = IsBoundController(writer);
  if (!AllFinite(leg_forces)) {
    if (bound_writer) bad_command_ = true;  // a broken controller: the mode machine faults
    return RefuseCommand(Refusal::kNonFinite, writer, state_seq);
  }
  if (leg_forces.cwiseAbs().maxCoeff() > params_.leg_force_limit) {
    return RefuseCommand(Refusal::kOverLimit, writer, state_seq);
  }
  const std::int64_t answered = AsState(state_seq);
  if (answered > k) return RefuseCommand(Refusal::kFutureState, writer, state_seq);
  if (n_controllers_ > 0 && !bound_writer) {
    return RefuseCommand(Refusal::kForeignWriter, writer, state_seq);
  }
  if (answered < k) return RefuseCommand(Refusal::kLate, writer, state_seq);
  if (n_controllers_ == 0) {
    // Braked: a candidate for the next ENGAGE, never applied.
    if (!controller_candidates_.Note(writer, answered, k)) {
      return RefuseCommand(Refusal::kForeignWriter, writer, state_seq);
    }
    return false;
  }
  if (accepted_state_ == k) {
    // A hot standby's answer to the state another bound controller already answered (the
    // ownership moved between them this period): the first one stands.
    ++counters_.duplicate_answers;
    return false;
  }
  if (last_applied_ != 0 && writer != last_applied_) ++counters_.controller_handovers;
  last_applied_ = writer;
  controller_ = writer;
  accepted_state_ = k;
  accepted_forces_ = leg_forces;
  last_accept_time_ = clock_.Read(now);
  have_accepted_ = true;
  ++counters_.commands_accepted;
  return true;
}

void SafetySupervisor::OfferReference(WriterId writer, std::uint64_t state_seq,
                                      double platform_time, const PoseReference& r,
                                      std::int64_t k) {
  // Writer 0: the node could not tell who wrote it: nobody's reference.
  if (writer == 0) {
    RefuseReference(Refusal::kForeignWriter, writer, state_seq);
    return;
  }
  if (!std::isfinite(platform_time) || !AllFinite(r.pose) || !AllFinite(r.pose_dot) ||
      !AllFinite(r.pose_ddot)) {
    RefuseReference(Refusal::kNonFinite, writer, state_seq);
    return;
  }
  const std::int64_t step = AsState(state_seq);
  if (step > k + 1) {
    RefuseReference(Refusal::kFutureState, writer, state_seq);
    return;
  }
  if (cueing_ == 0 && RemoteInCharge()) {
    // Started engaged: the first cueing to answer is bound (ENGAGE binds otherwise).
    cueing_ = writer;
    Emit(SupervisorEvent::Kind::kBound, 0, writer, 1, static_cast<std::uint64_t>(n_controllers_));
  }
  if (cueing_ == 0) {
    if (!cueing_candidates_.Note(writer, step - 1, k)) {
      RefuseReference(Refusal::kForeignWriter, writer, state_seq);
    }
    return;
  }
  if (writer != cueing_) {
    RefuseReference(Refusal::kForeignWriter, writer, state_seq);
    return;
  }
  const std::size_t slot = static_cast<std::size_t>(step) % kRing;
  references_[slot] = r;
  reference_state_[slot] = step;
  reference_time_[slot] = platform_time;
  if (step > newest_reference_) newest_reference_ = step;
}

ModeRequest SafetySupervisor::FilterRequest(const SupervisorTick& in) {
  auto refuse = [&](SupervisorEvent::Kind kind, RequestRefusal why) {
    const std::uint64_t n = kind == SupervisorEvent::Kind::kEngageRefused
                                ? ++counters_.engage_refused
                                : ++counters_.reset_refused;
    Emit(kind, static_cast<std::uint8_t>(why), 0, static_cast<std::uint64_t>(in.k), n);
    return ModeRequest::kNone;
  };
  const PlatformMode m = mode_.mode;
  if (in.request == ModeRequest::kEngage) {
    if (m == PlatformMode::kEngaging || m == PlatformMode::kEngaged) return ModeRequest::kNone;
    if (stop_) return refuse(SupervisorEvent::Kind::kEngageRefused, RequestRefusal::kStopping);
    if (m != PlatformMode::kIdle) {
      return refuse(SupervisorEvent::Kind::kEngageRefused, RequestRefusal::kNotIdle);
    }
    std::array<WriterId, AnswerCandidates::kCapacity> controllers_found{}, cueings_found{};
    const int controllers =
        controller_candidates_.Qualified(params_.engage_answers, in.k, &controllers_found);
    const int cueings = cueing_candidates_.Qualified(params_.engage_answers, in.k, &cueings_found);
    if (controllers == 0) {
      return refuse(SupervisorEvent::Kind::kEngageRefused, RequestRefusal::kNoController);
    }
    if (controllers > 1 + params_.standby_controllers) {
      return refuse(SupervisorEvent::Kind::kEngageRefused, RequestRefusal::kSeveralControllers);
    }
    if (cueings == 0) {
      return refuse(SupervisorEvent::Kind::kEngageRefused, RequestRefusal::kNoCueing);
    }
    if (cueings > 1) {
      return refuse(SupervisorEvent::Kind::kEngageRefused, RequestRefusal::kSeveralCueings);
    }
    controller_ = 0;
    for (int i = 0; i < controllers; ++i)
      BindController(controllers_found[static_cast<std::size_t>(i)]);
    cueing_ = cueings_found[0];
    // Fewer controllers than configured is still an ENGAGE (the loop runs on the primary), but
    // without the redundancy the configuration promised: counted and reported with the binding.
    if (controllers < 1 + params_.standby_controllers) ++counters_.engaged_without_standby;
    Emit(SupervisorEvent::Kind::kBound, 0, cueing_, 1, static_cast<std::uint64_t>(controllers));
    controller_candidates_.Clear();
    cueing_candidates_.Clear();
    return ModeRequest::kEngage;
  }
  if (in.request == ModeRequest::kReset && !braked_) {
    return refuse(SupervisorEvent::Kind::kResetRefused, RequestRefusal::kNotBraked);
  }
  return in.request;
}

bool SafetySupervisor::RideThroughReference(const SupervisorTick& in, PoseReference* out) const {
  const std::size_t slot = static_cast<std::size_t>(in.k) % kRing;
  if (reference_state_[slot] == in.k) {
    *out = references_[slot];
    return true;
  }
  if (newest_reference_ < 0) return false;
  const std::size_t newest = static_cast<std::size_t>(newest_reference_) % kRing;
  const double dt = in.t - reference_time_[newest];
  if (!(std::abs(dt) <= params_.reference_max_age)) return false;
  *out = ExtrapolateReference(references_[newest], dt);
  return true;
}

Vector6d SafetySupervisor::LocalLaw(const SupervisorTick& in, const PoseReference& r, bool* ok) {
  const SmcInput law_in{in.pose, in.pose_dot, r.pose, r.pose_dot, r.pose_ddot};
  // The configured law; its state lives while the local law drives consecutive ticks.
  if (in.k != local_law_k_ + 1) local_law_state_.Reset();
  local_law_k_ = in.k;
  const SmcOutput law =
      CalcControlLaw(params_.local_law, law_in, params_.period, &local_law_state_);
  *ok = law.status == SmcStatus::kOk;
  return law.leg_forces;
}

SupervisorOutput SafetySupervisor::Tick(const SupervisorTick& in) {
  SupervisorOutput out;
  ModeInputs mi;
  mi.t = in.t;
  mi.request = FilterRequest(in);
  // A RESET of a drive fault: the drives first clear theirs, and the legs are at rest under the
  // brakes (the drives' brakes stop them over tens of ms); the mode machine gets the RESET
  // then, or it is refused after drive_reset_ticks. A more urgent request (E-STOP) cancels it.
  if (mi.request == ModeRequest::kReset && (mode_.faults & kFaultDrive) != 0) {
    drive_reset_pending_ = params_.drive_reset_ticks;
  } else if (mi.request == ModeRequest::kEStop) {
    drive_reset_pending_ = 0;
  }
  if (drive_reset_pending_ > 0) {
    mi.request = ModeRequest::kNone;
    out.acknowledge_drive_faults = true;
    const bool at_rest = in.pose_dot.cwiseAbs().maxCoeff() <= params_.modes.settle_velocity;
    if (in.drives_ok && at_rest) {
      mi.request = ModeRequest::kReset;
      drive_reset_pending_ = 0;
    } else if (--drive_reset_pending_ == 0) {
      Emit(SupervisorEvent::Kind::kResetRefused,
           static_cast<std::uint8_t>(RequestRefusal::kDrivesNotReady), 0,
           static_cast<std::uint64_t>(in.k), ++counters_.reset_refused);
    }
  }
  mi.sensing_ok = in.sensing_ok;
  mi.drives_ok = in.drives_ok;
  mi.command_received = HasCommandFor(in.k);
  const double now = clock_.Read(in.now);
  counters_.plant_stalls = clock_.stalls();
  counters_.last_plant_stall = clock_.last_stall();
  counters_.longest_plant_stall = clock_.longest_stall();
  mi.command_fresh = have_accepted_ && !in.command_timed_out &&
                     now - last_accept_time_ <= params_.command_deadline;
  mi.command_bad = bad_command_;
  mi.pose = in.pose;
  mi.pose_dot = in.pose_dot;
  mi.stop = stop_;
  bad_command_ = false;
  out.command_age = have_accepted_ ? now - last_accept_time_ : -1.0;

  const PlatformMode before = mode_.mode;
  const ModeOutputs mo = StepModeMachine(params_.modes, mi, &mode_);
  out.mode_changed = mo.changed;
  if (mode_.mode != before) {
    if (IsBrakedMode(mode_.mode) && (n_controllers_ > 0 || cueing_ != 0)) {
      Emit(SupervisorEvent::Kind::kUnbound, 0, controller_, 0, 0);
      controller_ = 0;
      last_applied_ = 0;
      n_controllers_ = 0;
      controllers_ = {};
      cueing_ = 0;
      reference_state_.fill(-1);
      newest_reference_ = -1;
    }
    // A new period of controller authority starts with no command in hand.
    if (mode_.mode == PlatformMode::kEngaging || IsBrakedMode(mode_.mode)) have_accepted_ = false;
  }

  Vector6d forces = Vector6d::Zero();
  bool brakes = false;
  switch (mo.source) {
    case ForceSource::kBrakes:
      brakes = true;
      out.source = AppliedSource::kBrakes;
      break;
    case ForceSource::kRemote:
      if (HasCommandFor(in.k)) {
        forces = accepted_forces_;
        out.source = AppliedSource::kController;
        out.controller = controller_;
      } else {
        PoseReference r;
        if (!RideThroughReference(in, &r)) r = StillReference(in.pose);
        bool ok = false;
        forces = LocalLaw(in, r, &ok);
        brakes = !ok;
        out.source = ok ? AppliedSource::kRideThrough : AppliedSource::kBrakes;
        if (ok) ++counters_.ride_through_ticks;
      }
      break;
    case ForceSource::kLocal: {
      bool ok = false;
      forces = LocalLaw(in, mo.local_reference, &ok);
      brakes = !ok;
      out.source = ok ? AppliedSource::kLocalLaw : AppliedSource::kBrakes;
      break;
    }
  }
  if (!brakes && !AllFinite(forces)) {
    ++counters_.nonfinite_forces;
    brakes = true;
    out.source = AppliedSource::kBrakes;
  }
  out.brakes = brakes;
  out.leg_forces =
      brakes ? Vector6d::Zero() : ClampLegForces(forces, params_.leg_force_limit, nullptr);
  braked_ = brakes;
  accepted_state_ = -1;  // a command answers one state only
  return out;
}

bool SafetySupervisor::Stopped() const { return stop_ && braked_ && !IsRemoteMode(mode_.mode); }

bool SafetySupervisor::RemoteInCharge() const {
  return mode_.mode == PlatformMode::kEngaging || mode_.mode == PlatformMode::kEngaged ||
         (mode_.mode == PlatformMode::kParking && !mode_.local_parking);
}

}  // namespace stewart
