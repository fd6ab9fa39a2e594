#include "common/drive/drive_simulator.h"

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/LU>

#include "common/geometry/platform_geometry.h"
#include "common/kinematics/kinematics.h"
#include "common/plant/platform_plant.h"

namespace stewart::drive {
namespace {

constexpr std::uint16_t kOn = kControlSwitchOn | kControlEnableOperation | kControlReleaseBrake;
constexpr std::uint16_t kSwitchEnable = kControlSwitchOn | kControlEnableOperation;
// Senders, as the node numbers them (address and port).
constexpr std::uint64_t kBridge = 0x0A00000127100001, kOtherBridge = 0x0A00000227100002;

DriveSimParams Params() {
  DriveSimParams p;
  p.plant.geometry = MakeSixThreeGeometry(SixThreeLayout{});
  p.initial_pose = p.plant.geometry.neutral_pose;
  p.platform_id = 7;
  return p;
}

std::uint32_t PeriodNs(const DriveSimParams& p) {
  return static_cast<std::uint32_t>(std::llround(p.dt * 1e9));
}

// The leg forces that hold the platform still at pose P (Jᵀ·Γ = G).
Vector6d HoldingForces(const PlantModel& m, const Vector6d& P) {
  LegKinematics legs;
  CalcLegKinematics(m.geometry, P, &legs);
  Vector6d G = Vector6d::Zero();
  G[kZ] = m.inertia.mass * m.inertia.gravity;
  return CalcPoseJacobian(legs).transpose().partialPivLu().solve(G);
}

// The bridge's side: numbered setpoints answering the newest feedback, time in whole periods.
class Bench {
 public:
  explicit Bench(const DriveSimParams& p) : p_(p), sim_(p) {}

  Setpoint Make(std::uint16_t control, const Vector6d& value = Vector6d::Zero(),
                SetpointKind kind = SetpointKind::kForce) {
    Setpoint sp;
    sp.kind = kind;
    sp.platform_id = p_.platform_id;
    sp.period_ns = PeriodNs(p_);
    sp.sequence = ++sequence_;
    sp.feedback_sequence = sim_.feedback_sequence();
    sp.control = control;
    sp.value = value;
    return sp;
  }
  DatagramFault Send(std::uint16_t control, const Vector6d& value = Vector6d::Zero(),
                     SetpointKind kind = SetpointKind::kForce) {
    return Offer(Make(control, value, kind));
  }
  DatagramFault Offer(const Setpoint& sp, std::uint64_t source = kBridge) {
    const DatagramFault f = sim_.OnSetpoint(sp, source, now());
    if (f == DatagramFault::kNone) last_taken_ = now();
    return f;
  }
  void Step() {
    ++k_;
    sim_.Step(now());
  }
  // One period: a setpoint, then the drives' step.
  void Period(std::uint16_t control, const Vector6d& value = Vector6d::Zero(),
              SetpointKind kind = SetpointKind::kForce) {
    EXPECT_EQ(Send(control, value, kind), DatagramFault::kNone);
    Step();
  }
  // Disabled -> ready -> enabled (brakes still on): two setpoints, two periods.
  void Enable(const Vector6d& value = Vector6d::Zero(), SetpointKind kind = SetpointKind::kForce) {
    Period(kControlSwitchOn, value, kind);
    Period(kSwitchEnable, value, kind);
    ASSERT_EQ(sim_.state(), DriveState::kEnabled);
  }

  double now() const { return static_cast<double>(k_) * p_.dt; }
  double last_taken() const { return last_taken_; }
  std::uint64_t sequence() const { return sequence_; }
  DriveSimulator& sim() { return sim_; }
  const DriveSimParams& params() const { return p_; }

