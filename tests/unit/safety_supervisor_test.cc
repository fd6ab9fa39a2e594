#include "common/plant/safety_supervisor.h"
#include "common/plant/event_throttle.h"
#include "common/plant/stop_sequence.h"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "common/control/sliding_mode_controller.h"
#include "common/geometry/platform_geometry.h"
#include "common/plant/platform_plant.h"
#include "common/trajectory/reference.h"

namespace stewart {
namespace {

constexpr WriterId kController = 101, kCueing = 202, kRogue = 666, kSecondController = 303;
constexpr double kDt = 0.001;

SupervisorParams Params(bool start_engaged = false) {
  SupervisorParams p;
  p.local_law.geometry = MakeSixThreeGeometry(SixThreeLayout{});
  p.modes.park_pose = p.local_law.geometry.neutral_pose;
  p.modes.park_pose[kZ] -= 0.15;
  p.modes.start_engaged = start_engaged;
  p.modes.engage_duration = 0.5;
  p.modes.park_duration = 0.5;
  p.modes.fallback_duration = 0.5;
  p.modes.startup_timeout = 0.5;
  p.command_deadline = 0.02;
  p.engage_answers = 50;
  return p;
}

Vector6d Forces(double f) { return Vector6d::Constant(f); }

// A platform that stays where the supervisor's pose says (the law's forces are not simulated:
// these tests are about which force is chosen, not the physics).
class Harness {
 public:
  explicit Harness(SupervisorParams p) : params_(p), sup_(p) {
    pose_ = p.modes.start_engaged ? p.local_law.geometry.neutral_pose : p.modes.park_pose;
  }

  // One period: the controller (if alive) and the cueing answer state k, then the tick.
  SupervisorOutput Step(ModeRequest request = ModeRequest::kNone, bool controller = true,
                        bool cueing = true, double force = 100.0) {
    if (cueing) {
      PoseReference r;
      r.pose = pose_;
      sup_.OfferReference(kCueing, static_cast<std::uint64_t>(k_ + 1),
                          static_cast<double>(k_ + 1) * kDt, r, k_);
    }
    if (controller) {
      accepted_ =
          sup_.OfferCommand(kController, static_cast<std::uint64_t>(k_), Forces(force), k_, now());
    }
    return Tick(request);
  }

  SupervisorOutput Tick(ModeRequest request = ModeRequest::kNone, bool sensing_ok = true) {
    SupervisorTick in;
    in.t = static_cast<double>(k_) * kDt;
    in.k = k_;
    in.now = now();
    in.request = request;
    in.sensing_ok = sensing_ok;
    in.drives_ok = drives_ok_;
    in.pose = pose_;
    in.pose_dot = pose_dot_;
    const SupervisorOutput out = sup_.Tick(in);
    EXPECT_TRUE(out.leg_forces.allFinite());
    EXPECT_LE(out.leg_forces.cwiseAbs().maxCoeff(), params_.leg_force_limit);
    if (out.brakes) {
      EXPECT_EQ(out.leg_forces, Vector6d::Zero());
    }
    events_.clear();
    for (int i = 0; i < sup_.events(); ++i) events_.push_back(sup_.event(i));
    sup_.ClearEvents();
    ++k_;
    return out;
  }

  // Runs braked until the controller and cueing have answered enough states, then engages.
  void Engage() {
    for (int i = 0; i < params_.engage_answers + 1; ++i) Step();
    Step(ModeRequest::kEngage);
    ASSERT_EQ(sup_.mode().mode, PlatformMode::kEngaging);
  }

  // A controller's ControllerStatus for state k (ok: it commanded that state).
  void Status(WriterId writer, bool ok = true) {
    sup_.OfferControllerStatus(writer, static_cast<std::uint64_t>(k_), ok, k_);
  }

  double now() const { return static_cast<double>(k_) * kDt + stalled_; }
  // The plant's loop does not run for `seconds` before the next period (its own stall).
  void Stall(double seconds) { stalled_ += seconds; }
  SafetySupervisor& sup() { return sup_; }
  std::int64_t k() const { return k_; }
  Vector6d& pose() { return pose_; }
  Vector6d& pose_dot() { return pose_dot_; }  // sensed; zero (at rest) unless set
  bool accepted() const { return accepted_; }
  bool& drives_ok() { return drives_ok_; }
  // The events of the last tick.
  const std::vector<SupervisorEvent>& events() const { return events_; }

 private:
  SupervisorParams params_;
  SafetySupervisor sup_;
  std::int64_t k_ = 0;
  Vector6d pose_;
  Vector6d pose_dot_ = Vector6d::Zero();
  bool accepted_ = false;
  bool drives_ok_ = true;
  double stalled_ = 0.0;  // s of the plant's own stalls so far
  std::vector<SupervisorEvent> events_;
};

std::uint64_t Refused(const SafetySupervisor& s, Refusal r) {
  return s.counters().commands_refused[static_cast<std::size_t>(r)];
}

TEST(SafetySupervisorTest, EngageBindsTheControllerThatAnsweredAndAppliesOnlyItsAnswers) {
  Harness h(Params());
  h.Engage();
  EXPECT_EQ(h.sup().bound_controller(), kController);
  EXPECT_EQ(h.sup().bound_cueing(), kCueing);
  const SupervisorOutput out = h.Step();
  EXPECT_TRUE(h.accepted());
  EXPECT_EQ(out.source, AppliedSource::kController);
  EXPECT_EQ(out.leg_forces, Forces(100.0));
}

TEST(SafetySupervisorTest, EngageWithoutAControllerIsRefusedAndTheBrakesStayOn) {
  Harness h(Params());
  for (int i = 0; i < 100; ++i) h.Step(ModeRequest::kNone, /*controller=*/false);
  const SupervisorOutput out = h.Step(ModeRequest::kEngage, /*controller=*/false);
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kIdle);
  EXPECT_EQ(out.source, AppliedSource::kBrakes);
  EXPECT_EQ(h.sup().counters().engage_refused, 1u);
  // Too few answers in a row is no better.
  for (int i = 0; i < 10; ++i) h.Step();
  h.Step(ModeRequest::kEngage);
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kIdle);
  // Nor a controller without a cueing.
  Harness c(Params());
  for (int i = 0; i < 100; ++i) c.Step(ModeRequest::kNone, true, /*cueing=*/false);
  c.Step(ModeRequest::kEngage, true, false);
  EXPECT_EQ(c.sup().mode().mode, PlatformMode::kIdle);
}

