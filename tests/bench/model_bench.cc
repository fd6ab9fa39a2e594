// Kernel costs of the platform model, controller and plant (ns per call), and the whole
// 20 s paper scenario. Numbers and the command that produced them: docs/benchmarks.md.

#include <benchmark/benchmark.h>

#include <cmath>

#include "common/config/stewart_config.h"
#include "common/control/control_laws.h"
#include "common/control/sliding_mode_controller.h"
#include "common/cueing/cueing.h"
#include "common/cueing/washout.h"
#include "common/kinematics/forward_kinematics.h"
#include "common/kinematics/kinematics.h"
#include "common/math/lu6.h"
#include "common/plant/platform_plant.h"
#include "common/plant/safety_supervisor.h"
#include "common/sim/closed_loop.h"

namespace stewart {
namespace {

Vector6d TestPose() {
  Vector6d P;
  P << 0.12, -0.08, 0.62, 0.1, -0.07, 0.15;
  return P;
}

const PlatformGeometry& Geometry() {
  static const PlatformGeometry g = MakeSixThreeGeometry(SixThreeLayout{});
  return g;
}

void BM_InverseKinematics(benchmark::State& state) {
  LegKinematics legs;
  Vector6d P = TestPose();
  for (auto _ : state) {
    benchmark::DoNotOptimize(P);
    CalcLegKinematics(Geometry(), P, &legs);
    benchmark::DoNotOptimize(legs.length);
  }
}
BENCHMARK(BM_InverseKinematics);

void BM_PoseJacobian(benchmark::State& state) {
  LegKinematics legs;
  CalcLegKinematics(Geometry(), TestPose(), &legs);
  for (auto _ : state) {
    benchmark::DoNotOptimize(legs);
    Matrix6d J = CalcPoseJacobian(legs);
    benchmark::DoNotOptimize(J);
  }
}
BENCHMARK(BM_PoseJacobian);

// J's LU factors (the sensing's every period; its chord step and the law's J⁻ᵀ use them).
void BM_Lu6Factor(benchmark::State& state) {
  LegKinematics legs;
  CalcLegKinematics(Geometry(), TestPose(), &legs);
  const Matrix6d J = CalcPoseJacobian(legs);
  Lu6 lu;
  for (auto _ : state) {
    benchmark::DoNotOptimize(J);
    benchmark::DoNotOptimize(lu.Factor(J));
  }
}
BENCHMARK(BM_Lu6Factor);

// FK warm-started from the pose one 1 kHz step earlier on a 1 m/s, 1 rad/s motion.
void BM_ForwardKinematicsWarm(benchmark::State& state) {
  const Vector6d P = TestPose();
  const Vector6d L = CalcLegLengths(Geometry(), P);
  const Vector6d guess = P - Vector6d::Constant(1e-3);
  int iterations = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(L);
    const FkResult r = SolveForwardKinematics(Geometry(), L, guess);
    iterations = r.iterations;
    benchmark::DoNotOptimize(r);
  }
  state.counters["newton_iterations"] = iterations;
}
BENCHMARK(BM_ForwardKinematicsWarm);

// FK warm-started from the first-order prediction P + Ṗ·dt (what the plant does): ≈1e-6 away.
void BM_ForwardKinematicsPredicted(benchmark::State& state) {
  const Vector6d P = TestPose();
  const Vector6d L = CalcLegLengths(Geometry(), P);
  const Vector6d guess = P - Vector6d::Constant(1e-6);
  int iterations = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(L);
    const FkResult r = SolveForwardKinematics(Geometry(), L, guess);
    iterations = r.iterations;
    benchmark::DoNotOptimize(r);
  }
  state.counters["newton_iterations"] = iterations;
}
BENCHMARK(BM_ForwardKinematicsPredicted);