 private:
  DriveSimParams p_;
  DriveSimulator sim_;
  std::int64_t k_ = 0;
  std::uint64_t sequence_ = 0;
  double last_taken_ = -1.0;
};

std::uint64_t Count(const DriveSimulator& s, DatagramFault f) {
  return s.counters().setpoints.by_reason[static_cast<std::size_t>(f)];
}

void ExpectAllStatus(const Feedback& fb, std::uint16_t set, std::uint16_t clear) {
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(fb.status[i] & set, set) << "drive " << i << " status " << fb.status[i];
    EXPECT_EQ(fb.status[i] & clear, 0) << "drive " << i << " status " << fb.status[i];
  }
}

// ---------------------------------------------------------------------------------------------
// State machine

TEST(DriveSimulatorTest, PowersUpDisabledWithTheBrakesLocked) {
  DriveSimulator sim(Params());
  EXPECT_EQ(sim.state(), DriveState::kDisabled);
  EXPECT_TRUE(sim.brakes_engaged());
  EXPECT_TRUE(sim.locked());
  EXPECT_EQ(sim.drive_force(), Vector6d::Zero());
  EXPECT_EQ(sim.feedback_sequence(), 1u);
  const Feedback fb = sim.MakeFeedback();
  EXPECT_EQ(fb.state, DriveState::kDisabled);
  EXPECT_EQ(fb.answered_sequence, 0u);
  ExpectAllStatus(fb, kStatusBrakeEngaged,
                  kStatusReady | kStatusEnabled | kStatusFault | kStatusStoActive);
  EXPECT_EQ(fb.position, CalcLegLengths(Params().plant.geometry, Params().initial_pose));
  EXPECT_EQ(fb.velocity, Vector6d::Zero());
}

TEST(DriveSimulatorTest, OneTransitionPerSetpointAndTheBrakeOnlyReleasesWhenEnabled) {
  Bench b(Params());
  DriveSimulator& s = b.sim();
  // Release alone, or with switch-on and enable from disabled: never released before enabled,
  // and a word asking for everything at once does not move a disabled drive at all.
  EXPECT_EQ(b.Send(kControlReleaseBrake), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kDisabled);
  EXPECT_TRUE(s.brakes_engaged());
  EXPECT_EQ(b.Send(kOn), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kDisabled) << "all three bits from disabled: no step";
  EXPECT_TRUE(s.brakes_engaged());
  EXPECT_EQ(b.Send(kSwitchEnable), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kDisabled) << "switch on with enable from disabled: no step";
  EXPECT_EQ(b.Send(kControlEnableOperation), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kDisabled);
  ExpectAllStatus(s.MakeFeedback(), kStatusBrakeEngaged,
                  kStatusReady | kStatusEnabled | kStatusFault);
  // Switch on without enable operation (CiA 402 shutdown): ready; the release bit changes
  // nothing there.
  EXPECT_EQ(b.Send(kControlSwitchOn | kControlReleaseBrake), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kReady);
  EXPECT_TRUE(s.brakes_engaged());
  ExpectAllStatus(s.MakeFeedback(), kStatusReady | kStatusBrakeEngaged,
                  kStatusEnabled | kStatusFault);
  EXPECT_EQ(b.Send(kControlSwitchOn | kControlReleaseBrake), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kReady) << "release without enable_operation";
  EXPECT_TRUE(s.brakes_engaged());
  EXPECT_EQ(b.Send(kOn), DatagramFault::kNone);  // ready -> enabled, and released with it
  EXPECT_EQ(s.state(), DriveState::kEnabled);
  EXPECT_FALSE(s.brakes_engaged());
  EXPECT_FALSE(s.locked());
  EXPECT_EQ(s.counters().enables, 1u);
  ExpectAllStatus(s.MakeFeedback(), kStatusReady | kStatusEnabled,
                  kStatusBrakeEngaged | kStatusFault);
  // Clearing bits goes back, one transition per setpoint.
  EXPECT_EQ(b.Send(kSwitchEnable), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kEnabled);
  EXPECT_TRUE(s.brakes_engaged());
  EXPECT_EQ(b.Send(kControlSwitchOn | kControlReleaseBrake), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kReady);
  EXPECT_TRUE(s.brakes_engaged());
  EXPECT_EQ(b.Send(0), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kDisabled);
  // Enabled -> disabled at once when switch_on drops.
  EXPECT_EQ(b.Send(kOn), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kDisabled);
  EXPECT_EQ(b.Send(kControlSwitchOn), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kReady);
  EXPECT_EQ(b.Send(kOn), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kEnabled);
  EXPECT_FALSE(s.brakes_engaged());
  EXPECT_EQ(b.Send(kControlEnableOperation | kControlReleaseBrake), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kDisabled);
  EXPECT_TRUE(s.brakes_engaged());
  EXPECT_EQ(s.counters().enables, 2u);
  EXPECT_EQ(s.counters().fault_resets, 0u);
  EXPECT_EQ(s.counters().setpoints.refused(), 0u);
}

// The old rule (disabled -> ready on any word with switch_on) let a bridge that sends
// switch_on|enable|release every period enable in two: now it never does, from power-up or
// from a fault reset, however long it repeats it.
TEST(DriveSimulatorTest, SwitchOnEnableReleaseRepeatedFromDisabledNeverEnables) {
  DriveSimParams p = Params();
  Bench b(p);
  DriveSimulator& s = b.sim();
  const Vector6d hold = HoldingForces(p.plant, p.initial_pose);
  const auto never_enables = [&](std::uint16_t control) {
    for (int i = 0; i < 500; ++i) {
      b.Period(control, hold);
      ASSERT_EQ(s.state(), DriveState::kDisabled) << "control " << control << " period " << i;
      ASSERT_TRUE(s.brakes_engaged());
      ASSERT_TRUE(s.locked());
      ASSERT_EQ(s.drive_force(), Vector6d::Zero());
    }
  };
  never_enables(kOn);
  never_enables(kSwitchEnable);
  EXPECT_EQ(s.counters().enables, 0u);
  EXPECT_EQ(s.plant_state().pose, p.initial_pose);
  // From a fault: the reset edge (with everything else set) disables, and no further.
  b.Enable(hold);
  b.Period(kOn, hold);
  ASSERT_FALSE(s.brakes_engaged());
  while (s.state() != DriveState::kFault) b.Step();
  b.Period(kControlFaultReset | kOn, hold);
  ASSERT_EQ(s.state(), DriveState::kDisabled);
  never_enables(kControlFaultReset | kOn);  // the bit held
  never_enables(kOn);
  EXPECT_EQ(s.counters().enables, 1u);
  EXPECT_EQ(s.counters().fault_resets, 1u);
  EXPECT_EQ(s.counters().watchdog_trips, 1u);
  // The sequence that does enable: switch on alone, then enable (+ release).
  b.Period(kControlSwitchOn, hold);
  EXPECT_EQ(s.state(), DriveState::kReady);
  b.Period(kOn, hold);
  EXPECT_EQ(s.state(), DriveState::kEnabled);
  EXPECT_EQ(s.drive_force(), hold);
  EXPECT_EQ(s.counters().enables, 2u);
}

TEST(DriveSimulatorTest, AFaultStaysUntilAFaultResetRisingEdge) {
  Bench b(Params());
  DriveSimulator& s = b.sim();
  const auto trip = [&] {
    // Switched on, then silent past the watchdog.
    for (int i = 0; i < 20 && s.state() != DriveState::kFault; ++i) b.Step();
    ASSERT_EQ(s.state(), DriveState::kFault);
  };
  b.Period(kControlSwitchOn);
  trip();
  // Nothing but a reset edge leaves kFault.
  for (std::uint16_t c : {std::uint16_t{kControlSwitchOn}, kSwitchEnable, kOn, std::uint16_t{0}}) {
    EXPECT_EQ(b.Send(c), DatagramFault::kNone);
    EXPECT_EQ(s.state(), DriveState::kFault) << "control " << c;
    EXPECT_TRUE(s.brakes_engaged());
  }
  // The edge: to disabled (not further, though switch_on is set with it).
  EXPECT_EQ(b.Send(kControlFaultReset | kControlSwitchOn), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kDisabled);
  EXPECT_EQ(s.counters().fault_resets, 1u);
  ExpectAllStatus(s.MakeFeedback(), kStatusBrakeEngaged, kStatusFault | kStatusStoActive);
  // The bit held high: the next setpoint switches on; a new fault is not reset by the held bit.
  b.Period(kControlFaultReset | kControlSwitchOn);
  EXPECT_EQ(s.state(), DriveState::kReady);
  trip();
  EXPECT_EQ(b.Send(kControlFaultReset | kControlSwitchOn), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kFault) << "a held fault_reset is no edge";
  EXPECT_EQ(b.Send(kControlFaultReset), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kFault);
  EXPECT_EQ(b.Send(0), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kFault);
  EXPECT_EQ(b.Send(kControlFaultReset), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kDisabled);
  EXPECT_EQ(s.counters().fault_resets, 2u);
  // A reset edge in a state without a fault changes nothing.
  EXPECT_EQ(b.Send(0), DatagramFault::kNone);
  EXPECT_EQ(b.Send(kControlFaultReset), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kDisabled);
  EXPECT_EQ(s.counters().fault_resets, 2u);
  EXPECT_EQ(s.counters().watchdog_trips, 2u);
}

// ---------------------------------------------------------------------------------------------
// Setpoint checks

// Setpoints valid but for one thing each, that would disable the drives or command a
// different force were they taken; `newest` is the newest sequence taken. The feedback checks
// (kLate) apply to setpoints that ask for torque (release brake) only.
struct HostileSetpoint {
  Setpoint setpoint;
  std::uint64_t source = kBridge;
  DatagramFault why = DatagramFault::kNone;
};
std::vector<HostileSetpoint> Hostile(Bench& b, std::uint64_t newest) {
  const Vector6d other = Vector6d::Constant(-1234.0);
  const std::uint64_t fs = b.sim().feedback_sequence();
  std::vector<HostileSetpoint> bad;
  Setpoint sp = b.Make(0, other);
  sp.platform_id += 1;
  bad.push_back({sp, kBridge, DatagramFault::kPlatform});
  sp = b.Make(0, other);
  sp.period_ns += 1;
  bad.push_back({sp, kBridge, DatagramFault::kPeriod});
  sp = b.Make(0, other);
  sp.sequence = newest;
  bad.push_back({sp, kBridge, DatagramFault::kDuplicate});
  sp = b.Make(0, other);
  sp.sequence = newest - 3;
  bad.push_back({sp, kBridge, DatagramFault::kOutOfOrder});
  sp = b.Make(0, other);
  sp.sequence = 0;
  bad.push_back({sp, kBridge, DatagramFault::kOutOfOrder});
  sp = b.Make(kOn, other);
  sp.feedback_sequence = fs + 1;  // feedback never sent
  bad.push_back({sp, kBridge, DatagramFault::kLate});
  sp = b.Make(kControlReleaseBrake, other);
  sp.feedback_sequence = fs - 6;  // 6 periods > watchdog_timeout (5)
  bad.push_back({sp, kBridge, DatagramFault::kLate});
  sp = b.Make(kOn, other);
  sp.feedback_sequence = 0;  // from no feedback at all
  bad.push_back({sp, kBridge, DatagramFault::kLate});
  sp = b.Make(0, other);
  sp.sequence = 1;  // another sender, numbered afresh, while the bridge is live
  bad.push_back({sp, kOtherBridge, DatagramFault::kSource});
  return bad;
}

TEST(DriveSimulatorTest, RefusedSetpointsChangeNothingAndAreCountedByReason) {
  DriveSimParams p = Params();
  ASSERT_EQ(p.watchdog_timeout, 5 * p.dt);
  Bench b(p);
  DriveSimulator& s = b.sim();
  const Vector6d hold = HoldingForces(p.plant, p.initial_pose);
  b.Enable(hold);
  for (int i = 0; i < 10; ++i) b.Period(kOn, hold);
  ASSERT_FALSE(s.brakes_engaged());
  const std::uint64_t taken = s.counters().setpoints.taken();
  const std::uint64_t newest = b.sequence();
  const std::uint64_t sessions = s.counters().sessions;

  // Only refused setpoints from now on: the watchdog trips as if there were none.
  const double last = b.last_taken();
  std::size_t n = 0;
  while (s.state() == DriveState::kEnabled) {
    for (const auto& [bad_sp, source, why] : Hostile(b, newest)) {
      EXPECT_EQ(s.OnSetpoint(bad_sp, source, b.now()), why);
      ASSERT_EQ(s.state(), DriveState::kEnabled);
      ASSERT_FALSE(s.brakes_engaged());
    }
    b.Step();
    ++n;
    if (s.state() == DriveState::kEnabled) {
      ASSERT_EQ(s.drive_force(), ClampLegForces(hold, p.plant.leg_force_limit, nullptr));
    }
    ASSERT_LT(n, 20u);
  }
  EXPECT_EQ(s.state(), DriveState::kFault);
  EXPECT_GT(b.now() - last, p.watchdog_timeout);
  EXPECT_LE(b.now() - p.dt - last, p.watchdog_timeout);
  EXPECT_EQ(s.MakeFeedback().answered_sequence, newest) << "no refused sequence is answered";
  EXPECT_EQ(s.counters().setpoints.taken(), taken);
  EXPECT_EQ(s.counters().sessions, sessions);
  EXPECT_EQ(Count(s, DatagramFault::kPlatform), n);
  EXPECT_EQ(Count(s, DatagramFault::kPeriod), n);
  EXPECT_EQ(Count(s, DatagramFault::kDuplicate), n);
  EXPECT_EQ(Count(s, DatagramFault::kOutOfOrder), 2 * n);
  EXPECT_EQ(Count(s, DatagramFault::kMalformed), 0u) << "unsent feedback is late, not malformed";
  EXPECT_EQ(Count(s, DatagramFault::kLate), 3 * n);
  EXPECT_EQ(Count(s, DatagramFault::kSource), n);
  EXPECT_EQ(s.counters().setpoints.refused(), 9 * n);
  s.OnRefused(DatagramFault::kCrc);
  EXPECT_EQ(Count(s, DatagramFault::kCrc), 1u);
}

// Torque (release brake) is taken from feedback at most watchdog_timeout old: as old is fine,
// one period older is late; so is feedback the drives never sent, and none (0).
TEST(DriveSimulatorTest, FeedbackAsOldAsTheWatchdogIsStillTakenOneOlderIsLate) {
  DriveSimParams p = Params();
  Bench b(p);
  DriveSimulator& s = b.sim();
  const Vector6d hold = HoldingForces(p.plant, p.initial_pose);
  b.Enable(hold);
  for (int i = 0; i < 10; ++i) b.Period(kSwitchEnable, hold);
  ASSERT_EQ(s.state(), DriveState::kEnabled);
  ASSERT_TRUE(s.brakes_engaged());
  const auto periods = static_cast<std::uint64_t>(std::llround(p.watchdog_timeout / p.dt));
  Setpoint sp = b.Make(kOn, hold);
  sp.feedback_sequence = s.feedback_sequence() - periods - 1;
  EXPECT_EQ(s.OnSetpoint(sp, kBridge, b.now()), DatagramFault::kLate);
  EXPECT_EQ(s.state(), DriveState::kEnabled);
  EXPECT_TRUE(s.brakes_engaged());
  sp.feedback_sequence = s.feedback_sequence() - periods;
  EXPECT_EQ(s.OnSetpoint(sp, kBridge, b.now()), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kEnabled);
  EXPECT_FALSE(s.brakes_engaged());
  // feedback_sequence 0 (none yet) or beyond the newest (never sent) is late for torque; the
  // newest is fine.
  sp = b.Make(kOn, hold);
  sp.feedback_sequence = 0;
  EXPECT_EQ(s.OnSetpoint(sp, kBridge, b.now()), DatagramFault::kLate);
  sp = b.Make(kOn, hold);
  sp.feedback_sequence = s.feedback_sequence() + 1;
  EXPECT_EQ(s.OnSetpoint(sp, kBridge, b.now()), DatagramFault::kLate);
  EXPECT_EQ(Count(s, DatagramFault::kLate), 3u);
  EXPECT_EQ(Count(s, DatagramFault::kMalformed), 0u);
  sp = b.Make(kOn, hold);
  EXPECT_EQ(sp.feedback_sequence, s.feedback_sequence());
  EXPECT_EQ(s.OnSetpoint(sp, kBridge, b.now()), DatagramFault::kNone);
  // A gap in the sequence is fine (lost datagrams); only going back is refused.
  sp = b.Make(kOn, hold);
  sp.sequence += 100;
  EXPECT_EQ(s.OnSetpoint(sp, kBridge, b.now()), DatagramFault::kNone);
  EXPECT_EQ(s.MakeFeedback().answered_sequence, sp.sequence);
  EXPECT_EQ(b.Send(kOn, hold), DatagramFault::kOutOfOrder);
  b.Step();
  EXPECT_EQ(s.state(), DriveState::kEnabled);
  EXPECT_EQ(s.drive_force(), hold);
  EXPECT_EQ(s.counters().setpoints.refused(), 4u);
}

// With the brakes on a setpoint commands nothing: it is taken whatever its feedback_sequence
// (stale, none, or one the drives never sent: a bridge getting back in step, or the drives
// restarted); the same asking for torque is late.
TEST(DriveSimulatorTest, ABrakedSetpointIsTakenWhateverItsFeedbackTheSameWithReleaseIsLate) {
  DriveSimParams p = Params();
  Bench b(p);
  DriveSimulator& s = b.sim();
  const Vector6d hold = HoldingForces(p.plant, p.initial_pose);
  for (int i = 0; i < 200; ++i) b.Step();  // disabled: no watchdog
  ASSERT_EQ(s.feedback_sequence(), 201u);
  std::uint64_t late = 0;
  const auto braked_taken_torque_late = [&](std::uint16_t braked, DriveState want) {
    const std::uint64_t fs = s.feedback_sequence();
    for (std::uint64_t f :
         {std::uint64_t{0}, std::uint64_t{1}, fs - 100, fs - 6, fs + 1, fs + 1000}) {
      Setpoint sp = b.Make(braked, hold);
      sp.feedback_sequence = f;
      EXPECT_EQ(s.OnSetpoint(sp, kBridge, b.now()), DatagramFault::kNone) << "fs " << f;
      EXPECT_EQ(s.state(), want) << "fs " << f;
      EXPECT_TRUE(s.brakes_engaged());
      EXPECT_EQ(s.MakeFeedback().answered_sequence, sp.sequence);
      for (std::uint16_t torque : {kOn, std::uint16_t{kControlSwitchOn | kControlReleaseBrake},
                                   std::uint16_t{kControlReleaseBrake}}) {
        Setpoint t = b.Make(torque, -hold);
        t.feedback_sequence = f;
        EXPECT_EQ(s.OnSetpoint(t, kBridge, b.now()), DatagramFault::kLate)
            << "fs " << f << " control " << torque;
        ++late;
        EXPECT_EQ(s.state(), want);
        EXPECT_TRUE(s.brakes_engaged());
        EXPECT_EQ(s.MakeFeedback().answered_sequence, sp.sequence);
      }
    }
  };
  // Switch on alone: disabled -> ready on the first, ready after.
  braked_taken_torque_late(kControlSwitchOn, DriveState::kReady);
  b.Step();
  // Enabled with the brakes on: the same.
  braked_taken_torque_late(kSwitchEnable, DriveState::kEnabled);
  b.Step();
  EXPECT_EQ(s.drive_force(), Vector6d::Zero());
  EXPECT_TRUE(s.locked());
  EXPECT_EQ(Count(s, DatagramFault::kLate), late);
  EXPECT_EQ(s.counters().setpoints.refused(), late);
  EXPECT_EQ(Count(s, DatagramFault::kMalformed), 0u);
  EXPECT_EQ(s.counters().enables, 1u);
  // Torque from the newest feedback is taken.
  b.Period(kOn, hold);
  EXPECT_FALSE(s.brakes_engaged());
  EXPECT_EQ(s.drive_force(), hold);
}

// The drives serve one bridge: another sender is refused while it is live (and changes
// nothing); once it has been silent beyond the watchdog, a new sender opens a new session with
// its own sequence numbers (a restarted bridge), and the old one is then the stranger.
TEST(DriveSimulatorTest, OneBridgeAtATimeAndANewSessionAfterTheWatchdog) {
  DriveSimParams p = Params();
  Bench b(p);
  DriveSimulator& s = b.sim();
  const Vector6d hold = HoldingForces(p.plant, p.initial_pose);
  b.Enable(hold);
  for (int i = 0; i < 10; ++i) b.Period(kOn, hold);
  EXPECT_EQ(s.counters().sessions, 1u);
  const std::uint64_t newest = b.sequence();
  // Live: another sender's valid setpoint, even numbered afresh, is refused.
  Setpoint other = b.Make(0, Vector6d::Constant(-99.0));
  other.sequence = 1;
  for (int i = 0; i < 6; ++i) {
    other.feedback_sequence = s.feedback_sequence();
    other.control = i % 2 == 0 ? std::uint16_t{0} : kOn;  // to disable, or to command torque
    EXPECT_EQ(b.Offer(other, kOtherBridge), DatagramFault::kSource);
    EXPECT_EQ(b.Send(kOn, hold), DatagramFault::kNone);
    b.Step();
    ASSERT_EQ(s.state(), DriveState::kEnabled);
    ASSERT_EQ(s.drive_force(), hold);
  }
  EXPECT_EQ(Count(s, DatagramFault::kSource), 6u);
  EXPECT_EQ(s.counters().sessions, 1u);
  // The bridge falls silent: STO; then the other one may take over, from sequence 1.
  while (s.state() == DriveState::kEnabled) b.Step();
  ASSERT_EQ(s.state(), DriveState::kFault);
  other.feedback_sequence = s.feedback_sequence();
  other.control = kControlFaultReset;
  EXPECT_EQ(b.Offer(other, kOtherBridge), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kDisabled) << "its first setpoint is taken whole";
  EXPECT_EQ(s.counters().sessions, 2u);
  EXPECT_EQ(s.MakeFeedback().answered_sequence, 1u);
  other.sequence = 1;
  EXPECT_EQ(b.Offer(other, kOtherBridge), DatagramFault::kDuplicate);
  // The old bridge, back with its next number: now the stranger.
  Setpoint old = b.Make(kControlSwitchOn);
  EXPECT_GT(old.sequence, newest);
  EXPECT_EQ(b.Offer(old, kBridge), DatagramFault::kSource);
  EXPECT_EQ(s.state(), DriveState::kDisabled);
  EXPECT_EQ(s.counters().sessions, 2u);
  EXPECT_EQ(Count(s, DatagramFault::kSource), 7u);
  // The other one falls silent in its turn (disabled: no trip): the old bridge may come back.
  for (int i = 0; i < 6; ++i) b.Step();
  EXPECT_EQ(s.state(), DriveState::kDisabled);
  old = b.Make(kControlSwitchOn);
  EXPECT_EQ(b.Offer(old, kBridge), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kReady);
  EXPECT_EQ(s.counters().sessions, 3u);
  EXPECT_EQ(s.counters().watchdog_trips, 1u);
  other.sequence = 2;
  other.control = 0;
  other.feedback_sequence = s.feedback_sequence();
  EXPECT_EQ(b.Offer(other, kOtherBridge), DatagramFault::kSource);
  EXPECT_EQ(s.state(), DriveState::kReady);
}

// After a silence (the watchdog expired) a session is over: the same bridge (restarted, its
// sequence numbers from 1 again) opens a new one; while it is live, going back is refused.
TEST(DriveSimulatorTest, AfterASilenceTheSameBridgeMayRestartItsSequenceAtOne) {
  DriveSimParams p = Params();
  Bench b(p);
  DriveSimulator& s = b.sim();
  const Vector6d hold = HoldingForces(p.plant, p.initial_pose);
  b.Enable(hold);
  for (int i = 0; i < 10; ++i) b.Period(kOn, hold);
  const std::uint64_t newest = b.sequence();
  ASSERT_GT(newest, 10u);
  EXPECT_EQ(s.counters().sessions, 1u);
  Setpoint again = b.Make(kOn, hold);
  again.sequence = 1;
  EXPECT_EQ(b.Offer(again, kBridge), DatagramFault::kOutOfOrder) << "live: not a new session";
  EXPECT_EQ(s.counters().sessions, 1u);
  // Silent past the watchdog: STO.
  while (s.state() == DriveState::kEnabled) b.Step();
  ASSERT_EQ(s.state(), DriveState::kFault);
  // Restarted: 1, 2, 3, ... from the same address and port.
  std::uint64_t seq = 0;
  const auto restarted = [&](std::uint16_t control) {
    Setpoint sp = b.Make(control, hold);
    sp.sequence = ++seq;
    const DatagramFault f = b.Offer(sp, kBridge);
    b.Step();
    return f;
  };
  EXPECT_EQ(restarted(kControlFaultReset), DatagramFault::kNone);
  EXPECT_EQ(s.counters().sessions, 2u);
  EXPECT_EQ(s.MakeFeedback().answered_sequence, 1u);
  EXPECT_EQ(s.state(), DriveState::kDisabled);
  EXPECT_EQ(restarted(kControlSwitchOn), DatagramFault::kNone);
  EXPECT_EQ(restarted(kSwitchEnable), DatagramFault::kNone);
  EXPECT_EQ(restarted(kOn), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kEnabled);
  EXPECT_EQ(s.drive_force(), hold);
  EXPECT_EQ(s.MakeFeedback().answered_sequence, 4u);
  EXPECT_EQ(s.counters().sessions, 2u) << "one session while it is live";
  // Within the new session the old numbers count again: going back is refused.
  again = b.Make(kOn, hold);
  again.sequence = 3;
  EXPECT_EQ(b.Offer(again, kBridge), DatagramFault::kOutOfOrder);
  // A silence while disabled (no STO) ends a session too.
  b.Period(0);
  ASSERT_EQ(s.state(), DriveState::kDisabled);
  for (int i = 0; i < 6; ++i) b.Step();
  seq = 0;
  EXPECT_EQ(restarted(kControlSwitchOn), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kReady);
  EXPECT_EQ(s.counters().sessions, 3u);
  EXPECT_EQ(s.MakeFeedback().answered_sequence, 1u);
  EXPECT_EQ(s.counters().watchdog_trips, 1u);
  EXPECT_EQ(Count(s, DatagramFault::kOutOfOrder), 2u);
}

// The old rule checked the watchdog only in Step: a setpoint arriving after the timeout but
// before the next Step fed the watchdog, cancelled the STO that was due and kept the torque on.
// Now it trips the STO first.
TEST(DriveSimulatorTest, ASetpointJustAfterTheTimeoutTripsTheStoAndKeepsNoTorque) {
  DriveSimParams p = Params();
  p.watchdog_timeout = 0.0053;  // between 5 and 6 periods
  const Vector6d hold = HoldingForces(p.plant, p.initial_pose);
  // Enabled with torque, then silent: the Step 5 ms after the last setpoint does not trip.
  const auto silent = [&](Bench& b) {
    b.Enable(hold);
    for (int i = 0; i < 10; ++i) b.Period(kOn, hold);
    for (int i = 0; i < 4; ++i) b.Step();  // (the last setpoint's own period was one)
    EXPECT_EQ(b.sim().state(), DriveState::kEnabled);
    EXPECT_EQ(b.sim().drive_force(), hold);
    EXPECT_NEAR(b.now() - b.last_taken(), 5 * p.dt, 1e-12);
  };
  // Within the timeout (5.2 ms): taken, the torque stays on.
  {
    Bench b(p);
    DriveSimulator& s = b.sim();
    silent(b);
    const double t = b.last_taken() + 0.0052;
    EXPECT_EQ(s.OnSetpoint(b.Make(kOn, hold), kBridge, t), DatagramFault::kNone);
    EXPECT_EQ(s.state(), DriveState::kEnabled);
    b.Step();
    EXPECT_EQ(s.state(), DriveState::kEnabled);
    EXPECT_EQ(s.drive_force(), hold);
    EXPECT_EQ(s.counters().watchdog_trips, 0u);
    EXPECT_EQ(s.counters().sessions, 1u);
  }
  // Just after it (5.5 ms), before the Step that would trip: STO at once.
  Bench b(p);
  DriveSimulator& s = b.sim();
  silent(b);
  const double last = b.last_taken();
  const double t = last + 0.0055;
  const std::uint64_t answered = s.MakeFeedback().answered_sequence;
  const Setpoint late = b.Make(kOn, hold);
  EXPECT_EQ(s.OnSetpoint(late, kBridge, t), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kFault);
  EXPECT_TRUE(s.brakes_engaged());
  EXPECT_EQ(s.drive_force(), Vector6d::Zero()) << "torque off at the trip";
  EXPECT_EQ(s.counters().watchdog_trips, 1u);
  EXPECT_EQ(s.counters().sessions, 2u) << "after the silence: a new session";
  EXPECT_EQ(s.MakeFeedback().answered_sequence, late.sequence);
  EXPECT_GT(late.sequence, answered);
  ASSERT_EQ(s.brake_events().size(), 1u);
  const BrakeEvent& e = s.brake_events()[0];
  EXPECT_EQ(e.t, t);
  EXPECT_EQ(e.cause, kStatusStoActive);
  EXPECT_DOUBLE_EQ(e.since_last_setpoint, t - last);
  EXPECT_GT(e.since_last_setpoint, p.watchdog_timeout);
  EXPECT_DOUBLE_EQ(e.previous_step_since, b.now() - last);
  EXPECT_LE(e.previous_step_since, p.watchdog_timeout);
  ExpectAllStatus(s.MakeFeedback(), kStatusStoActive | kStatusFault | kStatusBrakeEngaged,
                  kStatusReady | kStatusEnabled);
  b.Step();
  EXPECT_EQ(s.state(), DriveState::kFault);
  EXPECT_EQ(s.drive_force(), Vector6d::Zero()) << "no force at the next Step";
  EXPECT_EQ(s.MakeFeedback().force, Vector6d::Zero());
  EXPECT_TRUE(s.brakes_engaged());
  EXPECT_EQ(s.counters().watchdog_trips, 1u) << "one trip, not a second one in Step";
  // The bridge goes on asking for torque: nothing without the reset edge.
  for (int i = 0; i < 20; ++i) {
    b.Period(kOn, hold);
    ASSERT_EQ(s.state(), DriveState::kFault);
    ASSERT_EQ(s.drive_force(), Vector6d::Zero());
  }
  EXPECT_EQ(s.counters().watchdog_trips, 1u);
  EXPECT_EQ(s.brake_events().size(), 1u);
}

// The bridge falls silent while the drives are enabled and a foreign sender's setpoint arrives
// before the Step that would trip: the STO first, then the foreigner's session starts from the
// fault; its switch_on|enable|release gives no torque, and it has to go through a fault-reset
// edge, switch on, enable (+ release) over successive setpoints.
TEST(DriveSimulatorTest, AForeignerAfterASilenceStartsFromTheStoAndEnablesStepByStep) {
  DriveSimParams p = Params();
  p.watchdog_timeout = 0.0053;
  Bench b(p);
  DriveSimulator& s = b.sim();
  const Vector6d hold = HoldingForces(p.plant, p.initial_pose);
  const Vector6d theirs = hold + Vector6d::Constant(40.0);
  b.Enable(hold);
  for (int i = 0; i < 10; ++i) b.Period(kOn, hold);
  for (int i = 0; i < 4; ++i) b.Step();  // 5 ms since the last setpoint: no trip yet
  ASSERT_EQ(s.state(), DriveState::kEnabled);
  ASSERT_FALSE(s.brakes_engaged());
  ASSERT_NEAR(b.now() - b.last_taken(), 5 * p.dt, 1e-12);
  std::uint64_t seq = 0;
  const auto foreign = [&](std::uint16_t control, double t) {
    Setpoint sp = b.Make(control, theirs);
    sp.sequence = ++seq;
    return s.OnSetpoint(sp, kOtherBridge, t);
  };
  // 5.5 ms after the bridge's last: the trip, then the foreigner's setpoint, taken.
  EXPECT_EQ(foreign(kOn, b.last_taken() + 0.0055), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kFault);
  EXPECT_TRUE(s.brakes_engaged());
  EXPECT_EQ(s.drive_force(), Vector6d::Zero());
  EXPECT_EQ(s.counters().watchdog_trips, 1u);
  EXPECT_EQ(s.counters().sessions, 2u);
  EXPECT_EQ(s.MakeFeedback().answered_sequence, 1u);
  b.Step();
  EXPECT_EQ(s.state(), DriveState::kFault);
  EXPECT_EQ(s.drive_force(), Vector6d::Zero());
  // Each setpoint one transition, one period apart; torque only at the end.
  struct Want {
    std::uint16_t control;
    DriveState state;
    bool torque;
  };
  const Want steps[] = {
      {kOn, DriveState::kFault, false},
      {kControlFaultReset | kOn, DriveState::kDisabled, false},  // the edge
      {kOn, DriveState::kDisabled, false},                       // everything at once: no
      {kControlSwitchOn, DriveState::kReady, false},
      {kControlSwitchOn | kControlReleaseBrake, DriveState::kReady, false},
      {kSwitchEnable, DriveState::kEnabled, false},
      {kOn, DriveState::kEnabled, true},
  };
  for (const Want& w : steps) {
    EXPECT_EQ(foreign(w.control, b.now()), DatagramFault::kNone) << "control " << w.control;
    b.Step();
    EXPECT_EQ(s.state(), w.state) << "control " << w.control;
    EXPECT_EQ(s.brakes_engaged(), !w.torque) << "control " << w.control;
    EXPECT_EQ(s.drive_force(), w.torque ? theirs : Vector6d::Zero()) << "control " << w.control;
  }
  EXPECT_EQ(s.counters().sessions, 2u);
  EXPECT_EQ(s.counters().fault_resets, 1u);
  EXPECT_EQ(s.counters().watchdog_trips, 1u);
  EXPECT_EQ(s.counters().enables, 2u);
  // The first bridge, back: the foreigner is the bridge served now.
  EXPECT_EQ(b.Send(kControlSwitchOn), DatagramFault::kSource);
  EXPECT_EQ(s.state(), DriveState::kEnabled);
}

// ---------------------------------------------------------------------------------------------
// Watchdog

TEST(DriveSimulatorTest, WatchdogTripsStoExactlyAfterTheTimeout) {
  DriveSimParams p = Params();
  p.watchdog_timeout = 0.0073;  // not a whole number of periods
  Bench b(p);
  DriveSimulator& s = b.sim();
  Vector6d f = HoldingForces(p.plant, p.initial_pose);
  f[0] += 300.0;
  f[3] -= 200.0;
  b.Enable(f);
  for (int i = 0; i < 50; ++i) b.Period(kOn, f);
  ASSERT_EQ(s.state(), DriveState::kEnabled);
  ASSERT_GT(s.legs().rate.cwiseAbs().maxCoeff(), 0.01) << "moving";
  const double last = b.last_taken();
  int steps = 0;
  for (;;) {
    ASSERT_EQ(s.state(), DriveState::kEnabled);
    ASSERT_EQ(s.drive_force(), f);
    const double previous = b.now();
    b.Step();
    ++steps;
    if (s.state() == DriveState::kFault) {
      EXPECT_GT(b.now() - last, p.watchdog_timeout);
      EXPECT_LE(previous - last, p.watchdog_timeout);
      break;
    }
    ASSERT_LE(b.now() - last, p.watchdog_timeout) << "not tripped after the timeout";
  }
  EXPECT_EQ(steps, 7);  // the last setpoint's own period, then 7 more: 8 ms > 7.3 ms
  EXPECT_NEAR(b.now() - last, 8 * p.dt, 1e-12);
  ASSERT_EQ(s.brake_events().size(), 1u);
  const BrakeEvent& e = s.brake_events()[0];
  EXPECT_EQ(e.t, b.now());
  EXPECT_EQ(e.cause, kStatusStoActive);
  EXPECT_DOUBLE_EQ(e.since_last_setpoint, b.now() - last);
  EXPECT_DOUBLE_EQ(e.previous_step_since, b.now() - p.dt - last);
  EXPECT_LE(e.previous_step_since, p.watchdog_timeout);
  EXPECT_GT(e.since_last_setpoint, p.watchdog_timeout);
  EXPECT_EQ(s.drive_force(), Vector6d::Zero()) << "torque off at once";
  EXPECT_TRUE(s.brakes_engaged());
  EXPECT_EQ(s.counters().watchdog_trips, 1u);
  const Feedback fb = s.MakeFeedback();
  EXPECT_EQ(fb.state, DriveState::kFault);
  EXPECT_EQ(fb.force, Vector6d::Zero());
  ExpectAllStatus(fb, kStatusStoActive | kStatusFault | kStatusBrakeEngaged,
                  kStatusReady | kStatusEnabled);

  // Re-enable (a new session after the silence): nothing without the reset edge, then
  // switch-on alone (everything at once does not leave disabled), enable (+ release).
  EXPECT_EQ(s.counters().sessions, 1u);
  for (int i = 0; i < 3; ++i) b.Period(kOn, f);
  EXPECT_EQ(s.state(), DriveState::kFault);
  EXPECT_EQ(s.drive_force(), Vector6d::Zero());
  EXPECT_EQ(s.counters().sessions, 2u);
  b.Period(kControlFaultReset, f);
  EXPECT_EQ(s.state(), DriveState::kDisabled);
  ExpectAllStatus(s.MakeFeedback(), kStatusBrakeEngaged, kStatusStoActive | kStatusFault);
  b.Period(kOn, f);
  EXPECT_EQ(s.state(), DriveState::kDisabled);
  EXPECT_EQ(s.drive_force(), Vector6d::Zero());
  b.Period(kControlSwitchOn, f);
  EXPECT_EQ(s.state(), DriveState::kReady);
  EXPECT_EQ(s.drive_force(), Vector6d::Zero());
  b.Period(kSwitchEnable, f);
  EXPECT_EQ(s.state(), DriveState::kEnabled);
  EXPECT_EQ(s.drive_force(), Vector6d::Zero()) << "brakes still on";
  b.Period(kOn, f);
  EXPECT_FALSE(s.brakes_engaged());
  EXPECT_EQ(s.drive_force(), f);
  EXPECT_EQ(s.counters().watchdog_trips, 1u);
  EXPECT_EQ(s.counters().sessions, 2u);
}

TEST(DriveSimulatorTest, NoWatchdogTripWhileDisabled) {
  Bench b(Params());
  DriveSimulator& s = b.sim();
  for (int i = 0; i < 1000; ++i) b.Step();
  EXPECT_EQ(s.state(), DriveState::kDisabled);
  EXPECT_TRUE(s.brake_events().empty());
  // Switched off by the bridge, then silent: no trip either.
  b.Enable();
  b.Period(0);
  ASSERT_EQ(s.state(), DriveState::kDisabled);
  for (int i = 0; i < 1000; ++i) b.Step();
  EXPECT_EQ(s.state(), DriveState::kDisabled);
  EXPECT_EQ(s.counters().watchdog_trips, 0u);
  EXPECT_TRUE(s.brake_events().empty());
  EXPECT_EQ(s.counters().steps, 2003u);
}

// ---------------------------------------------------------------------------------------------
// Brake model

struct BrakeTrace {
  std::vector<Vector6d> rate;    // legs().rate before the trip step, then after each step
  std::vector<Vector6d> length;  // legs().length, the same
  std::vector<double> t;
  int trip_index = -1;    // index of the trip step's sample
  int locked_index = -1;  // the first sample with locked()
};

// Drives the platform with a force step for `push` s, then goes silent: STO and the brake.
BrakeTrace RunToStop(const DriveSimParams& p, const Vector6d& extra, double push,
                     DriveSimulator** out_sim, Bench* b) {
  DriveSimulator& s = b->sim();
  *out_sim = &s;
  const Vector6d f = HoldingForces(p.plant, p.initial_pose) + extra;
  b->Enable(f);
  const int n = static_cast<int>(std::lround(push / p.dt));
  for (int i = 0; i < n; ++i) b->Period(kOn, f);
  BrakeTrace tr;
  tr.rate.push_back(s.legs().rate);
  tr.length.push_back(s.legs().length);
  tr.t.push_back(b->now());
  for (int i = 0; i < 100000 && !s.locked(); ++i) {
    b->Step();
    tr.rate.push_back(s.legs().rate);
    tr.length.push_back(s.legs().length);
    tr.t.push_back(b->now());
    if (tr.trip_index < 0 && s.state() == DriveState::kFault) {
      tr.trip_index = static_cast<int>(tr.t.size()) - 1;
    }
    if (s.locked()) tr.locked_index = static_cast<int>(tr.t.size()) - 1;
  }
  return tr;
}

// From a moderate and from a fast motion (where the legs' directions change a lot while
// stopping).
class BrakeTest : public ::testing::TestWithParam<double> {};

TEST_P(BrakeTest, StopsEveryLegAtTheBrakeDecelerationThenHoldsStill) {
  DriveSimParams p = Params();
  Bench b(p);
  DriveSimulator* sp = nullptr;
  Vector6d extra;
  extra << 250.0, 100.0, 180.0, 60.0, 130.0, 210.0;
  const BrakeTrace tr = RunToStop(p, GetParam() * extra, 0.2, &sp, &b);
  DriveSimulator& s = *sp;
  ASSERT_GE(tr.trip_index, 1);
  ASSERT_GT(tr.locked_index, tr.trip_index);
  ASSERT_EQ(s.brake_events().size(), 1u);
  const BrakeEvent& e = s.brake_events()[0];
  // Before the trip step: the speed the brake starts from.
  const Vector6d v0 = tr.rate[static_cast<std::size_t>(tr.trip_index - 1)];
  const double speed = v0.cwiseAbs().maxCoeff();
  ASSERT_GT(speed, 0.3 * GetParam()) << "moving fast enough to test the brake";
  EXPECT_EQ(e.leg_speed, speed);
  const double a = p.brake_deceleration;
  double peak = 0.0;
  for (int k = tr.trip_index; k <= tr.locked_index; ++k) {
    const Vector6d& before = tr.rate[static_cast<std::size_t>(k - 1)];
    const Vector6d& after = tr.rate[static_cast<std::size_t>(k)];
    for (int i = 0; i < 6; ++i) {
      EXPECT_LE(std::abs(after[i]), std::abs(before[i]) + 1e-12)
          << "leg " << i << " faster at step " << k - tr.trip_index;
    }
    const double lost = before.cwiseAbs().maxCoeff() - after.cwiseAbs().maxCoeff();
    peak = std::max(peak, lost / p.dt);
    EXPECT_LE(lost, a * p.dt * (1.0 + 1e-9)) << "step " << k - tr.trip_index;
    if (k < tr.locked_index) {
      EXPECT_NEAR(lost, a * p.dt, a * p.dt * 1e-9) << "step " << k - tr.trip_index;
    }
  }
  const double stop_time = tr.t[static_cast<std::size_t>(tr.locked_index)] -
                           tr.t[static_cast<std::size_t>(tr.trip_index)];
  EXPECT_LE(stop_time, speed / a + 2.0 * p.dt);
  EXPECT_GE(stop_time, speed / a - 2.0 * p.dt);
  EXPECT_EQ(tr.rate.back(), Vector6d::Zero());
  // The event agrees with the trace.
  EXPECT_DOUBLE_EQ(e.stop_time, stop_time);
  EXPECT_DOUBLE_EQ(e.stop_wall_time, stop_time);  // periods on time
  EXPECT_NEAR(e.peak_deceleration, peak, 1e-9 * a);
  EXPECT_LE(e.peak_deceleration, a * (1.0 + 1e-9));
  const Vector6d travel =
      (tr.length.back() - tr.length[static_cast<std::size_t>(tr.trip_index - 1)]).cwiseAbs();
  EXPECT_DOUBLE_EQ(e.travel, travel.maxCoeff());
  EXPECT_NEAR(e.travel, speed * speed / (2.0 * a), 0.03 * speed * speed / (2.0 * a));
  // The platform stops along its line of motion: each leg travels in proportion to its speed.
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(travel[i], std::abs(v0[i]) / speed * travel.maxCoeff(), 0.03 * travel.maxCoeff());
  }
  // Locked: exactly still, whatever comes (setpoints are refused in kFault anyway).
  const PlantState held = s.plant_state();
  EXPECT_EQ(held.pose_dot, Vector6d::Zero());
  for (int i = 0; i < 500; ++i) {
    b.Step();
    ASSERT_EQ(s.plant_state().pose, held.pose);
    ASSERT_EQ(s.plant_state().pose_dot, Vector6d::Zero());
    ASSERT_EQ(s.legs().rate, Vector6d::Zero());
    ASSERT_TRUE(s.locked());
  }
  EXPECT_EQ(s.brake_events().size(), 1u);
}