TEST(SafetySupervisorTest, TwoControllersAnsweringMeansNoEngage) {
  Harness h(Params());
  for (int i = 0; i < 60; ++i) {
    h.sup().OfferCommand(kSecondController, static_cast<std::uint64_t>(h.k()), Forces(1.0), h.k(),
                         h.now());
    h.Step();
  }
  h.Step(ModeRequest::kEngage);
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kIdle);
  EXPECT_EQ(h.sup().counters().engage_refused, 1u);
}

TEST(SafetySupervisorTest, AForeignWriterIsRefusedCountedAndNeverBlocksTheController) {
  Harness h(Params());
  h.Engage();
  for (int i = 0; i < 200; ++i) {
    // The rogue answers the right state first, with huge forces, then something else.
    EXPECT_FALSE(h.sup().OfferCommand(kRogue, static_cast<std::uint64_t>(h.k()), Forces(4000.0),
                                      h.k(), h.now()));
    const SupervisorOutput out = h.Step();
    ASSERT_EQ(out.source, AppliedSource::kController);
    ASSERT_EQ(out.leg_forces, Forces(100.0));
  }
  EXPECT_EQ(Refused(h.sup(), Refusal::kForeignWriter), 200u);
  EXPECT_EQ(h.sup().mode().faults, 0u);
}

TEST(SafetySupervisorTest, FarFutureStateSeqIsRefusedAndChangesNothingAfterIt) {
  Harness h(Params());
  h.Engage();
  const std::uint64_t far = std::uint64_t{1} << 63;
  EXPECT_FALSE(h.sup().OfferCommand(kController, far, Forces(7.0), h.k(), h.now()));
  EXPECT_FALSE(h.sup().OfferCommand(kRogue, std::numeric_limits<std::uint64_t>::max(), Forces(7.0),
                                    h.k(), h.now()));
  for (int i = 0; i < 100; ++i) {
    const SupervisorOutput out = h.Step();
    ASSERT_EQ(out.source, AppliedSource::kController) << i;
  }
  EXPECT_EQ(Refused(h.sup(), Refusal::kFutureState), 2u);
  EXPECT_EQ(h.sup().mode().faults, 0u);
}

TEST(SafetySupervisorTest, NonFiniteAndOverLimitCommandsNeverReachTheDrives) {
  Harness h(Params());
  h.Engage();
  // Over the limit: refused, the plant rides through on its own law.
  Vector6d big = Forces(100.0);
  big[3] = 5000.1;
  EXPECT_FALSE(
      h.sup().OfferCommand(kController, static_cast<std::uint64_t>(h.k()), big, h.k(), h.now()));
  SupervisorOutput out = h.Tick();
  EXPECT_EQ(out.source, AppliedSource::kRideThrough);
  EXPECT_EQ(Refused(h.sup(), Refusal::kOverLimit), 1u);
  // A rogue's NaN is refused; the bound controller's NaN faults it (a broken controller).
  Vector6d nan = Forces(1.0);
  nan[0] = std::nan("");
  h.sup().OfferCommand(kRogue, static_cast<std::uint64_t>(h.k()), nan, h.k(), h.now());
  out = h.Step();
  EXPECT_EQ(h.sup().mode().faults, 0u);
  h.sup().OfferCommand(kController, static_cast<std::uint64_t>(h.k()), nan, h.k(), h.now());
  out = h.Tick();
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kFault);
  EXPECT_TRUE(h.sup().mode().faults & kFaultBadCommand);
  EXPECT_EQ(out.source, AppliedSource::kLocalLaw);
}

TEST(SafetySupervisorTest, ALateAnswerRidesThroughOnTheLocalLawAndTheDeadlineStillFaults) {
  Harness h(Params());
  h.Engage();
  for (int i = 0; i < 10; ++i) h.Step();
  // Controller silent: ride-through each tick until the 20 ms deadline, then the fault.
  int ride = 0;
  for (int i = 0; i < 30 && h.sup().mode().mode != PlatformMode::kFault; ++i) {
    const SupervisorOutput out = h.Step(ModeRequest::kNone, /*controller=*/false);
    if (h.sup().mode().mode != PlatformMode::kFault) {
      ASSERT_EQ(out.source, AppliedSource::kRideThrough);
      ++ride;
    }
  }
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kFault);
  EXPECT_TRUE(h.sup().mode().faults & kFaultCommandTimeout);
  EXPECT_GE(ride, 19);
  EXPECT_LE(ride, 21);
  // (+1: the ENGAGE tick itself, where the answer was offered before the binding.)
  EXPECT_EQ(h.sup().counters().ride_through_ticks, static_cast<std::uint64_t>(ride) + 1);
  // The answer to an older state that arrives late is counted, not applied.
  EXPECT_FALSE(h.sup().OfferCommand(kController, static_cast<std::uint64_t>(h.k() - 3), Forces(1.0),
                                    h.k(), h.now()));
  EXPECT_EQ(Refused(h.sup(), Refusal::kLate), 1u);
}

// Must show: a stall of the plant's own loop (longer than own_stall_threshold; the plant was
// descheduled, the machine paused) is not charged to the controller: the first tick after it
// rides through if the answer is not there yet, the controller's next answer is applied, no
// fault; the stall is counted. A controller that then stays silent still faults at the
// deadline of the plant's own running time.
TEST(SafetySupervisorTest, APlantStallIsNotChargedToTheControllerButASilenceStillFaults) {
  SupervisorParams p = Params();
  p.own_stall_threshold = 0.01;  // as the real-time simulated platform's: min(deadline / 2, 10 dt)
  Harness h(p);
  h.Engage();
  for (int i = 0; i < 600; ++i) h.Step();
  ASSERT_EQ(h.sup().mode().mode, PlatformMode::kEngaged);
  h.Stall(1.5);  // the whole machine paused: the answer to this state comes a tick late
  EXPECT_EQ(h.Step(ModeRequest::kNone, /*controller=*/false).source, AppliedSource::kRideThrough);
  EXPECT_EQ(h.Step().source, AppliedSource::kController);
  h.Stall(0.3);  // the plant alone: the answer was waiting
  EXPECT_EQ(h.Step().source, AppliedSource::kController);
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kEngaged);
  EXPECT_EQ(h.sup().counters().plant_stalls, 2u);
  EXPECT_NEAR(h.sup().counters().longest_plant_stall, 1.501, 1e-9);
  // A stall inside a silence: 5 silent ticks, a stall, then silent on; the fault comes once
  // the silent ticks' own time passes the deadline (20 ms), the stall counting one period.
  int silent = 0;
  for (; silent < 100 && h.sup().mode().mode != PlatformMode::kFault; ++silent) {
    if (silent == 5) h.Stall(0.5);
    h.Step(ModeRequest::kNone, /*controller=*/false);
  }
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kFault);
  EXPECT_TRUE(h.sup().mode().faults & kFaultCommandTimeout);
  EXPECT_GE(silent, 20);
  EXPECT_LE(silent, 22);
}