void BM_ForwardKinematicsCold(benchmark::State& state) {
  const Vector6d L = CalcLegLengths(Geometry(), TestPose());
  for (auto _ : state) {
    benchmark::DoNotOptimize(L);
    const FkResult r = SolveForwardKinematics(Geometry(), L, Geometry().neutral_pose);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_ForwardKinematicsCold);

void BM_DynamicsMCG(benchmark::State& state) {
  const RigidBodyInertia inertia;
  Vector6d P = TestPose(), Pd = Vector6d::Constant(0.3);
  TaskSpaceDynamics d;
  for (auto _ : state) {
    benchmark::DoNotOptimize(P);
    CalcTaskSpaceDynamics(inertia, P, Pd, &d);
    benchmark::DoNotOptimize(d);
  }
}
BENCHMARK(BM_DynamicsMCG);

// A state 1 mm and 0.01 m/s off its reference, moving: the control steps' input.
SmcInput LawInput() {
  SmcInput in;
  in.pose = TestPose();
  in.pose_dot = Vector6d::Constant(0.2);
  in.pose_ref = in.pose + Vector6d::Constant(1e-3);
  in.pose_dot_ref = Vector6d::Constant(0.21);
  in.pose_ddot_ref = Vector6d::Constant(0.1);
  return in;
}

// One SMC step: IK, J, M, C, G, the 6×6 solve, switching and limits.
void BM_SmcStep(benchmark::State& state) {
  ControllerModel c;
  c.geometry = Geometry();
  SmcInput in = LawInput();
  for (auto _ : state) {
    benchmark::DoNotOptimize(in);
    const SmcOutput out = CalcSlidingModeControl(c, in);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_SmcStep);

// One step of each law of common/control/control_laws.h (the same IK, J, LU and inverse
// dynamics as the paper's, plus the law's own state), on the SMC step's input.
void BM_ControlLawStep(benchmark::State& state) {
  ControllerModel c;
  c.geometry = Geometry();
  c.gains.law = static_cast<ControlLaw>(state.range(0));
  state.SetLabel(ToString(c.gains.law));
  SmcInput in = LawInput();
  ControlLawState law_state;
  law_state.integral_armed = law_state.twisting_armed = 0x3f;
  for (auto _ : state) {
    benchmark::DoNotOptimize(in);
    const SmcOutput out = CalcControlLaw(c, in, 1e-3, &law_state);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_ControlLawStep)->DenseRange(0, 4);

void BM_PlantRk4Step(benchmark::State& state) {
  PlantModel m;
  m.geometry = Geometry();
  PlantState x{TestPose(), Vector6d::Constant(0.2)};
  const Vector6d f = Vector6d::Constant(400.0);
  for (auto _ : state) {
    benchmark::DoNotOptimize(x);
    const PlantState y = StepPlantRk4(m, x, f, ExternalWrench{}, 1e-3);
    benchmark::DoNotOptimize(y);
  }
}
BENCHMARK(BM_PlantRk4Step);

// The whole 20 s paper scenario (20 000 steps of sense, FK, SMC, RK4).
void BM_PaperScenario20s(benchmark::State& state) {
  const ScenarioConfig s = MakeScenarioConfig(DefaultConfig());
  for (auto _ : state) {
    const ScenarioResult r = RunScenario(s);
    benchmark::DoNotOptimize(r);
  }
  state.counters["x_real_time"] =
      benchmark::Counter(s.duration, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_PaperScenario20s)->Unit(benchmark::kMillisecond);

// One washout step at 1 kHz (all channels, tilt coordination, envelope), on a changing input.
void BM_WashoutStep(benchmark::State& state) {
  const stewart::StewartConfig c;
  stewart::WashoutParams p;
  p.neutral_pose = c.geometry.neutral_pose;
  p.envelope = c.geometry.envelope;
  stewart::WashoutState s = stewart::MakeWashoutState(p, 0.001);
  stewart::VehicleMotionSample in;
  double t = 0.0;
  for (auto _ : state) {
    in.specific_force.x() = 2.0 * std::sin(t);
    in.angular_velocity.x() = 0.1 * std::cos(t);
    benchmark::DoNotOptimize(stewart::StepWashout(p, in, &s));
    t += 0.001;
  }
}
BENCHMARK(BM_WashoutStep);

// One demand-follower step at 1 kHz on all six axes (the recoverability check simulates the
// braking policy each step), following a jittery 60 Hz heave and roll demand.
void BM_DemandFollowerStep(benchmark::State& state) {
  const StewartConfig c = DefaultConfig();
  const DemandFollowerParams p = MakeDemandFollowerParams(c);
  DemandFollowerState s;
  s.output.pose = s.target = c.geometry.neutral_pose;
  long long k = 0;
  for (auto _ : state) {
    if (k % 17 == 0) {
      Vector6d demand = c.geometry.neutral_pose;
      demand[2] += 0.05 * std::sin(2e-3 * M_PI * static_cast<double>(k));
      demand[3] += 0.1 * std::cos(2e-3 * M_PI * static_cast<double>(k));
      s.target = ClampDemand(p, demand, s.target);
    }
    benchmark::DoNotOptimize(StepDemandFollower(p, &s));
    ++k;
  }
}
BENCHMARK(BM_DemandFollowerStep);

// One engaged plant period of the safety supervisor: the bound cueing's reference and the
// bound controller's command offered and accepted, then the tick (the plant node's hot path).
void BM_SafetySupervisorEngagedTick(benchmark::State& state) {
  StewartConfig c = DefaultConfig();
  c.modes.start_engaged = true;
  SafetySupervisor sup(MakeSupervisorParams(c));
  constexpr WriterId kController = 1, kCueing = 2;
  sup.BindController(kController);
  PoseReference ref;
  ref.pose = c.geometry.neutral_pose;
  const Vector6d forces = Vector6d::Constant(600.0);
  std::int64_t k = 0;
  SupervisorTick in;
  in.pose = c.geometry.neutral_pose;
  for (auto _ : state) {
    const double t = static_cast<double>(k) * 1e-3;
    sup.OfferReference(kCueing, static_cast<std::uint64_t>(k + 1), t + 1e-3, ref, k);
    benchmark::DoNotOptimize(
        sup.OfferCommand(kController, static_cast<std::uint64_t>(k), forces, k, t));
    in.t = t;
    in.k = k;
    in.now = t;
    benchmark::DoNotOptimize(sup.Tick(in));
    sup.ClearEvents();
    ++k;
  }
}
BENCHMARK(BM_SafetySupervisorEngagedTick);

}  // namespace
}  // namespace stewart

BENCHMARK_MAIN();