INSTANTIATE_TEST_SUITE_P(DriveSimulatorTest, BrakeTest, ::testing::Values(1.0, 2.0));

// A slow leg set and a high deceleration: locked in the trip step itself.
TEST(DriveSimulatorTest, BrakeFromBelowOneStepOfDecelerationLocksAtOnce) {
  DriveSimParams p = Params();
  p.brake_deceleration = 200.0;
  Bench b(p);
  DriveSimulator* sp = nullptr;
  const BrakeTrace tr = RunToStop(p, Vector6d::Constant(50.0), 0.05, &sp, &b);
  const double speed = tr.rate[static_cast<std::size_t>(tr.trip_index - 1)].cwiseAbs().maxCoeff();
  ASSERT_GT(speed, 0.0);
  ASSERT_LT(speed, p.brake_deceleration * p.dt);
  EXPECT_EQ(tr.locked_index, tr.trip_index);
  ASSERT_EQ(sp->brake_events().size(), 1u);
  EXPECT_EQ(sp->brake_events()[0].stop_time, 0.0);
  EXPECT_EQ(sp->plant_state().pose_dot, Vector6d::Zero());
}

// ---------------------------------------------------------------------------------------------
// Force loop

TEST(DriveSimulatorTest, FirstOrderForceLoopFollowsTheExponential) {
  DriveSimParams p = Params();
  p.force_bandwidth = 25.0;
  Bench b(p);
  DriveSimulator& s = b.sim();
  Vector6d f = HoldingForces(p.plant, p.initial_pose);
  f[1] += 400.0;
  f[4] -= 300.0;
  b.Enable(f);
  EXPECT_EQ(s.drive_force(), Vector6d::Zero());
  for (int n = 1; n <= 200; ++n) {
    b.Period(kOn, f);
    const double expected = 1.0 - std::exp(-2.0 * std::numbers::pi * p.force_bandwidth * p.dt * n);
    for (int i = 0; i < 6; ++i) {
      ASSERT_NEAR(s.drive_force()[i], f[i] * expected, 1e-9 * std::abs(f[i])) << "n " << n;
    }
  }
  // Back to zero when the brake is set: at once, not along the exponential.
  b.Period(kSwitchEnable, f);
  EXPECT_EQ(s.drive_force(), Vector6d::Zero());
  b.Period(kOn, f);
  const double one = 1.0 - std::exp(-2.0 * std::numbers::pi * p.force_bandwidth * p.dt);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(s.drive_force()[i], f[i] * one, 1e-9 * std::abs(f[i]));
}