// Property: over random, jittery, hostile tick times (periods of 0.2-3 dt, stalls of the plant
// up to 2 s, several in a row, each with the controller's answer arriving a tick late as when
// the whole machine paused), a controller that answers is never faulted, and one that goes
// silent at a random tick always is, within deadline / min(charged gap) + 1 ticks of its last
// answer however the ticks are spaced; never a non-finite or over-limit force (the harness).
TEST(SafetySupervisorTest, RandomTickTimesNeverFaultALiveControllerAndAlwaysFaultADeadOne) {
  std::mt19937_64 rng(1218);
  for (int trial = 0; trial < 60; ++trial) {
    SupervisorParams p = Params();
    p.own_stall_threshold = 0.01;
    Harness h(p);
    h.Engage();
    for (int i = 0; i < 600; ++i) h.Step();
    ASSERT_EQ(h.sup().mode().mode, PlatformMode::kEngaged);
    const int dies_at = static_cast<int>(rng() % 400);
    double min_charged = kDt;  // the least time one silent tick added to the command's age
    int silent = -1;
    std::uint64_t stalls = 0;
    for (int i = 0; i < 2000 && h.sup().mode().mode != PlatformMode::kFault; ++i) {
      // The harness steps dt per tick; the extra (or less, down to 0.2 dt) is a stall.
      double gap = kDt;
      const auto kind = rng() % 10;
      if (kind < 6) {
        gap = kDt * std::uniform_real_distribution<double>(0.2, 3.0)(rng);
      } else if (kind == 9) {
        gap = std::uniform_real_distribution<double>(0.0, 2.0)(rng);
      }
      h.Stall(gap - kDt);
      const bool stall = gap > p.own_stall_threshold;
      stalls += stall ? 1 : 0;
      const bool alive = i < dies_at;
      if (!alive) {
        ++silent;
        min_charged = std::min(min_charged, stall ? kDt : gap);
      }
      h.Step(ModeRequest::kNone, alive && !stall);  // after a stall the answer comes a tick late
      if (alive) {
        ASSERT_EQ(h.sup().mode().mode, PlatformMode::kEngaged)
            << "trial " << trial << " tick " << i << " gap " << gap;
      }
    }
    ASSERT_EQ(h.sup().mode().mode, PlatformMode::kFault) << "trial " << trial;
    EXPECT_TRUE(h.sup().mode().faults & kFaultCommandTimeout);
    EXPECT_LE(silent, static_cast<int>(std::ceil(p.command_deadline / min_charged)) + 1)
        << "trial " << trial;
    EXPECT_EQ(h.sup().counters().plant_stalls, stalls);
  }
}

// Must show: where the plant's stalls are not excused (real drives, lockstep:
// own_stall_threshold 0), a stall past the deadline with the answer a tick late faults.
TEST(SafetySupervisorTest, WithoutTheExcuseAStallPastTheDeadlineFaults) {
  Harness h(Params());  // own_stall_threshold 0
  h.Engage();
  for (int i = 0; i < 600; ++i) h.Step();
  h.Stall(0.05);
  h.Step(ModeRequest::kNone, /*controller=*/false);
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kFault);
  EXPECT_TRUE(h.sup().mode().faults & kFaultCommandTimeout);
  EXPECT_EQ(h.sup().counters().plant_stalls, 0u);
}

// Controller and cueing both late: the ride-through runs the local law on the newest
// reference carried on to each tick's time (constant acceleration), exactly.
TEST(SafetySupervisorTest, RideThroughExtrapolatesTheNewestReference) {
  const SupervisorParams p = Params();
  Harness h(p);
  h.Engage();
  for (int i = 0; i < 10; ++i) h.Step();
  const std::int64_t k0 = h.k();
  PoseReference r;
  r.pose = h.pose();
  r.pose_dot << 0.1, 0.0, 0.05, 0.0, 0.0, 0.02;
  r.pose_ddot << 0.0, 0.0, 0.5, 0.0, 0.2, 0.0;
  h.sup().OfferReference(kCueing, static_cast<std::uint64_t>(k0), static_cast<double>(k0) * kDt, r,
                         k0);
  for (int i = 0; i < 6; ++i) {
    const PoseReference want = ExtrapolateReference(r, static_cast<double>(i) * kDt);
    const SmcOutput law = CalcSlidingModeControl(
        p.local_law,
        SmcInput{h.pose(), Vector6d::Zero(), want.pose, want.pose_dot, want.pose_ddot});
    const SupervisorOutput out = h.Tick();
    ASSERT_EQ(out.source, AppliedSource::kRideThrough) << i;
    const Vector6d expected = ClampLegForces(law.leg_forces, p.leg_force_limit, nullptr);
    for (int leg = 0; leg < 6; ++leg) EXPECT_DOUBLE_EQ(out.leg_forces[leg], expected[leg]) << i;
  }
}

