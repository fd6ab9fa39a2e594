#pragma once

// The plant's safety supervisor: it owns every decision about which force reaches the drives.
// Pure and allocation-free: the plant node offers it every sample it took (with the writer's
// opaque 64-bit DDS instance handle) and the times it read; once per period it asks for the
// force. No DDS, no clock, no I/O. docs/safety.md lists the hazards and the rule that answers
// each:
//
//  1. Command acceptance. A command is applied only when it comes from the bound controller,
//     answers the state the plant published last (state_seq == k exactly: a command for an
//     older state, a far-future state_seq or a command replayed after a mode change is never
//     applied, and none of them changes what the plant accepts next), is finite and within the
//     force limit. Every refusal is counted by reason; a foreign writer also raises an event.
//  2. Binding. While braked, every writer answering the published states is a candidate
//     (controllers with commands, cueing with references). ENGAGE binds the one controller and
//     the one cueing that each answered the last `engage_answers` states in a row; none, or
//     more than one, and the ENGAGE is refused. With `standby_controllers` = N, up to 1 + N
//     controllers are bound (hot standby; controllers qualify by their commands or their
//     ControllerStatus answers), and a command from any of them is accepted, the first answer
//     to each state standing: DDS ownership chooses which one the plant hears. Back in IDLE
//     the binding is released. With modes.start_engaged the node binds the matched
//     controllers before the first state.
//  3. Ride-through. In a controller-driven mode without the bound controller's answer to state
//     k, the plant runs its own sliding-mode law (the controller's law, model and gains: the
//     switch is bumpless) on the bound cueing's reference for step k, or the newest one
//     extrapolated to t_k (ExtrapolateReference) when within reference_max_age, else holding
//     the sensed pose; counted. The command deadline (time since the last accepted command)
//     still faults. With own_stall_threshold > 0 that time is the plant's own (WatcherClock):
//     a gap between two ticks longer than the threshold is the plant's stall, not the
//     controller's silence, and counts as one period; counted (plant_stalls,
//     longest_plant_stall). Only for the simulated platform in real time, whose physics steps
//     per tick and so did not move in the gap; real drives went on holding their force through
//     it, so there every gap counts (own_stall_threshold 0, as in lockstep).
//  4. Interlocks. ENGAGE only from IDLE with both bound and no stop under way; RESET only while
//     the brakes hold; forward-kinematics failure or drive fault: brakes until RESET
//     (mode_machine.h). A RESET of a drive fault first asks the drives to clear
//     (acknowledge_drive_faults) and is taken once they have and the legs are at rest
//     (settle_velocity), refused after drive_reset_ticks; an E-STOP cancels it.
//  5. Controlled stop. RequestStop: a controller-driven mode parks on the local law, then the
//     brakes hold; Stopped() says when the plant may exit.
//  Always: a non-finite force never leaves (brakes instead), every force is clamped to the limit.

#include <array>
#include <cstdint>

#include "common/control/control_laws.h"
#include "common/plant/mode_machine.h"
#include "common/util/watcher_clock.h"

namespace stewart {

using WriterId = std::uint64_t;  // a writer's DDS instance handle; 0: none

// Why a sample was not used. Values are published (SafetyEvent.reason in idl/stewart.idl).
enum class Refusal : std::uint8_t {
  kForeignWriter = 0,  // not the bound writer (or, unbound, no room for another candidate)
  kFutureState = 1,    // answers a state the plant has not published
  kLate = 2,           // answers an older state (late: the plant rode through that tick)
  kNonFinite = 3,      // NaN or infinity in a force or reference field
  kOverLimit = 4,      // a force beyond the actuators' limit
  kCount = 5,
};
const char* ToString(Refusal refusal);

// The force the drives got over one period. Values match stewart::msg::ForceSourceKind.
enum class AppliedSource : std::uint8_t {
  kBrakes = 0,       // drives off, brakes on
  kController = 1,   // the bound controller's command for this state
  kLocalLaw = 2,     // the plant's own law parking the platform (fault, e-stop, stop)
  kRideThrough = 3,  // the plant's own law on the cueing's reference for one late answer
};
const char* ToString(AppliedSource source);

// Why an ENGAGE or RESET request was not taken. Values are published (SafetyEvent.reason).
enum class RequestRefusal : std::uint8_t {
  kNotIdle = 0,       // ENGAGE outside IDLE
  kNoController = 1,  // no controller answered engage_answers states in a row
  kSeveralControllers = 2,
  kNoCueing = 3,
  kSeveralCueings = 4,
  kStopping = 5,        // a controlled stop is under way
  kNotBraked = 6,       // RESET while the brakes do not hold
  kDrivesNotReady = 7,  // RESET of a drive fault: the drives did not clear (or the legs did not
                        // come to rest) within drive_reset_ticks
};
const char* ToString(RequestRefusal refusal);

struct SupervisorParams {
  ModeParams modes;
  double command_deadline = 0.02;    // s since the last accepted command -> fault
  double period = 0.001;             // s, the plant's tick (what a stall of its own is charged)
  double own_stall_threshold = 0.0;  // s: a longer gap between ticks is the plant's own stall;
                                     // 0: none is (every gap counts toward the deadline)
  double reference_max_age = 0.05;   // s of platform time a ride-through reference may be old
  double leg_force_limit = 5000.0;   // N, the actuators' limit
  int engage_answers = 50;           // consecutive answered states to be bound on ENGAGE
  int standby_controllers = 0;       // hot standbys ENGAGE may bind beside the primary (0..3)
  int drive_reset_ticks = 200;       // periods a RESET of a drive fault waits for the drives
  ControllerModel local_law;  // the plant's own law: the nominal model, the same law and gains
};

// Throws std::invalid_argument naming the bad value.
void ValidateSupervisorParams(const SupervisorParams& params);

// A writer answering the published states: how many in a row, up to which state.
struct AnswerRun {
  WriterId writer = 0;
  std::int64_t last_state = -1;
  int run = 0;
};

// The writers answering one stream (commands or references) while unbound. Fixed capacity; a
// writer that stops answering is replaced by a new one.
class AnswerCandidates {
 public:
  static constexpr int kCapacity = 4;
  // `writer` answered state `answered`, the plant's newest published state being `newest`.
  // False: no room (every slot holds a writer that answered within the last two states).
  bool Note(WriterId writer, std::int64_t answered, std::int64_t newest);
  // Writers that answered `n` states in a row up to `newest` or the state before it, into
  // *writers; returns how many.
  int Qualified(int n, std::int64_t newest, std::array<WriterId, kCapacity>* writers) const;
  void Clear() { runs_ = {}; }