TEST(DriveSimulatorTest, IdealForceLoopClampsAndIsZeroWhenNotEnabled) {
  DriveSimParams p = Params();
  Bench b(p);
  DriveSimulator& s = b.sim();
  const Vector6d f = HoldingForces(p.plant, p.initial_pose);
  b.Period(kControlSwitchOn, f);
  EXPECT_EQ(s.drive_force(), Vector6d::Zero()) << "ready";
  b.Period(kSwitchEnable, f);
  EXPECT_EQ(s.drive_force(), Vector6d::Zero()) << "enabled, braked";
  b.Period(kOn, f);
  EXPECT_EQ(s.drive_force(), f) << "bandwidth 0: the command exactly";
  EXPECT_EQ(s.MakeFeedback().force, f);
  const double lim = p.plant.leg_force_limit;
  Vector6d huge;
  huge << 1e7, -1e7, lim, -lim, 1e300, 0.5 * lim;
  b.Period(kOn, huge);
  EXPECT_EQ(s.drive_force(), (Vector6d() << lim, -lim, lim, -lim, lim, 0.5 * lim).finished());
  b.Period(kControlSwitchOn, huge);
  EXPECT_EQ(s.drive_force(), Vector6d::Zero());
  // With a bandwidth the clamped command is approached, never passed.
  DriveSimParams q = p;
  q.force_bandwidth = 100.0;
  Bench c(q);
  c.Enable(huge);
  for (int i = 0; i < 300; ++i) {
    c.Period(kOn, huge);
    ASSERT_LE(c.sim().drive_force().cwiseAbs().maxCoeff(), lim);
  }
  EXPECT_NEAR(c.sim().drive_force()[0], lim, 1e-6 * lim);
  EXPECT_NEAR(c.sim().drive_force()[1], -lim, 1e-6 * lim);
}