TEST(ExtrapolateReferenceTest, ConstantAccelerationExactlyAndBackwards) {
  PoseReference r;
  r.pose << 0.1, -0.2, 1.0, 0.01, 0.02, -0.03;
  r.pose_dot << 0.5, 0.0, -0.1, 0.2, 0.0, 0.1;
  r.pose_ddot << 1.0, -2.0, 0.0, 0.0, 3.0, 0.0;
  const PoseReference f = ExtrapolateReference(r, 0.02);
  EXPECT_NEAR(f.pose[0], 0.1 + 0.5 * 0.02 + 0.5 * 1.0 * 0.0004, 1e-15);
  EXPECT_NEAR(f.pose_dot[4], 3.0 * 0.02, 1e-15);
  const PoseReference back = ExtrapolateReference(f, -0.02);
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(back.pose[i], r.pose[i], 1e-15);
    EXPECT_NEAR(back.pose_dot[i], r.pose_dot[i], 1e-15);
  }
}

// RESET then ENGAGE with the controller dead: the old command is never applied (it answers an
// old state), and ENGAGE waits for a controller that answers again.
TEST(SafetySupervisorTest, AStaleCommandIsNeverAppliedAfterResetAndEngageWaitsForAController) {
  Harness h(Params());
  h.Engage();
  for (int i = 0; i < 100; ++i) h.Step();
  const std::int64_t last_answered = h.k() - 1;
  // The controller dies: fault, park on the local law, brakes.
  for (int i = 0; i < 2000; ++i) h.Step(ModeRequest::kNone, false);
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kFault);
  // Parked at the park pose (the harness's platform does not move on its own: put it there).
  h.pose() = Params().modes.park_pose;
  for (int i = 0; i < 10; ++i) h.Step(ModeRequest::kNone, false);
  h.Step(ModeRequest::kReset, false);
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kIdle);
  // The dead controller's last command, replayed: refused.
  EXPECT_FALSE(h.sup().OfferCommand(kController, static_cast<std::uint64_t>(last_answered),
                                    Forces(3000.0), h.k(), h.now()));
  SupervisorOutput out = h.Step(ModeRequest::kEngage, false);
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kIdle);
  EXPECT_EQ(out.source, AppliedSource::kBrakes);
  // A new controller answers 50 states in a row: now ENGAGE binds it.
  for (int i = 0; i < 55; ++i) {
    h.sup().OfferCommand(kSecondController, static_cast<std::uint64_t>(h.k()), Forces(5.0), h.k(),
                         h.now());
    h.Step(ModeRequest::kNone, false);
  }
  h.sup().OfferCommand(kSecondController, static_cast<std::uint64_t>(h.k()), Forces(5.0), h.k(),
                       h.now());
  h.Step(ModeRequest::kEngage, false);
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kEngaging);
  EXPECT_EQ(h.sup().bound_controller(), kSecondController);
}

TEST(SafetySupervisorTest, ResetIsRefusedUnlessTheBrakesHold) {
  Harness h(Params());
  h.Engage();
  h.Step(ModeRequest::kReset);  // engaged: not braked
  EXPECT_EQ(h.sup().counters().reset_refused, 1u);
  h.Step(ModeRequest::kEStop);
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kEStop);
  h.Step(ModeRequest::kReset);  // still parking on the local law
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kEStop);
  EXPECT_EQ(h.sup().counters().reset_refused, 2u);
}

// Hot standby: with standby_controllers = 1 a primary (qualified by its commands) and a
// standby (by its statuses: DDS ownership hides its commands) are both bound on ENGAGE; when
// the primary falls silent the standby's commands are applied from the first state it
// answers, the hand-over counted and the applied controller named; a third writer is still
// foreign; the first answer to a state stands.
TEST(SafetySupervisorTest, HotStandbyIsBoundByItsStatusesAndTakesOverWhenThePrimaryStops) {
  SupervisorParams p = Params();
  p.standby_controllers = 1;
  Harness h(p);
  for (int i = 0; i < 60; ++i) {
    h.Status(kSecondController);
    h.Step();
  }
  h.Status(kSecondController);
  h.Step(ModeRequest::kEngage);
  ASSERT_EQ(h.sup().mode().mode, PlatformMode::kEngaging);
  EXPECT_TRUE(h.sup().IsBoundController(kController));
  EXPECT_TRUE(h.sup().IsBoundController(kSecondController));
  SupervisorOutput out = h.Step();
  EXPECT_EQ(out.source, AppliedSource::kController);
  EXPECT_EQ(out.controller, kController);
  // The primary stops; the standby now owns the topic and answers.
  for (int i = 0; i < 20; ++i) {
    EXPECT_TRUE(h.sup().OfferCommand(kSecondController, static_cast<std::uint64_t>(h.k()),
                                     Forces(222.0), h.k(), h.now()));
    out = h.Step(ModeRequest::kNone, /*controller=*/false);
    ASSERT_EQ(out.source, AppliedSource::kController) << i;
    ASSERT_EQ(out.controller, kSecondController) << i;
    ASSERT_EQ(out.leg_forces, Forces(222.0));
  }
  EXPECT_EQ(h.sup().counters().controller_handovers, 1u);
  EXPECT_EQ(h.sup().counters().engaged_without_standby, 0u);
  EXPECT_EQ(h.sup().mode().faults, 0u);
  // Both answer one state: the first stands, the second is neither applied nor refused.
  EXPECT_TRUE(h.sup().OfferCommand(kSecondController, static_cast<std::uint64_t>(h.k()),
                                   Forces(222.0), h.k(), h.now()));
  EXPECT_FALSE(h.sup().OfferCommand(kController, static_cast<std::uint64_t>(h.k()), Forces(999.0),
                                    h.k(), h.now()));
  out = h.Tick();
  EXPECT_EQ(out.leg_forces, Forces(222.0));
  EXPECT_EQ(h.sup().counters().duplicate_answers, 1u);
  // A writer that was not bound is foreign, standby or not.
  EXPECT_FALSE(
      h.sup().OfferCommand(kRogue, static_cast<std::uint64_t>(h.k()), Forces(1.0), h.k(), h.now()));
  EXPECT_EQ(Refused(h.sup(), Refusal::kForeignWriter), 1u);
  // Nor is a sample whose writer the node could not identify (id 0).
  EXPECT_FALSE(
      h.sup().OfferCommand(0, static_cast<std::uint64_t>(h.k()), Forces(1.0), h.k(), h.now()));
  EXPECT_EQ(Refused(h.sup(), Refusal::kForeignWriter), 2u);
}