 private:
  std::array<AnswerRun, kCapacity> runs_{};
};

// What happened, for the node to publish (SafetyEvent) and log. A small ring: the node drains
// it after every call; events beyond its capacity are counted, never block.
struct SupervisorEvent {
  enum class Kind : std::uint8_t {
    kCommandRefused = 0,
    kReferenceRefused = 1,
    kEngageRefused = 2,
    kResetRefused = 3,
    kBound = 4,    // writer: the controller (state_seq 0) or the cueing (state_seq 1, count: the
                   // controllers bound with it, fewer than 1 + standby_controllers when a
                   // standby did not qualify)
    kUnbound = 5,  // back in IDLE: the binding is released
  };
  Kind kind = Kind::kCommandRefused;
  std::uint8_t reason = 0;  // Refusal or RequestRefusal
  WriterId writer = 0;
  std::uint64_t state_seq = 0;  // the sample's state_seq (refusals)
  std::uint64_t count = 0;      // refusals of this kind and reason so far
};

struct SupervisorCounters {
  std::array<std::uint64_t, static_cast<int>(Refusal::kCount)> commands_refused{};
  std::array<std::uint64_t, static_cast<int>(Refusal::kCount)> references_refused{};
  std::uint64_t commands_accepted = 0;
  std::uint64_t engage_refused = 0;
  std::uint64_t reset_refused = 0;
  std::uint64_t ride_through_ticks = 0;
  std::uint64_t nonfinite_forces = 0;  // a law produced a non-finite force: brakes instead
  std::uint64_t events_dropped = 0;
  std::uint64_t engaged_without_standby = 0;  // ENGAGEs bound to fewer than 1 + standbys
  std::uint64_t duplicate_answers = 0;     // a second bound controller answered an answered state
  std::uint64_t controller_handovers = 0;  // the applied command came from another bound controller
  std::uint64_t plant_stalls = 0;          // gaps between ticks over own_stall_threshold
  double last_plant_stall = 0.0;           // s, the last of them
  double longest_plant_stall = 0.0;        // s, the longest of them
};

struct SupervisorTick {
  double t = 0.0;      // s, platform time of state k
  std::int64_t k = 0;  // the state published last: the one commands must answer
  double now = 0.0;    // s, the node's monotonic clock (command ages; never going back)
  ModeRequest request = ModeRequest::kNone;  // the highest-priority request this period
  bool sensing_ok = true;
  Vector6d pose = Vector6d::Zero();      // sensed P (m, rad)
  Vector6d pose_dot = Vector6d::Zero();  // sensed Ṗ
  bool command_timed_out = false;        // lockstep: no answer within lockstep_timeout
  bool drives_ok = true;                 // the drives answer and report no fault or STO
};

struct SupervisorOutput {
  AppliedSource source = AppliedSource::kBrakes;
  Vector6d leg_forces = Vector6d::Zero();  // N, finite, within the limit; zero on the brakes
  WriterId controller = 0;                 // kController: whose command was applied
  bool brakes = true;
  bool mode_changed = false;  // the mode or the fault bits changed
  double command_age = -1.0;  // s since the last accepted command at this tick, -1: none
  // A RESET of a drive fault is under way: the node asks the drives to clear their faults
  // (the control word's fault reset); the mode machine takes the RESET once they report clear.
  bool acknowledge_drive_faults = false;
};

class SafetySupervisor {
 public:
  explicit SafetySupervisor(const SupervisorParams& params);