// ---------------------------------------------------------------------------------------------
// Ideal path identity (what makes lockstep over UDP equal stewart-sim)

TEST(DriveSimulatorTest, IdealPathIsBitIdenticalToThePlantStep) {
  DriveSimParams p = Params();
  p.disturbance.force_B = {12.0, -7.0, 30.0};
  p.disturbance.torque_B = {1.0, 0.5, -2.0};
  Bench b(p);
  DriveSimulator& s = b.sim();
  b.Enable();
  PlantState x;
  x.pose = p.initial_pose;
  LegKinematics legs;
  CalcLegKinematics(p.plant.geometry, x.pose, &legs);
  EXPECT_EQ(s.plant_state().pose, x.pose) << "braked while enabling";
  const Vector6d hold = HoldingForces(p.plant, p.initial_pose);
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int n = 0; n < 2000; ++n) {
    Vector6d f = hold;
    for (int i = 0; i < 6; ++i) {
      f[i] += 300.0 * std::sin(0.01 * n + i) + 50.0 * u(rng);
    }
    if (n % 97 == 0) f[n % 6] = 9000.0;  // beyond the limit now and then
    b.Period(kOn, f);
    x = StepPlantRk4(p.plant, x, legs, ApplyLegForceLimits(p.plant, f, nullptr), p.disturbance,
                     p.dt);
    CalcLegKinematics(p.plant.geometry, x.pose, &legs);
    const LegMeasurement m = MeasureLegs(legs, x);
    ASSERT_EQ(s.plant_state().pose, x.pose) << "n " << n;
    ASSERT_EQ(s.plant_state().pose_dot, x.pose_dot) << "n " << n;
    ASSERT_EQ(s.legs().length, m.length) << "n " << n;
    ASSERT_EQ(s.legs().rate, m.rate) << "n " << n;
    const Feedback fb = s.MakeFeedback();
    ASSERT_EQ(fb.position, m.length);
    ASSERT_EQ(fb.velocity, m.rate);
  }
  EXPECT_GT((s.plant_state().pose - p.initial_pose).norm(), 1e-3) << "it moved";
}