// A standby whose statuses say it commanded nothing (stale state, law fault) never qualifies.
TEST(SafetySupervisorTest, AStandbyThatCommandsNothingDoesNotQualify) {
  SupervisorParams p = Params();
  p.standby_controllers = 1;
  Harness h(p);
  for (int i = 0; i < 60; ++i) {
    h.Status(kSecondController, /*ok=*/false);
    h.Step();
  }
  h.Step(ModeRequest::kEngage);
  ASSERT_EQ(h.sup().mode().mode, PlatformMode::kEngaging);
  EXPECT_TRUE(h.sup().IsBoundController(kController));
  EXPECT_FALSE(h.sup().IsBoundController(kSecondController));
  EXPECT_EQ(h.sup().counters().engaged_without_standby, 1u);  // counted, the node warns
}

// Three qualified controllers with one standby allowed: the ENGAGE is refused (a rogue among
// them cannot be told apart without DDS Security).
TEST(SafetySupervisorTest, MoreControllersThanStandbysAllowedMeansNoEngage) {
  SupervisorParams p = Params();
  p.standby_controllers = 1;
  Harness h(p);
  for (int i = 0; i < 60; ++i) {
    h.Status(kSecondController);
    h.Status(kRogue);
    h.Step();
  }
  h.Step(ModeRequest::kEngage);
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kIdle);
  EXPECT_EQ(h.sup().counters().engage_refused, 1u);
}

// After a forward-kinematics failure (even one tick) the brakes hold, never the local law; a
// reset once sensing is back parks on the local law, then IDLE: no restart needed.
TEST(SafetySupervisorTest, ForwardKinematicsFaultHoldsTheBrakesAndResetRecovers) {
  Harness h(Params());
  h.Engage();
  for (int i = 0; i < 10; ++i) h.Step();
  SupervisorOutput out = h.Tick(ModeRequest::kNone, /*sensing_ok=*/false);
  EXPECT_EQ(out.source, AppliedSource::kBrakes);
  for (int i = 0; i < 3000; ++i) {
    out = h.Step();
    ASSERT_EQ(out.source, AppliedSource::kBrakes) << i;
    ASSERT_EQ(out.leg_forces, Vector6d::Zero());
  }
  h.Step(ModeRequest::kReset);
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kParking);
  out = h.Step();
  EXPECT_EQ(out.source, AppliedSource::kLocalLaw);
  h.pose() = Params().modes.park_pose;
  for (int i = 0; i < 600; ++i) h.Step();
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kIdle);
  EXPECT_EQ(h.sup().mode().faults, 0u);
}

// A stop request (signal, end of run) parks on the local law whatever the controller does, then
// the brakes hold and Stopped() tells the node it may exit.
TEST(SafetySupervisorTest, StopParksOnTheLocalLawThenBrakes) {
  Harness h(Params());
  h.Engage();
  for (int i = 0; i < 600; ++i) h.Step();
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kEngaged);
  h.sup().RequestStop();
  EXPECT_FALSE(h.sup().Stopped());
  SupervisorOutput out = h.Step();
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kParking);
  EXPECT_EQ(out.source, AppliedSource::kLocalLaw);                  // not the controller's command
  for (int i = 0; i < 100; ++i) h.Step(ModeRequest::kNone, false);  // controller gone: no fault
  EXPECT_EQ(h.sup().mode().faults, 0u);
  h.pose() = Params().modes.park_pose;
  for (int i = 0; i < 500 && !h.sup().Stopped(); ++i) h.Step(ModeRequest::kNone, false);
  EXPECT_TRUE(h.sup().Stopped());
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kIdle);
  h.Step(ModeRequest::kEngage);
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kIdle) << "no engage while stopping";
}

TEST(SafetySupervisorTest, StartedEngagedBindsTheControllerItWasGiven) {
  Harness h(Params(/*start_engaged=*/true));
  h.sup().BindController(kController);
  EXPECT_FALSE(
      h.sup().OfferCommand(kRogue, 0, Forces(1.0), 0, 0.0));  // first come is not first served
  const SupervisorOutput out = h.Step();
  EXPECT_EQ(out.source, AppliedSource::kController);
  EXPECT_EQ(h.sup().bound_cueing(), kCueing);
}

// Property: random, hostile command and reference streams from the controller, a second
// controller and a rogue, with a random mode-request stream. On every tick: the force is finite
// and within the limit, zero on the brakes; a controller force is applied only if it is exactly
// the bound controller's answer to this state; nothing the rogue sends is ever applied.
TEST(SafetySupervisorTest, RandomHostileStreamsNeverApplyAForceTheyShouldNot) {
  std::mt19937 rng(1215);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int run = 0; run < 20; ++run) {
    Harness h(Params(run % 2 == 1));
    if (run % 2 == 1) h.sup().BindController(kController);
    for (int i = 0; i < 3000; ++i) {
      const std::int64_t k = h.k();
      auto seq = [&]() -> std::uint64_t {
        const double r = u(rng);
        if (r < 0.6) return static_cast<std::uint64_t>(k);
        if (r < 0.7) return static_cast<std::uint64_t>(std::max<std::int64_t>(0, k - 1));
        if (r < 0.8) return static_cast<std::uint64_t>(k + 1);
        if (r < 0.9) return std::uint64_t{1} << 63;
        return static_cast<std::uint64_t>(u(rng) * 1e6);
      };
      auto force = [&]() -> Vector6d {
        const double r = u(rng);
        Vector6d f = Forces(-6000.0 + 12000.0 * u(rng));
        if (r < 0.05) f[2] = std::nan("");
        if (r > 0.95) f[4] = std::numeric_limits<double>::infinity();
        return f;
      };
      const Vector6d rogue_force = Forces(4321.0);
      h.sup().OfferCommand(kRogue, seq(), rogue_force, k, h.now());
      const bool controller_alive = u(rng) < 0.97;
      Vector6d controller_force = Forces(10.0 * static_cast<double>(i % 7));
      bool answered = false;
      if (controller_alive) {
        const std::uint64_t s = u(rng) < 0.9 ? static_cast<std::uint64_t>(k) : seq();
        const Vector6d f = u(rng) < 0.95 ? controller_force : force();
        answered = h.sup().OfferCommand(kController, s, f, k, h.now());
        if (answered) controller_force = f;
      }
      PoseReference r;
      r.pose = h.pose();
      h.sup().OfferReference(kCueing, static_cast<std::uint64_t>(k + 1),
                             static_cast<double>(k + 1) * kDt, r, k);
      h.sup().OfferReference(kRogue, seq(), u(rng), r, k);
      const double q = u(rng);
      const ModeRequest req = q < 0.01     ? ModeRequest::kEngage
                              : q < 0.012  ? ModeRequest::kReset
                              : q < 0.013  ? ModeRequest::kPark
                              : q < 0.0135 ? ModeRequest::kEStop
                                           : ModeRequest::kNone;
      const SupervisorOutput out = h.Tick(req);
      if (HasFailure()) return;
      ASSERT_NE(out.leg_forces, rogue_force);
      if (out.source == AppliedSource::kController) {
        ASSERT_TRUE(answered) << "run " << run << " tick " << i;
        ASSERT_EQ(out.leg_forces, controller_force);
        ASSERT_EQ(h.sup().bound_controller(), kController);
      }
    }
    EXPECT_GT(Refused(h.sup(), Refusal::kForeignWriter) + Refused(h.sup(), Refusal::kFutureState),
              0u);
  }
}