  // A command taken from DDS, received at `now` (s, monotonic), for the plant's newest
  // published state k. Returns true when it is accepted for state k.
  bool OfferCommand(WriterId writer, std::uint64_t state_seq, const Vector6d& leg_forces,
                    std::int64_t k, double now);
  // A reference taken from DDS (the cueing answers state k with step k + 1's).
  void OfferReference(WriterId writer, std::uint64_t state_seq, double platform_time,
                      const PoseReference& reference, std::int64_t k);
  // A controller's status for a published state (ControllerStatus.state_seq): a candidate for
  // the next ENGAGE like a command is. With hot standbys the plant's command reader delivers
  // only the owner's commands (OWNERSHIP EXCLUSIVE); the standbys qualify by their statuses.
  // ok: the status says the controller commanded that state (ControllerStatus.status == 0).
  void OfferControllerStatus(WriterId writer, std::uint64_t state_seq, bool ok, std::int64_t k);
  // With modes.start_engaged: a controller the node found matched before the first state (the
  // primary and up to standby_controllers more; the rest are ignored).
  void BindController(WriterId writer);
  bool IsBoundController(WriterId writer) const;

  // One period from state k: the force for the drives.
  SupervisorOutput Tick(const SupervisorTick& in);

  // A controlled stop: from now on the platform parks on the local law and stays braked.
  void RequestStop() { stop_ = true; }
  // Stop requested, and the brakes hold in a mode that will not move again by itself.
  bool Stopped() const;

  // True when the bound controller's answer to state k has been accepted.
  bool HasCommandFor(std::int64_t k) const { return accepted_state_ == k; }
  bool RemoteInCharge() const;
  const ModeMachineState& mode() const { return mode_; }
  WriterId bound_controller() const { return controller_; }
  WriterId bound_cueing() const { return cueing_; }
  const SupervisorCounters& counters() const { return counters_; }

  // Events since the last call (at most kEventCapacity; the rest are counted as dropped).
  static constexpr int kEventCapacity = 32;
  int events() const { return event_count_; }
  const SupervisorEvent& event(int i) const { return events_[static_cast<std::size_t>(i)]; }
  void ClearEvents() { event_count_ = 0; }

 private:
  void Emit(SupervisorEvent::Kind kind, std::uint8_t reason, WriterId writer,
            std::uint64_t state_seq, std::uint64_t count);
  bool RefuseCommand(Refusal why, WriterId writer, std::uint64_t state_seq);
  void RefuseReference(Refusal why, WriterId writer, std::uint64_t state_seq);
  ModeRequest FilterRequest(const SupervisorTick& in);
  // The reference for state in.k, else the newest extrapolated to in.t if at most
  // reference_max_age away; false when there is none.
  bool RideThroughReference(const SupervisorTick& in, PoseReference* out) const;
  Vector6d LocalLaw(const SupervisorTick& in, const PoseReference& reference, bool* ok);

  SupervisorParams params_;
  ModeMachineState mode_;
  bool stop_ = false;
  bool braked_ = true;  // the brakes held over the last period
  // The bound controllers (the primary and its hot standbys); controller_ is the one whose
  // command was applied last (ownership moves between them, the binding does not).
  std::array<WriterId, AnswerCandidates::kCapacity> controllers_{};
  int n_controllers_ = 0;
  WriterId controller_ = 0;
  WriterId last_applied_ = 0;  // the controller whose command was accepted last (hand-overs)
  WriterId cueing_ = 0;
  AnswerCandidates controller_candidates_;
  AnswerCandidates cueing_candidates_;
  // The accepted command for state accepted_state_ (-1: none).
  std::int64_t accepted_state_ = -1;
  Vector6d accepted_forces_ = Vector6d::Zero();
  WatcherClock clock_;             // the plant's own time (command ages), from the ticks' now
  double last_accept_time_ = 0.0;  // on clock_
  bool have_accepted_ = false;
  bool bad_command_ = false;  // the bound controller sent a non-finite force
  // The bound cueing's references by state_seq % kRing.
  static constexpr std::size_t kRing = 4;
  std::array<PoseReference, kRing> references_{};
  std::array<std::int64_t, kRing> reference_state_{-1, -1, -1, -1};
  std::array<double, kRing> reference_time_{};
  std::int64_t newest_reference_ = -1;
  int drive_reset_pending_ = 0;  // periods left for the drives to clear after a RESET
  SupervisorCounters counters_;
  ControlLawState local_law_state_;  // the local law's state (integral, twisting, adaptive)
  std::int64_t local_law_k_ = -2;    // the tick it drove last
  std::array<SupervisorEvent, kEventCapacity> events_{};
  int event_count_ = 0;
};

}  // namespace stewart
