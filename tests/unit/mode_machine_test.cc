#include "common/plant/mode_machine.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <random>
#include <sstream>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "tests/unit/test_util.h"

namespace stewart {
namespace {

ModeParams Params() {
  ModeParams p;
  p.park_pose << 0, 0, 0.4, 0, 0, 0;
  p.engage_duration = 1.0;
  p.park_duration = 1.0;
  p.fallback_duration = 2.0;
  p.startup_timeout = 0.5;
  return p;
}

ModeInputs At(double t, const Vector6d& pose, ModeRequest req = ModeRequest::kNone,
              bool fresh = true) {
  ModeInputs in;
  in.t = t;
  in.request = req;
  in.pose = pose;
  in.command_received = fresh;
  in.command_fresh = fresh;
  return in;
}

TEST(ModeMachineTest, PowerUpIdleEngageEngagedParkIdle) {
  const ModeParams p = Params();
  ModeMachineState s = InitialModeState(p);
  EXPECT_EQ(s.mode, PlatformMode::kPowerUp);
  ModeOutputs o = StepModeMachine(p, At(0.0, p.park_pose, ModeRequest::kNone, false), &s);
  EXPECT_EQ(s.mode, PlatformMode::kIdle);
  EXPECT_EQ(o.source, ForceSource::kBrakes);
  o = StepModeMachine(p, At(0.1, p.park_pose, ModeRequest::kEngage), &s);
  EXPECT_EQ(s.mode, PlatformMode::kEngaging);
  EXPECT_EQ(o.source, ForceSource::kRemote);
  StepModeMachine(p, At(0.6, p.park_pose), &s);
  EXPECT_EQ(s.mode, PlatformMode::kEngaging);
  StepModeMachine(p, At(1.1, p.park_pose), &s);
  EXPECT_EQ(s.mode, PlatformMode::kEngaged);
  StepModeMachine(p, At(2.0, p.park_pose, ModeRequest::kPark), &s);
  EXPECT_EQ(s.mode, PlatformMode::kParking);
  // Not idle before park_duration, nor while not settled.
  StepModeMachine(p, At(2.5, p.park_pose), &s);
  EXPECT_EQ(s.mode, PlatformMode::kParking);
  Vector6d away = p.park_pose;
  away[kZ] += 0.01;
  StepModeMachine(p, At(3.2, away), &s);
  EXPECT_EQ(s.mode, PlatformMode::kParking);
  o = StepModeMachine(p, At(3.3, p.park_pose), &s);
  EXPECT_EQ(s.mode, PlatformMode::kIdle);
  EXPECT_EQ(o.source, ForceSource::kBrakes);
  EXPECT_EQ(s.faults, 0u);
}

TEST(ModeMachineTest, StaleCommandsFaultAndParkLocallyUntilReset) {
  ModeParams p = Params();
  p.start_engaged = true;
  ModeMachineState s = InitialModeState(p);
  Vector6d pose = p.park_pose;
  pose[kZ] = 0.55;
  StepModeMachine(p, At(0.0, pose), &s);
  EXPECT_EQ(s.mode, PlatformMode::kEngaged);
  ModeOutputs o = StepModeMachine(p, At(0.5, pose, ModeRequest::kNone, /*fresh=*/false), &s);
  EXPECT_EQ(s.mode, PlatformMode::kFault);
  EXPECT_TRUE(s.faults & kFaultCommandTimeout);
  EXPECT_EQ(o.source, ForceSource::kLocal);
  // The local reference ramps from where the fault happened to the park pose.
  EXPECT_NEAR(o.local_reference.pose[kZ], 0.55, 1e-12);
  o = StepModeMachine(p, At(1.5, pose, ModeRequest::kNone, false), &s);
  EXPECT_NEAR(o.local_reference.pose[kZ], 0.475, 1e-12);  // halfway: σ(0.5) = 0.5
  EXPECT_LT(o.local_reference.pose_dot[kZ], 0.0);
  // Commands coming back do not clear a latched fault.
  StepModeMachine(p, At(2.0, pose, ModeRequest::kNone, true), &s);
  EXPECT_EQ(s.mode, PlatformMode::kFault);
  // Parked and settled: brakes, fault still latched; a reset then returns to idle.
  o = StepModeMachine(p, At(2.6, p.park_pose, ModeRequest::kNone, false), &s);
  EXPECT_EQ(o.source, ForceSource::kBrakes);
  EXPECT_TRUE(s.faults & kFaultCommandTimeout);
  StepModeMachine(p, At(2.7, p.park_pose, ModeRequest::kReset, false), &s);
  EXPECT_EQ(s.mode, PlatformMode::kIdle);
  EXPECT_EQ(s.faults, 0u);
}

// "No command within startup_timeout of engaging": timed from the engage, so reaching ENGAGED
// or parking before the first command does not restart it (it did: a silent controller then
// faulted engage_duration + startup_timeout after the engage).
TEST(ModeMachineTest, NeverStartedIsTimedFromTheEngageNotFromTheLastModeChange) {
  ModeParams p = Params();
  p.startup_timeout = 1.5;  // beyond engage_duration (1 s)
  for (const bool park : {false, true}) {
    ModeMachineState s = InitialModeState(p);
    StepModeMachine(p, At(0.0, p.park_pose, ModeRequest::kNone, false), &s);
    StepModeMachine(p, At(0.1, p.park_pose, ModeRequest::kEngage, false), &s);
    StepModeMachine(p, At(1.1, p.park_pose, ModeRequest::kNone, false), &s);
    ASSERT_EQ(s.mode, PlatformMode::kEngaged);
    if (park) {
      StepModeMachine(p, At(1.3, p.park_pose, ModeRequest::kPark, false), &s);
      ASSERT_EQ(s.mode, PlatformMode::kParking);
    }
    StepModeMachine(p, At(1.55, p.park_pose, ModeRequest::kNone, false), &s);
    EXPECT_NE(s.mode, PlatformMode::kFault) << park;  // 1.45 s after the engage
    StepModeMachine(p, At(1.65, p.park_pose, ModeRequest::kNone, false), &s);
    EXPECT_EQ(s.mode, PlatformMode::kFault) << park;  // 1.55 s after it
    EXPECT_EQ(s.faults, kFaultNeverStarted) << park;
  }
}

// ESTOP and FAULT: "the local law brings the platform to park_pose over fallback_duration, then
// the brakes hold it" until a reset, whatever the pose reads afterwards (a pose read outside
// the settle band released them onto the local law again).
TEST(ModeMachineTest, BrakesHoldOnceParkedWhateverThePoseReadsUntilAReset) {
  const ModeParams p = Params();
  ModeMachineState s = InitialModeState(p);
  s.mode = PlatformMode::kEngaged;
  s.command_seen = true;
  StepModeMachine(p, At(1.0, p.park_pose, ModeRequest::kEStop), &s);
  ASSERT_EQ(s.mode, PlatformMode::kEStop);
  EXPECT_EQ(StepModeMachine(p, At(2.0, p.park_pose), &s).source, ForceSource::kLocal);
  EXPECT_EQ(StepModeMachine(p, At(3.0, p.park_pose), &s).source, ForceSource::kBrakes);
  Vector6d off = p.park_pose;
  off[2] += 0.1;  // far outside the settle band: a sensor glitch, or a sagging leg
  for (double t = 3.1; t < 4.0; t += 0.1) {
    EXPECT_EQ(StepModeMachine(p, At(t, off), &s).source, ForceSource::kBrakes) << t;
  }
  // Braked: the reset is accepted, and IDLE holds on the brakes too.
  EXPECT_EQ(StepModeMachine(p, At(4.0, off, ModeRequest::kReset), &s).source, ForceSource::kBrakes);
  EXPECT_EQ(s.mode, PlatformMode::kIdle);
  EXPECT_EQ(s.faults, 0u);
}

TEST(ModeMachineTest, NeverStartedAndBadCommandAndSensingFaults) {
  const ModeParams p = Params();
  ModeMachineState s = InitialModeState(p);
  StepModeMachine(p, At(0.0, p.park_pose, ModeRequest::kEngage, false), &s);
  StepModeMachine(p, At(0.0, p.park_pose, ModeRequest::kEngage, false), &s);
  EXPECT_EQ(s.mode, PlatformMode::kEngaging);
  StepModeMachine(p, At(0.4, p.park_pose, ModeRequest::kNone, false), &s);
  EXPECT_EQ(s.mode, PlatformMode::kEngaging);  // within startup_timeout
  StepModeMachine(p, At(0.6, p.park_pose, ModeRequest::kNone, false), &s);
  EXPECT_EQ(s.mode, PlatformMode::kFault);
  EXPECT_TRUE(s.faults & kFaultNeverStarted);

  ModeMachineState b = InitialModeState(p);
  b.mode = PlatformMode::kEngaged;
  ModeInputs in = At(1.0, p.park_pose);
  in.command_bad = true;
  StepModeMachine(p, in, &b);
  EXPECT_TRUE(b.faults & kFaultBadCommand);

  ModeMachineState f = InitialModeState(p);
  f.mode = PlatformMode::kEngaged;
  in = At(1.0, p.park_pose);
  in.sensing_ok = false;
  const ModeOutputs o = StepModeMachine(p, in, &f);
  EXPECT_EQ(f.mode, PlatformMode::kFault);
  EXPECT_TRUE(f.faults & kFaultForwardKinematics);
  EXPECT_EQ(o.source, ForceSource::kBrakes);
}

// IEC 60204-1 category 1: the e-stop brings the platform to the park pose on the local law,
// then the brakes hold it; a reset is taken only then.
TEST(ModeMachineTest, EStopParksOnTheLocalLawThenBrakesAndResetsOnlyBraked) {
  ModeParams p = Params();
  p.start_engaged = true;
  ModeMachineState s = InitialModeState(p);
  Vector6d pose = p.park_pose;
  pose[kX] = 0.1;
  ModeOutputs o = StepModeMachine(p, At(1.0, pose, ModeRequest::kEStop), &s);
  EXPECT_EQ(s.mode, PlatformMode::kEStop);
  EXPECT_EQ(o.source, ForceSource::kLocal);
  EXPECT_EQ(o.local_reference.pose, pose);  // the ramp starts where it stopped
  EXPECT_EQ(o.local_reference.pose_dot, Vector6d::Zero());
  EXPECT_TRUE(s.faults & kFaultEStop);
  o = StepModeMachine(p, At(2.0, pose, ModeRequest::kReset, false), &s);
  EXPECT_EQ(s.mode, PlatformMode::kEStop) << "a reset before the brakes hold is not taken";
  EXPECT_NEAR(o.local_reference.pose[kX], 0.05, 1e-12);  // halfway to park
  o = StepModeMachine(p, At(3.1, p.park_pose, ModeRequest::kNone, false), &s);
  EXPECT_EQ(o.source, ForceSource::kBrakes);
  EXPECT_TRUE(s.faults & kFaultEStop);
  StepModeMachine(p, At(3.2, p.park_pose, ModeRequest::kReset, false), &s);
  EXPECT_EQ(s.mode, PlatformMode::kIdle);
  EXPECT_EQ(s.faults, 0u);
}

// After a forward-kinematics failure the brakes hold, even once sensing is back (no local law
// on a pose that was lost), until a reset; the reset parks on the local law from there.
TEST(ModeMachineTest, ForwardKinematicsFaultHoldsTheBrakesUntilResetThenParksLocally) {
  ModeParams p = Params();
  p.start_engaged = true;
  ModeMachineState s = InitialModeState(p);
  Vector6d pose = p.park_pose;
  pose[kZ] = 0.55;
  StepModeMachine(p, At(0.0, pose), &s);
  ModeInputs lost = At(0.001, pose);
  lost.sensing_ok = false;
  EXPECT_EQ(StepModeMachine(p, lost, &s).source, ForceSource::kBrakes);
  EXPECT_EQ(s.mode, PlatformMode::kFault);
  for (double t = 0.002; t < 5.0; t += 0.1) {
    const ModeOutputs o = StepModeMachine(p, At(t, pose, ModeRequest::kNone, false), &s);
    ASSERT_EQ(o.source, ForceSource::kBrakes) << "t = " << t;
    ASSERT_EQ(s.mode, PlatformMode::kFault);
  }
  ModeOutputs o = StepModeMachine(p, At(5.0, pose, ModeRequest::kReset, false), &s);
  EXPECT_EQ(s.mode, PlatformMode::kParking);
  EXPECT_EQ(o.source, ForceSource::kLocal);
  EXPECT_EQ(s.faults, 0u);
  EXPECT_EQ(o.local_reference.pose, pose);
  StepModeMachine(p, At(6.1, p.park_pose, ModeRequest::kNone, false), &s);
  EXPECT_EQ(s.mode, PlatformMode::kIdle);
}

// A controlled stop (SIGTERM, end of a run) parks on the local law whatever the controller does,
// and no engage is taken while it lasts.
TEST(ModeMachineTest, StopParksOnTheLocalLawAndRefusesEngage) {
  ModeParams p = Params();
  p.start_engaged = true;
  ModeMachineState s = InitialModeState(p);
  Vector6d pose = p.park_pose;
  pose[kZ] = 0.55;
  ModeInputs in = At(1.0, pose);
  in.stop = true;
  ModeOutputs o = StepModeMachine(p, in, &s);
  EXPECT_EQ(s.mode, PlatformMode::kParking);
  EXPECT_EQ(o.source, ForceSource::kLocal);
  in = At(1.5, pose, ModeRequest::kNone, /*fresh=*/false);  // controller gone: no fault
  in.stop = true;
  o = StepModeMachine(p, in, &s);
  EXPECT_EQ(s.mode, PlatformMode::kParking);
  EXPECT_NEAR(o.local_reference.pose[kZ], 0.475, 1e-12);
  in = At(2.1, p.park_pose, ModeRequest::kNone, false);
  in.stop = true;
  o = StepModeMachine(p, in, &s);
  EXPECT_EQ(s.mode, PlatformMode::kIdle);
  EXPECT_EQ(o.source, ForceSource::kBrakes);
  in = At(2.2, p.park_pose, ModeRequest::kEngage);
  in.stop = true;
  StepModeMachine(p, in, &s);
  EXPECT_EQ(s.mode, PlatformMode::kIdle);
  EXPECT_EQ(s.faults, 0u);
}

// The drives reporting STO or a fault (or silent): the brakes hold at once, in any mode, and
// stay on while the drives are not ok (a RESET then is not taken) and after they recover,
// until a RESET: that parks on the local law from where the brakes stopped it, then IDLE.
TEST(ModeMachineTest, DriveFaultHoldsTheBrakesUntilResetWithTheDrivesOkThenParksLocally) {
  ModeParams p = Params();
  p.start_engaged = true;
  ModeMachineState s = InitialModeState(p);
  Vector6d pose = p.park_pose;
  pose[kZ] = 0.55;
  StepModeMachine(p, At(0.0, pose), &s);
  ASSERT_EQ(s.mode, PlatformMode::kEngaged);
  ModeInputs in = At(0.001, pose);
  in.drives_ok = false;
  ModeOutputs o = StepModeMachine(p, in, &s);
  EXPECT_EQ(s.mode, PlatformMode::kFault);
  EXPECT_EQ(s.faults, kFaultDrive);
  EXPECT_EQ(o.source, ForceSource::kBrakes);
  EXPECT_TRUE(o.changed);
  // Still not ok, commands fresh or not, parked or not, RESET or not: brakes, nothing changes.
  int i = 0;
  for (double t = 0.002; t < 5.0; t += 0.1, ++i) {
    in = At(t, i % 2 == 0 ? pose : p.park_pose,
            i % 3 == 0 ? ModeRequest::kReset : ModeRequest::kNone, i % 2 == 0);
    in.drives_ok = false;
    o = StepModeMachine(p, in, &s);
    ASSERT_EQ(o.source, ForceSource::kBrakes) << "t = " << t;
    ASSERT_EQ(s.mode, PlatformMode::kFault);
    ASSERT_EQ(s.faults, kFaultDrive);
    ASSERT_FALSE(o.changed) << "t = " << t;
  }
  // Drives back, no RESET: still the brakes (latched), never the local law.
  for (double t = 5.0; t < 9.0; t += 0.1) {
    o = StepModeMachine(p, At(t, pose, ModeRequest::kNone, false), &s);
    ASSERT_EQ(o.source, ForceSource::kBrakes) << "t = " << t;
    ASSERT_EQ(s.faults, kFaultDrive);
  }
  o = StepModeMachine(p, At(9.0, pose, ModeRequest::kReset, false), &s);
  EXPECT_EQ(s.mode, PlatformMode::kParking);
  EXPECT_TRUE(s.local_parking);
  EXPECT_EQ(o.source, ForceSource::kLocal);
  EXPECT_EQ(s.faults, 0u);
  EXPECT_EQ(o.local_reference.pose, pose);  // from where the brakes held it
  EXPECT_EQ(o.local_reference.pose_dot, Vector6d::Zero());
  // No command needed while the local law parks; settled after park_duration: IDLE.
  o = StepModeMachine(p, At(9.5, pose, ModeRequest::kNone, false), &s);
  EXPECT_EQ(s.mode, PlatformMode::kParking);
  EXPECT_EQ(s.faults, 0u);
  o = StepModeMachine(p, At(10.1, p.park_pose, ModeRequest::kNone, false), &s);
  EXPECT_EQ(s.mode, PlatformMode::kIdle);
  EXPECT_EQ(o.source, ForceSource::kBrakes);
  EXPECT_EQ(s.faults, 0u);
}

// A drive fault overrides the local law of another fault, in IDLE too, and adds to FK faults.
TEST(ModeMachineTest, DriveFaultBrakesFromAnyModeAndAddsToOtherFaults) {
  ModeParams p = Params();
  p.start_engaged = true;
  ModeMachineState s = InitialModeState(p);
  Vector6d pose = p.park_pose;
  pose[kZ] = 0.55;
  StepModeMachine(p, At(0.0, pose), &s);
  ModeOutputs o = StepModeMachine(p, At(0.5, pose, ModeRequest::kNone, false), &s);
  ASSERT_EQ(o.source, ForceSource::kLocal);  // command timeout: parking on the local law
  ModeInputs in = At(0.6, pose, ModeRequest::kNone, false);
  in.drives_ok = false;
  o = StepModeMachine(p, in, &s);
  EXPECT_EQ(o.source, ForceSource::kBrakes);
  EXPECT_EQ(s.faults, kFaultCommandTimeout | kFaultDrive);
  EXPECT_TRUE(o.changed);
  EXPECT_EQ(StepModeMachine(p, At(0.7, pose, ModeRequest::kNone, false), &s).source,
            ForceSource::kBrakes)
      << "the drive fault stays latched";

  ModeMachineState idle = InitialModeState(Params());
  StepModeMachine(p, At(0.0, p.park_pose, ModeRequest::kNone, false), &idle);
  ASSERT_EQ(idle.mode, PlatformMode::kIdle);
  in = At(0.1, p.park_pose, ModeRequest::kEngage, false);
  in.drives_ok = false;
  in.sensing_ok = false;
  o = StepModeMachine(p, in, &idle);
  EXPECT_EQ(idle.mode, PlatformMode::kFault) << "no engage on faulted drives";
  EXPECT_EQ(idle.faults, kFaultDrive | kFaultForwardKinematics);
  EXPECT_EQ(o.source, ForceSource::kBrakes);
}

// An E-STOP requested while the drives (or the sensing) are not ok is not lost: it is latched
// with the brake faults (FAULT on the brakes), stays latched while they last and after, and a
// RESET with both back clears it with them.
TEST(ModeMachineTest, EStopWhileTheDrivesAreNotOkIsLatchedWithTheDriveFault) {
  ModeParams p = Params();
  p.start_engaged = true;
  ModeMachineState s = InitialModeState(p);
  Vector6d pose = p.park_pose;
  pose[kZ] = 0.55;
  StepModeMachine(p, At(0.0, pose), &s);
  ModeInputs in = At(0.001, pose);
  in.drives_ok = false;
  StepModeMachine(p, in, &s);
  ASSERT_EQ(s.faults, kFaultDrive);
  in = At(0.002, pose, ModeRequest::kEStop);
  in.drives_ok = false;
  ModeOutputs o = StepModeMachine(p, in, &s);
  EXPECT_EQ(s.mode, PlatformMode::kFault);
  EXPECT_EQ(s.faults, kFaultDrive | kFaultEStop);
  EXPECT_EQ(o.source, ForceSource::kBrakes);
  EXPECT_TRUE(o.changed);
  // Again: nothing new.
  in.t = 0.003;
  o = StepModeMachine(p, in, &s);
  EXPECT_EQ(s.faults, kFaultDrive | kFaultEStop);
  EXPECT_EQ(o.source, ForceSource::kBrakes);
  EXPECT_FALSE(o.changed);
  // The drives back, no RESET: both stay latched, the brakes hold.
  for (double t = 0.1; t < 3.0; t += 0.1) {
    o = StepModeMachine(p, At(t, pose, ModeRequest::kNone, false), &s);
    ASSERT_EQ(o.source, ForceSource::kBrakes) << "t = " << t;
    ASSERT_EQ(s.faults, kFaultDrive | kFaultEStop);
    ASSERT_EQ(s.mode, PlatformMode::kFault);
  }
  o = StepModeMachine(p, At(3.0, pose, ModeRequest::kReset, false), &s);
  EXPECT_EQ(s.mode, PlatformMode::kParking);
  EXPECT_EQ(s.faults, 0u);
  EXPECT_EQ(o.source, ForceSource::kLocal);

  // From IDLE, the drives and the sensing failing in the period of the E-STOP: all three.
  ModeMachineState idle = InitialModeState(Params());
  StepModeMachine(p, At(0.0, p.park_pose, ModeRequest::kNone, false), &idle);
  ASSERT_EQ(idle.mode, PlatformMode::kIdle);
  in = At(0.1, p.park_pose, ModeRequest::kEStop, false);
  in.drives_ok = false;
  in.sensing_ok = false;
  o = StepModeMachine(p, in, &idle);
  EXPECT_EQ(idle.mode, PlatformMode::kFault);
  EXPECT_EQ(idle.faults, kFaultDrive | kFaultForwardKinematics | kFaultEStop);
  EXPECT_EQ(o.source, ForceSource::kBrakes);
  // Sensing alone failing: the E-STOP with the forward-kinematics fault.
  ModeMachineState fk = InitialModeState(p);
  StepModeMachine(p, At(0.0, pose), &fk);
  in = At(0.1, pose, ModeRequest::kEStop);
  in.sensing_ok = false;
  o = StepModeMachine(p, in, &fk);
  EXPECT_EQ(fk.mode, PlatformMode::kFault);
  EXPECT_EQ(fk.faults, kFaultForwardKinematics | kFaultEStop);
  EXPECT_EQ(o.source, ForceSource::kBrakes);
}

// ---------------------------------------------------------------------------------------------
// A reference model of the mode machine, transcribed from the documentation (mode_machine.h's
// header comment and its field comments, docs/service.md, docs/safety.md and the comments of
// the tests above), not from mode_machine.cc, and the implementation checked against it on random
// input. Where the documentation is silent, the model does what the implementation does, and
// says so. It found two places where the implementation did not do what is documented, both
// mended since: "no command within startup_timeout of engaging" was timed from the last mode
// change (ENGAGING -> ENGAGED, or a PARK, before the first command restarted it), and "then
// the brakes hold it" (ESTOP, FAULT) held only while the pose read settled, so a pose read
// outside the band afterwards released the brakes onto the local law again.
struct RefModes {
  PlatformMode mode = PlatformMode::kPowerUp;
  std::uint32_t faults = 0;
  double since = 0.0;             // s: the current mode (and its ramp or duration) started
  bool local_law_parks = false;   // PARKING on the local law (a stop, or a reset of FK/drives)
  bool commanded = false;         // a command arrived since the last engage
  double engaged_at = 0.0;        // s: the last engage (t = 0 with start_engaged)
  bool parked_on_brakes = false;  // ESTOP/FAULT: the local law has parked it, the brakes hold
};

constexpr std::uint32_t kBrakeOnlyFaults = kFaultForwardKinematics | kFaultDrive;

bool RefSettled(const ModeParams& p, const ModeInputs& in) {
  // "settled at park_pose": every coordinate within settle_position, every rate within
  // settle_velocity (both inclusive; the documentation does not say, the implementation is).
  for (int i = 0; i < 6; ++i) {
    if (std::abs(in.pose[i] - p.park_pose[i]) > p.settle_position) return false;
    if (std::abs(in.pose_dot[i]) > p.settle_velocity) return false;
  }
  return true;
}

RefModes RefStart(const ModeParams& p) {
  RefModes m;
  if (p.start_engaged) m.mode = PlatformMode::kEngaged;  // "start in ENGAGED at t = 0"
  return m;
}

// True when the controller's commands drive the platform (and so are supervised).
bool RefControllerDrives(const RefModes& m) {
  return m.mode == PlatformMode::kEngaging || m.mode == PlatformMode::kEngaged ||
         (m.mode == PlatformMode::kParking && !m.local_law_parks);
}

// One period of the reference; returns the force source it expects.
ForceSource RefStep(const ModeParams& p, const ModeInputs& in, RefModes* m) {
  using M = PlatformMode;
  const auto go = [&](M mode) {
    m->mode = mode;
    m->since = in.t;
    m->parked_on_brakes = false;
  };
  const bool settled = RefSettled(p, in);

  // "forward kinematics failing in any mode --> FAULT on the brakes"; "the drives reporting STO
  // or a fault, or silent, in any mode --> FAULT on the brakes". Nothing else is taken then, but
  // an E-STOP is latched with them (EStopWhileTheDrivesAreNotOkIsLatchedWithTheDriveFault).
  if (!in.sensing_ok || !in.drives_ok) {
    if (!in.sensing_ok) m->faults |= kFaultForwardKinematics;
    if (!in.drives_ok) m->faults |= kFaultDrive;
    if (in.request == ModeRequest::kEStop) m->faults |= kFaultEStop;
    if (m->mode != M::kFault) go(M::kFault);
    return ForceSource::kBrakes;
  }
  // "a command arrived since the last engage" (one that arrived in the period of the engage
  // itself does not count: the documentation is silent, the implementation does so).
  if (in.command_received) m->commanded = true;
  const bool brake_fault = (m->faults & kBrakeOnlyFaults) != 0;
  // ESTOP/FAULT: "the local law brings the platform ... to park_pose over fallback_duration,
  // then the brakes hold it" ("Parked and settled: brakes" above).
  if ((m->mode == M::kEStop || m->mode == M::kFault) && in.t - m->since >= p.fallback_duration &&
      settled) {
    m->parked_on_brakes = true;
  }

  const M before = m->mode;
  if (in.request == ModeRequest::kEStop && m->mode != M::kEStop) {
    // "any --e-stop--> ESTOP" (an E-STOP in ESTOP does not restart its ramp: not documented,
    // the implementation's).
    m->faults |= kFaultEStop;
    go(M::kEStop);
  } else if (in.stop && RefControllerDrives(*m)) {
    // "stop: ENGAGING/ENGAGED/PARKING --> PARKING on the local law over park_duration"
    // (PARKING already on the local law goes on as it was).
    go(M::kParking);
    m->local_law_parks = true;
  } else {
    switch (m->mode) {
      case M::kPowerUp:
        go(M::kIdle);  // "POWER_UP --sensing ok--> IDLE"
        break;
      case M::kIdle:
        // "IDLE --engage--> ENGAGING"; during a stop "an engage is no longer taken".
        if (in.request == ModeRequest::kEngage && !in.stop) {
          go(M::kEngaging);
          m->commanded = false;
          m->engaged_at = in.t;
        }
        break;
      case M::kEngaging:
      case M::kEngaged:
        if (in.request == ModeRequest::kPark) {  // "ENGAGING/ENGAGED --park--> PARKING"
          go(M::kParking);
          m->local_law_parks = false;
        }
        break;
      case M::kParking:
        break;
      case M::kFault:
      case M::kEStop:
        if (in.request == ModeRequest::kReset) {
          if (brake_fault) {
            // FK or drives (both back now): "a reset: then PARKING on the local law from where
            // the brakes held it".
            m->faults = 0;
            go(M::kParking);
            m->local_law_parks = true;
          } else if (m->parked_on_brakes) {
            // "the fault bits stay latched until a reset, accepted once braked";
            // "ESTOP, braked --reset--> IDLE" (FAULT likewise:
            // StaleCommandsFaultAndParkLocallyUntilReset).
            m->faults = 0;
            go(M::kIdle);
          }
        }
        break;
    }
  }
  if (m->mode == before) {
    // Durations (all > 0 here, so that a mode entered in this period has none elapsed).
    if (m->mode == M::kEngaging && in.t - m->since >= p.engage_duration) {
      go(M::kEngaged);  // "ENGAGING --engage_duration--> ENGAGED"
    } else if (m->mode == M::kParking && in.t - m->since >= p.park_duration && settled) {
      go(M::kIdle);  // "PARKING --park_duration, settled at park_pose--> IDLE"
    }
  }
  // "ENGAGING/ENGAGED/PARKING --commands stale or never started or bad--> FAULT", while the
  // controller is in charge (the local law's PARKING needs no command). Of several at once, one
  // bit: bad, else never started, else stale (not documented; the implementation's).
  if (RefControllerDrives(*m)) {
    std::uint32_t bit = 0;
    if (in.command_bad) {
      bit = kFaultBadCommand;
    } else if (!m->commanded) {
      if (in.t - m->engaged_at > p.startup_timeout) bit = kFaultNeverStarted;
    } else if (!in.command_fresh) {
      bit = kFaultCommandTimeout;
    }
    if (bit != 0) {
      m->faults |= bit;
      go(M::kFault);
    }
  }

  switch (m->mode) {
    case M::kPowerUp:
    case M::kIdle:
      return ForceSource::kBrakes;
    case M::kEngaging:
    case M::kEngaged:
      return ForceSource::kRemote;
    case M::kParking:
      return m->local_law_parks ? ForceSource::kLocal : ForceSource::kRemote;
    case M::kFault:
    case M::kEStop:
      // FK or drive fault: the brakes until a reset; otherwise the local law, then the brakes.
      return (m->faults & kBrakeOnlyFaults) != 0 || m->parked_on_brakes ? ForceSource::kBrakes
                                                                        : ForceSource::kLocal;
  }
  return ForceSource::kBrakes;
}

const char* SourceName(ForceSource s) {
  switch (s) {
    case ForceSource::kBrakes:
      return "brakes";
    case ForceSource::kRemote:
      return "remote";
    case ForceSource::kLocal:
      return "local";
  }
  return "?";
}

const char* RequestName(ModeRequest r) {
  switch (r) {
    case ModeRequest::kEngage:
      return "ENGAGE";
    case ModeRequest::kPark:
      return "PARK";
    case ModeRequest::kEStop:
      return "ESTOP";
    case ModeRequest::kReset:
      return "RESET";
    case ModeRequest::kNone:
      break;
  }
  return "-";
}

// One period as the test saw it, for the failure message.
struct Period {
  int step = 0;
  ModeInputs in;
  PlatformMode ref_mode = PlatformMode::kPowerUp, mode = PlatformMode::kPowerUp;
  std::uint32_t ref_faults = 0, faults = 0;
  ForceSource ref_source = ForceSource::kBrakes, source = ForceSource::kBrakes;
  bool changed = false;
};

std::string Describe(std::uint32_t seed, const ModeParams& p, double dt,
                     const std::deque<Period>& tail) {
  std::ostringstream os;
  os << "seed " << seed << " (dt " << dt << " s; engage " << p.engage_duration << ", park "
     << p.park_duration << ", fallback " << p.fallback_duration << ", startup " << p.startup_timeout
     << " s; settle " << p.settle_position << ", " << p.settle_velocity
     << (p.start_engaged ? "; start_engaged" : "") << ")\n"
     << " step        t  request sens drv recv fresh bad stop |pose-park| |pose_dot| | "
        "reference               | implementation\n";
  for (const Period& r : tail) {
    char line[320];
    std::snprintf(line, sizeof line,
                  "%5d %8.4f  %-7s %4d %3d %4d %5d %3d %4d %10.5f %10.5f | %-8s %2u %-6s | "
                  "%-8s %2u %-6s%s\n",
                  r.step, r.in.t, RequestName(r.in.request), r.in.sensing_ok, r.in.drives_ok,
                  r.in.command_received, r.in.command_fresh, r.in.command_bad, r.in.stop,
                  (r.in.pose - p.park_pose).cwiseAbs().maxCoeff(),
                  r.in.pose_dot.cwiseAbs().maxCoeff(), ToString(r.ref_mode), r.ref_faults,
                  SourceName(r.ref_source), ToString(r.mode), r.faults, SourceName(r.source),
                  r.changed ? " changed" : "");
    os << line;
  }
  return os.str();
}

struct Coverage {
  long transitions[7][7] = {};  // periods that went from mode [i] to mode [j] (i == j: stayed)
  long faults[6] = {};          // periods with fault bit [b] latched
  long sources[3] = {};         // periods per ForceSource
};

// Drives the implementation and the reference with one random sequence of inputs, each step
// drawn from what a plant sees: random requests (kNone most often), sensing and drives failing
// for a few periods, stops that start (and, adversarially, end), a controller that dies and
// comes back (commands received, fresh, stale, late, bad), poses at, inside, on the edge of and
// outside the settle band, and time advancing by dt, by nothing, or by long holds so that every
// duration elapses, often exactly (all durations are multiples of dt). Returns false, with the
// seed, the step and the last 24 periods in *failure, at the first disagreement.

bool RunRandomModeSequence(std::uint32_t seed, int steps, Coverage* coverage,
                           std::string* failure) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto chance = [&](double probability) { return u(rng) < probability; };
  const auto ticks = [&](int lo, int hi) {
    return std::uniform_int_distribution<int>(lo, hi)(rng);
  };

