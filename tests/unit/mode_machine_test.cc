#include "common/plant/mode_machine.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace stewart