// The drives reporting a fault (STO, or silent): the brakes hold at once and stay on while the
// drives are not ok, whatever the controller sends. A RESET then asks the drives to clear
// (acknowledge_drive_faults) without leaving FAULT; once they report ok the RESET is taken:
// PARKING on the local law, faults cleared, IDLE when parked.
TEST(SafetySupervisorTest, DriveFaultBrakesAndAResetIsTakenOnceTheDrivesClear) {
  Harness h(Params());
  h.Engage();
  for (int i = 0; i < 600; ++i) h.Step();
  ASSERT_EQ(h.sup().mode().mode, PlatformMode::kEngaged);
  h.drives_ok() = false;
  SupervisorOutput out = h.Step();
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kFault);
  EXPECT_EQ(h.sup().mode().faults, kFaultDrive);
  EXPECT_EQ(out.source, AppliedSource::kBrakes);
  EXPECT_TRUE(out.brakes);
  EXPECT_TRUE(out.mode_changed);
  EXPECT_FALSE(out.acknowledge_drive_faults);
  for (int i = 0; i < 1000; ++i) {
    out = h.Step();  // the controller still answers every state
    ASSERT_EQ(out.source, AppliedSource::kBrakes) << i;
    ASSERT_EQ(out.leg_forces, Vector6d::Zero());
    ASSERT_FALSE(out.acknowledge_drive_faults);
    ASSERT_EQ(h.sup().mode().mode, PlatformMode::kFault);
  }
  out = h.Step(ModeRequest::kReset);
  EXPECT_TRUE(out.acknowledge_drive_faults);
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kFault);
  EXPECT_EQ(h.sup().mode().faults, kFaultDrive);
  EXPECT_EQ(out.source, AppliedSource::kBrakes);
  for (int i = 0; i < 20; ++i) {
    out = h.Step();
    ASSERT_TRUE(out.acknowledge_drive_faults) << i;
    ASSERT_EQ(h.sup().mode().mode, PlatformMode::kFault);
    ASSERT_EQ(out.source, AppliedSource::kBrakes);
  }
  EXPECT_EQ(h.sup().counters().reset_refused, 0u);
  // The drives clear: the RESET is taken on that tick.
  h.drives_ok() = true;
  out = h.Step();
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kParking);
  EXPECT_TRUE(h.sup().mode().local_parking);
  EXPECT_EQ(h.sup().mode().faults, 0u);
  EXPECT_EQ(out.source, AppliedSource::kLocalLaw);
  EXPECT_FALSE(out.brakes);
  EXPECT_TRUE(out.mode_changed);
  out = h.Step();
  EXPECT_FALSE(out.acknowledge_drive_faults) << "done: the drives are no longer asked to clear";
  EXPECT_EQ(out.source, AppliedSource::kLocalLaw);
  h.pose() = Params().modes.park_pose;
  for (int i = 0; i < 600; ++i) h.Step();
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kIdle);
  EXPECT_EQ(h.sup().mode().faults, 0u);
  EXPECT_EQ(h.sup().counters().reset_refused, 0u);
}

// The drives do not clear within drive_reset_ticks: the RESET is refused (kDrivesNotReady,
// counted), the drives are no longer asked, and drives recovering later do not take the old
// RESET; a new one does.
TEST(SafetySupervisorTest, AResetTheDrivesDoNotClearWithinResetTicksIsRefused) {
  SupervisorParams p = Params();
  p.drive_reset_ticks = 50;
  Harness h(p);
  h.Engage();
  for (int i = 0; i < 10; ++i) h.Step();
  h.drives_ok() = false;
  h.Step();
  ASSERT_EQ(h.sup().mode().faults, kFaultDrive);
  SupervisorOutput out = h.Step(ModeRequest::kReset);  // tick 1 of 50
  EXPECT_TRUE(out.acknowledge_drive_faults);
  for (int tick = 2; tick < p.drive_reset_ticks; ++tick) {
    out = h.Step();
    ASSERT_TRUE(out.acknowledge_drive_faults) << tick;
    ASSERT_TRUE(h.events().empty()) << tick;
    ASSERT_EQ(h.sup().counters().reset_refused, 0u);
  }
  out = h.Step();  // tick 50: refused
  EXPECT_EQ(h.sup().counters().reset_refused, 1u);
  ASSERT_EQ(h.events().size(), 1u);
  const SupervisorEvent& e = h.events()[0];
  EXPECT_EQ(e.kind, SupervisorEvent::Kind::kResetRefused);
  EXPECT_EQ(e.reason, static_cast<std::uint8_t>(RequestRefusal::kDrivesNotReady));
  EXPECT_EQ(e.count, 1u);
  EXPECT_EQ(e.state_seq, static_cast<std::uint64_t>(h.k() - 1));
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kFault);
  EXPECT_EQ(out.source, AppliedSource::kBrakes);
  out = h.Step();
  EXPECT_FALSE(out.acknowledge_drive_faults);
  EXPECT_TRUE(h.events().empty());
  // Recovering now is too late for that RESET.
  h.drives_ok() = true;
  for (int i = 0; i < 100; ++i) {
    out = h.Step();
    ASSERT_EQ(h.sup().mode().mode, PlatformMode::kFault);
    ASSERT_EQ(out.source, AppliedSource::kBrakes);
    ASSERT_FALSE(out.acknowledge_drive_faults);
  }
  EXPECT_EQ(h.sup().mode().faults, kFaultDrive);
  out = h.Step(ModeRequest::kReset);
  EXPECT_TRUE(out.acknowledge_drive_faults);
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kParking);
  EXPECT_EQ(out.source, AppliedSource::kLocalLaw);
  EXPECT_EQ(h.sup().counters().reset_refused, 1u);
}