  const double dts[] = {0.001, 0.002, 0.005, 0.01};
  const double dt = dts[ticks(0, 3)];
  ModeParams p;
  p.start_engaged = chance(0.2);
  p.engage_duration = dt * ticks(1, 200);
  p.park_duration = dt * ticks(1, 200);
  p.fallback_duration = dt * ticks(1, 200);
  p.startup_timeout = dt * ticks(1, 200);
  p.park_pose = testing::RandomPose(rng, 0.4, 0.05, 0.05, 0.05);
  p.settle_position = 0.0005 + 0.005 * u(rng);
  p.settle_velocity = 0.0005 + 0.005 * u(rng);

  ModeMachineState s = InitialModeState(p);
  RefModes ref = RefStart(p);
  std::deque<Period> tail;
  long tick = chance(0.1) ? ticks(0, 1000) : 0;  // platform time need not start at 0
  int sensing_bad = 0, drives_bad = 0;
  bool stop = false, controller = true;
  int silent = 0;  // periods since the controller's last command
  Vector6d pose = p.park_pose, pose_dot = Vector6d::Zero();

  for (int k = 0; k < steps; ++k) {
    ModeInputs in;
    if (k > 0) {
      const double advance = u(rng);
      tick += advance < 0.03 ? 0 : advance < 0.85 ? 1 : ticks(2, 250);
    }
    in.t = static_cast<double>(tick) * dt;

    if (sensing_bad > 0) {
      --sensing_bad;
    } else if (chance(0.004)) {
      sensing_bad = ticks(1, 4);
    }
    if (drives_bad > 0) {
      --drives_bad;
    } else if (chance(0.004)) {
      drives_bad = ticks(1, 4);
    }
    in.sensing_ok = sensing_bad == 0;
    in.drives_ok = drives_bad == 0;
    stop = stop ? !chance(0.03) : chance(0.004);
    in.stop = stop;

    if (chance(0.01)) controller = !controller;
    in.command_received = controller ? chance(0.9) : chance(0.01);
    silent = in.command_received ? 0 : silent + 1;
    in.command_fresh = controller ? !chance(0.01) : silent <= 3 && !chance(0.1);
    in.command_bad = chance(0.002);

    const double r = u(rng);
    in.request = r < 0.80   ? ModeRequest::kNone
                 : r < 0.86 ? ModeRequest::kEngage
                 : r < 0.90 ? ModeRequest::kPark
                 : r < 0.99 ? ModeRequest::kReset
                            : ModeRequest::kEStop;

    // The pose is held or drawn again: at the park pose, inside the band, on its edge (which
    // rounding puts either side), just outside, or far (braked or not: a sensor can read so).
    if (chance(0.3)) {
      const int kind = ticks(0, 4);
      const int i = ticks(0, 5);
      const double sign = chance(0.5) ? 1.0 : -1.0;
      pose = p.park_pose;
      pose_dot.setZero();
      switch (kind) {
        case 0:
          break;
        case 1:
          pose += 0.9 * p.settle_position * testing::RandomVector(rng, 1.0);
          pose_dot = 0.9 * p.settle_velocity * testing::RandomVector(rng, 1.0);
          break;
        case 2:
          if (chance(0.5)) {
            pose[i] += sign * p.settle_position;
          } else {
            pose_dot[i] = sign * p.settle_velocity;
          }
          break;
        case 3:
          if (chance(0.5)) {
            pose[i] += sign * p.settle_position * (1.0 + u(rng));
          } else {
            pose_dot[i] = sign * p.settle_velocity * (1.0 + u(rng));
          }
          break;
        default:
          pose = testing::RandomPose(rng, 0.55, 0.25, 0.15, 0.35);
          pose_dot = testing::RandomVector(rng, 0.5);
          break;
      }
    }
    in.pose = pose;
    in.pose_dot = pose_dot;

    const PlatformMode mode_before = s.mode;
    const bool parking_was_local = ref.local_law_parks;
    const std::uint32_t faults_before = s.faults;
    const ModeOutputs out = StepModeMachine(p, in, &s);
    const ForceSource ref_source = RefStep(p, in, &ref);

    tail.push_back(
        {k, in, ref.mode, s.mode, ref.faults, s.faults, ref_source, out.source, out.changed});
    if (tail.size() > 24) tail.pop_front();
    const bool visible = s.mode != mode_before || s.faults != faults_before;
    // ModeOutputs::changed is "the mode or the fault bits changed this step"; the implementation
    // also flags a stop's switch of PARKING from the controller to the local law.
    const bool parking_went_local =
        mode_before == PlatformMode::kParking && !parking_was_local && ref.local_law_parks;
    std::string what;
    if (s.mode != ref.mode) {
      what = "mode";
    } else if (s.faults != ref.faults) {
      what = "fault bits";
    } else if (out.source != ref_source) {
      what = "force source";
    } else if (visible && !out.changed) {
      what = "changed flag (a change not flagged)";
    } else if (!visible && out.changed && !parking_went_local) {
      what = "changed flag (set, nothing changed)";
    }
    if (!what.empty()) {
      *failure = "disagreement on the " + what + " at step " + std::to_string(k) + ", " +
                 Describe(seed, p, dt, tail);
      return false;
    }

    ++coverage->transitions[static_cast<int>(mode_before)][static_cast<int>(s.mode)];
    for (int b = 0; b < 6; ++b) coverage->faults[b] += (s.faults >> b) & 1u;
    ++coverage->sources[static_cast<int>(out.source)];
  }
  return true;
}

// The implementation against the reference above on 4000 random sequences of 400 periods (1.6
// million steps): mode, fault bits and force source must agree at every period. Fails when the
// implementation loses a latched bit, takes a request the documentation refuses (RESET before
// the brakes hold, ENGAGE during a stop, anything while sensing or the drives fail), misses a
// timeout or a duration, or leaves the brakes of an FK or drive fault; also when the reference
// is wrong about the documentation, hence the message: the seed, the step and the periods
// before it. The coverage is asserted too, so that a change of the generator cannot make the
// test vacuous.
TEST(ModeMachineTest, RandomSequencesAgreeWithTheDocumentedTransitions) {
  Coverage c;
  for (std::uint32_t seed = 1; seed <= 4000; ++seed) {
    std::string failure;
    ASSERT_TRUE(RunRandomModeSequence(seed, 400, &c, &failure)) << failure;
  }
  using M = PlatformMode;
  const auto seen = [&](M from, M to) {
    return c.transitions[static_cast<int>(from)][static_cast<int>(to)];
  };
  const std::pair<M, M> documented[] = {
      {M::kPowerUp, M::kIdle},     {M::kIdle, M::kEngaging},   {M::kEngaging, M::kEngaged},
      {M::kEngaging, M::kParking}, {M::kEngaged, M::kParking}, {M::kParking, M::kIdle},
      {M::kIdle, M::kEStop},       {M::kEngaged, M::kEStop},   {M::kParking, M::kEStop},
      {M::kFault, M::kEStop},      {M::kEStop, M::kIdle},      {M::kEStop, M::kParking},
      {M::kEngaging, M::kFault},   {M::kEngaged, M::kFault},   {M::kParking, M::kFault},
      {M::kIdle, M::kFault},       {M::kEStop, M::kFault},     {M::kFault, M::kIdle},
      {M::kFault, M::kParking},    {M::kPowerUp, M::kFault},   {M::kPowerUp, M::kEStop},
  };
  for (const auto& [from, to] : documented) {
    EXPECT_GE(seen(from, to), 10) << ToString(from) << " -> " << ToString(to);
  }
  for (int b = 0; b < 6; ++b) EXPECT_GE(c.faults[b], 1000) << "fault bit " << b;
  for (int f = 0; f < 3; ++f) EXPECT_GE(c.sources[f], 10000) << "source " << f;
}

}  // namespace
}  // namespace stewart