// ---------------------------------------------------------------------------------------------
// Encoder quantisation

TEST(DriveSimulatorTest, EncoderPositionsAreWholeCountsWithinHalfACount) {
  DriveSimParams p = Params();
  p.encoder_resolution = 7.3e-6;  // an awkward count
  Bench b(p);
  DriveSimulator& s = b.sim();
  Vector6d f = HoldingForces(p.plant, p.initial_pose);
  f[2] += 150.0;
  b.Enable(f);
  const double res = p.encoder_resolution;
  int distinct = 0;
  double previous = 0.0;
  for (int n = 0; n < 500; ++n) {
    b.Period(kOn, f);
    const Feedback fb = s.MakeFeedback();
    for (int i = 0; i < 6; ++i) {
      const double counts = fb.position[i] / res;
      ASSERT_NEAR(counts, std::round(counts), 1e-6) << "n " << n << " leg " << i;
      ASSERT_LE(std::abs(fb.position[i] - s.legs().length[i]), 0.5 * res * (1.0 + 1e-9));
    }
    EXPECT_EQ(fb.velocity, s.legs().rate);
    if (fb.position[2] != previous) ++distinct;
    previous = fb.position[2];
  }
  EXPECT_GT(distinct, 50) << "the positions move through many counts";
}

// ---------------------------------------------------------------------------------------------
// Position mode

