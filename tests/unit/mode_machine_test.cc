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

TEST(ModeMachineTest, EStopHoldsThenResetParksLocally) {
  ModeParams p = Params();
  p.start_engaged = true;
  ModeMachineState s = InitialModeState(p);
  Vector6d pose = p.park_pose;
  pose[kX] = 0.1;
  ModeOutputs o = StepModeMachine(p, At(1.0, pose, ModeRequest::kEStop), &s);
  EXPECT_EQ(s.mode, PlatformMode::kEStop);
  EXPECT_EQ(o.source, ForceSource::kLocal);
  EXPECT_EQ(o.local_reference.pose, pose);  // holds where it stopped
  EXPECT_EQ(o.local_reference.pose_dot, Vector6d::Zero());
  EXPECT_TRUE(s.faults & kFaultEStop);
  o = StepModeMachine(p, At(2.0, pose, ModeRequest::kReset, false), &s);
  EXPECT_EQ(s.mode, PlatformMode::kParking);
  EXPECT_EQ(o.source, ForceSource::kLocal);  // no controller needed to park after an e-stop
  EXPECT_EQ(s.faults & kFaultEStop, 0u);
  StepModeMachine(p, At(4.1, p.park_pose, ModeRequest::kNone, false), &s);
  EXPECT_EQ(s.mode, PlatformMode::kIdle);
}

}  // namespace
}  // namespace stewart