// Runs engaged, then the drives fault: FAULT on the brakes with kFaultDrive latched.
void EngageThenDriveFault(Harness& h) {
  h.Engage();
  for (int i = 0; i < 10; ++i) h.Step();
  h.drives_ok() = false;
  h.Step();
  ASSERT_EQ(h.sup().mode().mode, PlatformMode::kFault);
  ASSERT_EQ(h.sup().mode().faults, kFaultDrive);
}

// An E-STOP while a RESET of a drive fault waits for the drives cancels that RESET: it is
// never taken later (drives ok and at rest), the E-STOP is latched with the drive fault, and
// the drives are no longer asked to clear. A new RESET is needed.
TEST(SafetySupervisorTest, AnEStopCancelsAPendingDriveReset) {
  Harness h(Params());
  EngageThenDriveFault(h);
  SupervisorOutput out = h.Step(ModeRequest::kReset);
  EXPECT_TRUE(out.acknowledge_drive_faults);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(h.Step().acknowledge_drive_faults);
  out = h.Step(ModeRequest::kEStop);  // the drives still not ok
  EXPECT_FALSE(out.acknowledge_drive_faults) << "cancelled";
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kFault);
  EXPECT_EQ(h.sup().mode().faults, kFaultDrive | kFaultEStop);
  EXPECT_EQ(out.source, AppliedSource::kBrakes);
  EXPECT_TRUE(out.mode_changed);
  // The drives clear, the legs are at rest: the cancelled RESET is not taken.
  h.drives_ok() = true;
  for (int i = 0; i < 300; ++i) {
    out = h.Step();
    ASSERT_EQ(h.sup().mode().mode, PlatformMode::kFault) << i;
    ASSERT_EQ(h.sup().mode().faults, kFaultDrive | kFaultEStop) << i;
    ASSERT_EQ(out.source, AppliedSource::kBrakes) << i;
    ASSERT_FALSE(out.acknowledge_drive_faults) << i;
    ASSERT_TRUE(h.events().empty()) << i;
  }
  EXPECT_EQ(h.sup().counters().reset_refused, 0u) << "cancelled, not refused";
  // A new RESET, the drives ok and at rest: taken at once.
  out = h.Step(ModeRequest::kReset);
  EXPECT_TRUE(out.acknowledge_drive_faults);
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kParking);
  EXPECT_EQ(h.sup().mode().faults, 0u);
  EXPECT_EQ(out.source, AppliedSource::kLocalLaw);

  // The same while the RESET waits for the legs to come to rest (the drives ok): the E-STOP
  // reaches the mode machine (E-STOP, braked on the latched drive fault) and the RESET is not
  // taken when they do.
  SupervisorParams p = Params();
  Harness m(p);
  EngageThenDriveFault(m);
  m.drives_ok() = true;
  m.pose_dot()[kZ] = 0.05;
  out = m.Step(ModeRequest::kReset);
  EXPECT_TRUE(out.acknowledge_drive_faults);
  EXPECT_EQ(m.sup().mode().mode, PlatformMode::kFault);
  out = m.Step(ModeRequest::kEStop);
  EXPECT_FALSE(out.acknowledge_drive_faults);
  EXPECT_EQ(m.sup().mode().mode, PlatformMode::kEStop);
  EXPECT_EQ(m.sup().mode().faults, kFaultDrive | kFaultEStop);
  EXPECT_EQ(out.source, AppliedSource::kBrakes);
  m.pose_dot().setZero();
  for (int i = 0; i < p.drive_reset_ticks + 10; ++i) {
    out = m.Step();
    ASSERT_EQ(m.sup().mode().mode, PlatformMode::kEStop) << i;
    ASSERT_EQ(m.sup().mode().faults, kFaultDrive | kFaultEStop) << i;
    ASSERT_EQ(out.source, AppliedSource::kBrakes) << i;
    ASSERT_FALSE(out.acknowledge_drive_faults) << i;
  }
  EXPECT_EQ(m.sup().counters().reset_refused, 0u);
}

// A RESET of a drive fault waits for the drives to clear and for the legs to be at rest under
// the brakes (every |pose_dot| <= settle_velocity): either alone is not enough; it is taken on
// the first tick with both.
TEST(SafetySupervisorTest, ADriveResetWaitsForTheLegsAtRestAndIsTakenWithBoth) {
  const SupervisorParams p = Params();
  const double v = p.modes.settle_velocity;
  Harness h(p);
  EngageThenDriveFault(h);
  h.pose_dot()[kX] = 10.0 * v;
  SupervisorOutput out = h.Step(ModeRequest::kReset);
  EXPECT_TRUE(out.acknowledge_drive_faults);
  struct Tick {
    bool drives_ok;
    Vector6d pose_dot;
  };
  Vector6d just_over = Vector6d::Zero();
  just_over[kYaw] = -1.0001 * v;  // any component, either sign
  Vector6d moving = Vector6d::Zero();
  moving[kX] = 10.0 * v;
  const Tick waits[] = {
      {false, moving}, {true, moving},    {false, Vector6d::Zero()},      {true, just_over},
      {false, moving}, {true, just_over}, {false, Vector6d::Constant(v)},
  };
  for (const Tick& w : waits) {
    h.drives_ok() = w.drives_ok;
    h.pose_dot() = w.pose_dot;
    for (int i = 0; i < 10; ++i) {
      out = h.Step();
      ASSERT_TRUE(out.acknowledge_drive_faults) << w.drives_ok << " " << i;
      ASSERT_EQ(h.sup().mode().mode, PlatformMode::kFault);
      ASSERT_EQ(h.sup().mode().faults, kFaultDrive);
      ASSERT_EQ(out.source, AppliedSource::kBrakes);
      ASSERT_TRUE(h.events().empty());
    }
  }
  // Both, the legs exactly at the settle velocity: taken on this tick.
  h.drives_ok() = true;
  h.pose_dot() = Vector6d::Constant(-v);
  out = h.Step();
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kParking);
  EXPECT_TRUE(h.sup().mode().local_parking);
  EXPECT_EQ(h.sup().mode().faults, 0u);
  EXPECT_EQ(out.source, AppliedSource::kLocalLaw);
  EXPECT_TRUE(out.mode_changed);
  EXPECT_EQ(h.sup().counters().reset_refused, 0u);
  out = h.Step();
  EXPECT_FALSE(out.acknowledge_drive_faults);
}