// The PD loop settles where kp·(setpoint − L) holds the platform up: 1 mm up, less the sag of
// the holding force over kp; with gravity compensated (a disturbance of m·g up) on the setpoint.
TEST(DriveSimulatorTest, PositionModeConvergesToAMillimetreStep) {
  for (bool compensated : {false, true}) {
    DriveSimParams p = Params();
    if (compensated)
      p.disturbance.force_B = {0.0, 0.0, p.plant.inertia.mass * p.plant.inertia.gravity};
    Bench b(p);
    DriveSimulator& s = b.sim();
    const Vector6d target = s.legs().length + Vector6d::Constant(0.001);
    b.Enable(target, SetpointKind::kPosition);
    for (int n = 0; n < 1000; ++n) {
      b.Period(kOn, target, SetpointKind::kPosition);
      ASSERT_EQ(s.state(), DriveState::kEnabled) << "n " << n;
    }
    EXPECT_LT(s.legs().rate.cwiseAbs().maxCoeff(), 1e-6);
    const Vector6d sag =
        compensated ? Vector6d::Zero()
                    : Vector6d(HoldingForces(p.plant, s.plant_state().pose) / p.position_kp);
    EXPECT_LT((s.legs().length - (target - sag)).cwiseAbs().maxCoeff(), 1e-6)
        << "compensated " << compensated;
    if (compensated) {
      EXPECT_LT((s.legs().length - target).cwiseAbs().maxCoeff(), 0.0005);
    } else {
      EXPECT_GT(sag.minCoeff(), 0.0);  // holding up, so below the setpoint
    }
    for (std::uint16_t st : s.MakeFeedback().status) EXPECT_EQ(st & kStatusFollowingError, 0);
  }
}

TEST(DriveSimulatorTest, PositionModeFarFromTheSetpointTripsFollowingError) {
  DriveSimParams p = Params();
  Bench b(p);
  DriveSimulator& s = b.sim();
  Vector6d target = s.legs().length;
  target[3] += 0.05;
  b.Enable(target, SetpointKind::kPosition);
  b.Period(kOn, target, SetpointKind::kPosition);
  EXPECT_EQ(s.state(), DriveState::kFault);
  EXPECT_EQ(s.drive_force(), Vector6d::Zero());
  const Feedback fb = s.MakeFeedback();
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ((fb.status[i] & kStatusFollowingError) != 0, i == 3) << "drive " << i;
    EXPECT_NE(fb.status[i] & kStatusFault, 0);
  }
  ASSERT_EQ(s.brake_events().size(), 1u);
  EXPECT_EQ(s.brake_events()[0].cause, kStatusFollowingError);
  EXPECT_EQ(s.counters().watchdog_trips, 0u);
}

// ---------------------------------------------------------------------------------------------
// Thermal

TEST(DriveSimulatorTest, OverTemperatureTripsWhenTheI2tModelSaysAndResetWaitsForCooling) {
  DriveSimParams p = Params();
  const Vector6d f = HoldingForces(p.plant, p.initial_pose);  // the platform stays put
  ASSERT_LT(f.maxCoeff() - f.minCoeff(), 1e-9 * f.maxCoeff()) << "symmetric: equal forces";
  const double r = 1.5;
  p.continuous_force = f.cwiseAbs().maxCoeff() / r;
  p.thermal_time_constant = 2.0;
  Bench b(p);
  DriveSimulator& s = b.sim();
  b.Enable(f);
  const double t0 = b.now();
  while (s.state() == DriveState::kEnabled && b.now() - t0 < 10.0) b.Period(kOn, f);
  ASSERT_EQ(s.state(), DriveState::kFault);
  // h(t) = r²(1 − exp(−t/τ)) reaches 1 at t = −τ·ln(1 − 1/r²).
  const double predicted = -p.thermal_time_constant * std::log(1.0 - 1.0 / (r * r));
  EXPECT_NEAR(b.now() - t0, predicted, 2.0 * p.dt);
  ASSERT_EQ(s.brake_events().size(), 1u);
  EXPECT_EQ(s.brake_events()[0].cause, kStatusOverTemperature);
  EXPECT_EQ(s.drive_force(), Vector6d::Zero());
  ExpectAllStatus(s.MakeFeedback(), kStatusOverTemperature | kStatusFault | kStatusStoActive, 0);
  // Still hot: a reset edge is refused.
  EXPECT_EQ(b.Send(kControlFaultReset), DatagramFault::kNone);
  EXPECT_EQ(s.state(), DriveState::kFault);
  EXPECT_EQ(s.counters().fault_resets, 0u);
  // Torque off, it cools as exp(−t/τ) from just above 1: below within r² periods.
  int periods = 0;
  while (s.state() == DriveState::kFault && periods < 100) {
    b.Period(0);
    ++periods;
    EXPECT_EQ(b.Send(kControlFaultReset), DatagramFault::kNone);
  }
  EXPECT_EQ(s.state(), DriveState::kDisabled);
  EXPECT_LE(periods, 2 * static_cast<int>(std::ceil(r * r)));
  ExpectAllStatus(s.MakeFeedback(), kStatusBrakeEngaged, kStatusOverTemperature | kStatusFault);
}

// ---------------------------------------------------------------------------------------------
// Property: hostile setpoint streams

TEST(DriveSimulatorTest, RandomHostileSetpointStreamsKeepTheDrivesSafe) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int trips_checked = 0, enabled_steps = 0, torque_setpoints = 0;
  for (int run = 0; run < 12; ++run) {
    DriveSimParams p = Params();
    p.force_bandwidth = run % 3 == 0 ? 0.0 : 50.0 * (run % 3);
    p.encoder_resolution = run % 2 == 0 ? 0.0 : 1e-5;
    Bench b(p);
    DriveSimulator& s = b.sim();
    const Vector6d hold = HoldingForces(p.plant, p.initial_pose);
    const double lim = p.plant.leg_force_limit;
    std::uint64_t seq = 0;
    std::uint64_t served = kBridge;  // the sender of the newest setpoint taken
    int silent = 0;                  // periods left without setpoints
    for (int n = 0; n < 4000; ++n) {
      if (silent > 0) {
        --silent;
      } else if (u(rng) < 0.01) {
        silent = static_cast<int>(u(rng) * 15.0);  // sometimes beyond the 5 ms watchdog
      } else {
        const int count = static_cast<int>(u(rng) * 3.0);
        for (int j = 0; j < count; ++j) {
          Setpoint sp;
          const double q = u(rng);
          sp.kind = q < 0.85 ? SetpointKind::kForce : SetpointKind::kPosition;
          sp.platform_id = u(rng) < 0.02 ? p.platform_id + 1 : p.platform_id;
          sp.period_ns = u(rng) < 0.02 ? PeriodNs(p) + 1000 : PeriodNs(p);
          const double qs = u(rng);
          sp.sequence = qs < 0.8    ? ++seq
                        : qs < 0.9  ? seq
                        : qs < 0.95 ? (seq > 5 ? seq - 5 : 0)
                                    : (seq += 1 + static_cast<std::uint64_t>(u(rng) * 10.0));
          const double qf = u(rng);
          const std::uint64_t fs = s.feedback_sequence();
          sp.feedback_sequence = qf < 0.85   ? fs
                                 : qf < 0.9  ? fs + 1 + static_cast<std::uint64_t>(u(rng) * 3)
                                 : qf < 0.95 ? (fs > 20 ? fs - 20 : 0)
                                             : 0;
          const double qc = u(rng);
          sp.control = qc < 0.7   ? kOn
                       : qc < 0.8 ? std::uint16_t{kControlFaultReset}
                       : qc < 0.85
                           ? kSwitchEnable
                           : static_cast<std::uint16_t>(static_cast<std::uint16_t>(u(rng) * 256.0) &
                                                        kControlKnownBits);
          if (sp.kind == SetpointKind::kForce) {
            sp.value = hold;
            for (int i = 0; i < 6; ++i) sp.value[i] += 800.0 * (2.0 * u(rng) - 1.0);
            const double qv = u(rng);
            if (qv < 0.03) sp.value[static_cast<int>(u(rng) * 6)] = 1e300;
            if (qv > 0.97) sp.value[static_cast<int>(u(rng) * 6)] = -3e9;
          } else {
            sp.value = s.legs().length;
            for (int i = 0; i < 6; ++i) sp.value[i] += 0.01 * (2.0 * u(rng) - 1.0);
            if (u(rng) < 0.05) sp.value[static_cast<int>(u(rng) * 6)] = 1e300;
          }
          const std::uint64_t source = u(rng) < 0.03 ? kOtherBridge : kBridge;
          const bool on = s.state() == DriveState::kReady || s.state() == DriveState::kEnabled;
          const bool expired = b.now() - b.last_taken() > p.watchdog_timeout;
          const std::uint64_t trips = s.counters().watchdog_trips;
          const std::uint64_t sessions = s.counters().sessions;
          const DatagramFault f = b.Offer(sp, source);
          // The watchdog first: a setpoint after the timeout trips the drives before it counts.
          if (on && expired) {
            ASSERT_EQ(s.state(), DriveState::kFault) << "run " << run << " n " << n;
            ASSERT_TRUE(s.brakes_engaged());
            ASSERT_EQ(s.counters().watchdog_trips, trips + 1);
          } else {
            ASSERT_EQ(s.counters().watchdog_trips, trips) << "run " << run << " n " << n;
          }
          // One bridge while it is live; after a silence, anyone.
          ASSERT_EQ(f == DatagramFault::kSource, !expired && source != served)
              << "run " << run << " n " << n;
          // Torque only from feedback the drives sent within the watchdog.
          if (f == DatagramFault::kNone && (sp.control & kControlReleaseBrake) != 0) {
            ASSERT_NE(sp.feedback_sequence, 0u) << "run " << run << " n " << n;
            ASSERT_LE(sp.feedback_sequence, fs);
            ASSERT_LE(static_cast<double>(fs - sp.feedback_sequence) * p.dt, p.watchdog_timeout);
          }
          if (f == DatagramFault::kNone) served = source;
          // A session opens after a silence only, from the fault or disabled, braked.
          ASSERT_EQ(s.counters().sessions, sessions + (f == DatagramFault::kNone && expired))
              << "run " << run << " n " << n;
          if (s.counters().sessions != sessions) {
            ASSERT_NE(s.state(), DriveState::kEnabled) << "run " << run << " n " << n;
            ASSERT_TRUE(s.brakes_engaged());
          }
          if (f == DatagramFault::kNone && !s.brakes_engaged()) ++torque_setpoints;
        }
      }
      const DriveState before = s.state();
      const bool switched_on = before == DriveState::kReady || before == DriveState::kEnabled;
      const std::uint64_t trips = s.counters().watchdog_trips;
      b.Step();
      const double gap = b.now() - b.last_taken();
      if (switched_on && gap > p.watchdog_timeout) {
        ASSERT_EQ(s.state(), DriveState::kFault) << "run " << run << " n " << n;
        ASSERT_EQ(s.counters().watchdog_trips, trips + 1);
        ++trips_checked;
      } else {
        ASSERT_EQ(s.counters().watchdog_trips, trips) << "run " << run << " n " << n;
      }
      const Vector6d& force = s.drive_force();
      ASSERT_TRUE(force.allFinite()) << "run " << run << " n " << n;
      ASSERT_LE(force.cwiseAbs().maxCoeff(), lim);
      if (!force.isZero(0.0)) {
        ASSERT_EQ(s.state(), DriveState::kEnabled) << "run " << run << " n " << n;
        ASSERT_FALSE(s.brakes_engaged());
        ++enabled_steps;
      }
      ASSERT_TRUE(s.plant_state().pose.allFinite()) << "run " << run << " n " << n;
      ASSERT_TRUE(s.plant_state().pose_dot.allFinite());
      ASSERT_TRUE(s.legs().length.allFinite());
      ASSERT_TRUE(s.legs().rate.allFinite());
      const Feedback fb = s.MakeFeedback();
      ASSERT_TRUE(fb.position.allFinite() && fb.velocity.allFinite() && fb.force.allFinite());
      ASSERT_EQ(fb.force, force);
    }
    const auto& c = s.counters();
    EXPECT_EQ(c.steps, 4000u);
    EXPECT_GT(c.setpoints.refused(), 0u);
    EXPECT_GT(c.setpoints.taken(), 0u);
  }
  EXPECT_GT(trips_checked, 20) << "the streams exercised the watchdog";
  EXPECT_GT(enabled_steps, 1000) << "and the drives were on for a while";
  EXPECT_GT(torque_setpoints, 1000) << "torque was asked for and taken";
}

// ---------------------------------------------------------------------------------------------
// Parameters

TEST(DriveSimulatorTest, ValidateRejectsBadParametersNamingTheField) {
  EXPECT_NO_THROW(ValidateDriveSimParams(Params()));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const auto expect_bad = [](const std::string& field,
                             const std::function<void(DriveSimParams&)>& edit) {
    DriveSimParams p = Params();
    edit(p);
    try {
      ValidateDriveSimParams(p);
      ADD_FAILURE() << field << ": accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
    EXPECT_THROW(DriveSimulator{p}, std::invalid_argument) << field;
  };
  for (double bad : {nan, inf, -1.0, 0.0}) {
    expect_bad("dt", [=](DriveSimParams& p) { p.dt = bad; });
    expect_bad("watchdog_timeout", [=](DriveSimParams& p) { p.watchdog_timeout = bad; });
    expect_bad("brake_deceleration", [=](DriveSimParams& p) { p.brake_deceleration = bad; });
    expect_bad("position_kp", [=](DriveSimParams& p) { p.position_kp = bad; });
    expect_bad("following_error_limit", [=](DriveSimParams& p) { p.following_error_limit = bad; });
    expect_bad("continuous_force", [=](DriveSimParams& p) { p.continuous_force = bad; });
    expect_bad("thermal_time_constant", [=](DriveSimParams& p) { p.thermal_time_constant = bad; });
  }
  for (double bad : {nan, inf, -1.0}) {
    expect_bad("force_bandwidth", [=](DriveSimParams& p) { p.force_bandwidth = bad; });
    expect_bad("encoder_resolution", [=](DriveSimParams& p) { p.encoder_resolution = bad; });
    expect_bad("position_kd", [=](DriveSimParams& p) { p.position_kd = bad; });
  }
  expect_bad("watchdog_timeout", [](DriveSimParams& p) { p.watchdog_timeout = 0.5 * p.dt; });
  expect_bad("dt", [](DriveSimParams& p) { p.dt = 0.2; });
  expect_bad("encoder_resolution", [](DriveSimParams& p) { p.encoder_resolution = 0.05; });
  expect_bad("initial_pose", [=](DriveSimParams& p) { p.initial_pose[3] = nan; });
  // Zero is fine where it means "ideal" or "none".
  DriveSimParams ok = Params();
  ok.force_bandwidth = 0.0;
  ok.encoder_resolution = 0.0;
  ok.position_kd = 0.0;
  ok.watchdog_timeout = ok.dt;
  EXPECT_NO_THROW(ValidateDriveSimParams(ok));
}

}  // namespace
}  // namespace stewart::drive