// Legs that never come to rest: the RESET is refused after drive_reset_ticks (kDrivesNotReady)
// though the drives cleared, and coming to rest later does not take it.
TEST(SafetySupervisorTest, ADriveResetIsRefusedWhenTheLegsDoNotComeToRestWithinResetTicks) {
  SupervisorParams p = Params();
  p.drive_reset_ticks = 50;
  Harness h(p);
  EngageThenDriveFault(h);
  h.drives_ok() = true;
  h.pose_dot()[kZ] = -0.1;
  SupervisorOutput out = h.Step(ModeRequest::kReset);  // tick 1 of 50
  EXPECT_TRUE(out.acknowledge_drive_faults);
  for (int tick = 2; tick < p.drive_reset_ticks; ++tick) {
    out = h.Step();
    ASSERT_TRUE(out.acknowledge_drive_faults) << tick;
    ASSERT_TRUE(h.events().empty()) << tick;
    ASSERT_EQ(h.sup().mode().mode, PlatformMode::kFault) << tick;
  }
  out = h.Step();  // tick 50: refused
  EXPECT_EQ(h.sup().counters().reset_refused, 1u);
  ASSERT_EQ(h.events().size(), 1u);
  EXPECT_EQ(h.events()[0].kind, SupervisorEvent::Kind::kResetRefused);
  EXPECT_EQ(h.events()[0].reason, static_cast<std::uint8_t>(RequestRefusal::kDrivesNotReady));
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kFault);
  EXPECT_EQ(h.sup().mode().faults, kFaultDrive);
  EXPECT_EQ(out.source, AppliedSource::kBrakes);
  // At rest now: too late for that RESET.
  h.pose_dot().setZero();
  for (int i = 0; i < 100; ++i) {
    out = h.Step();
    ASSERT_EQ(h.sup().mode().mode, PlatformMode::kFault) << i;
    ASSERT_FALSE(out.acknowledge_drive_faults) << i;
    ASSERT_EQ(out.source, AppliedSource::kBrakes);
  }
  out = h.Step(ModeRequest::kReset);
  EXPECT_EQ(h.sup().mode().mode, PlatformMode::kParking);
  EXPECT_EQ(h.sup().counters().reset_refused, 1u);
}

// The plant's controlled stop: one begin, done once parked (its time measured from the first
// request); a second request or a park past its time sets the brakes at once, once.
TEST(StopSequenceTest, ParksThenBrakesOnASecondRequestOrATimeout) {
  StopSequence parked(5.0);
  EXPECT_FALSE(parked.Begin(1.0, 0, false));  // no request: running
  EXPECT_EQ(parked.state(), StopSequence::State::kRunning);
  EXPECT_FALSE(parked.BrakeNow(1.0, 0, true));  // not stopping: nothing to brake
  EXPECT_TRUE(parked.Begin(2.0, 1, false));
  EXPECT_FALSE(parked.Begin(2.1, 1, false));  // once
  EXPECT_FALSE(parked.BrakeNow(3.0, 1, false));
  EXPECT_FALSE(parked.BrakeNow(4.5, 1, true));
  EXPECT_EQ(parked.state(), StopSequence::State::kDone);
  EXPECT_DOUBLE_EQ(parked.park_time(), 2.5);
  EXPECT_FALSE(parked.immediate());

  StopSequence second(5.0);
  EXPECT_TRUE(second.Begin(0.0, 0, true));  // the end of a run
  EXPECT_TRUE(second.BrakeNow(0.5, 2, false));
  EXPECT_TRUE(second.immediate());
  EXPECT_EQ(second.park_time(), -1.0);
  EXPECT_FALSE(second.BrakeNow(0.6, 3, false));  // done: the brakes are set once

  StopSequence slow(5.0);
  ASSERT_TRUE(slow.Begin(10.0, 1, false));
  EXPECT_FALSE(slow.BrakeNow(15.0, 1, false));  // exactly the time allowed
  EXPECT_TRUE(slow.BrakeNow(15.001, 1, false));
  EXPECT_EQ(slow.state(), StopSequence::State::kDone);
}

// Refusals from a flood: per (kind, reason, writer) at most one published per interval, the
// first flagged for the log; a flood of 1000 writers keeps 64 keys, each new one published.
TEST(EventThrottleTest, PublishesEachKeyAtMostOncePerInterval) {
  EventThrottle throttle(10'000'000);
  SupervisorEvent e;
  e.kind = SupervisorEvent::Kind::kCommandRefused;
  e.reason = 3;
  e.writer = 7;
  int published = 0, first = 0;
  for (std::int64_t t = 0; t < 100'000'000; t += 1'000'000) {  // 100 ms, one per ms
    const EventThrottle::Verdict v = throttle.Admit(e, 1'000'000'000 + t);
    published += v.publish;
    first += v.first;
  }
  EXPECT_EQ(published, 10);
  EXPECT_EQ(first, 1);
  SupervisorEvent other = e;
  other.reason = 4;  // another key: its own first
  EXPECT_TRUE(throttle.Admit(other, 1'050'000'000).first);
  for (WriterId w = 100; w < 1100; ++w) {
    SupervisorEvent f = e;
    f.writer = w;
    const EventThrottle::Verdict v = throttle.Admit(f, 2'000'000'000);
    EXPECT_TRUE(v.publish && v.first) << w;
  }
  // e's key was pushed out long ago: it is new again.
  EXPECT_TRUE(throttle.Admit(e, 2'000'000'001).first);
}

}  // namespace
}  // namespace stewart
