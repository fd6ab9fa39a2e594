#include "common/plant/platform_plant.h"

#include <random>

#include <gtest/gtest.h>
#include <Eigen/LU>

#include "common/kinematics/kinematics.h"
#include "tests/unit/test_util.h"

namespace stewart {
namespace {

PlantModel Model() {
  PlantModel m;
  m.geometry = MakeSixThreeGeometry(SixThreeLayout{});
  return m;
}

Vector6d HoldingForces(const PlantModel& m, const Vector6d& P) {
  LegKinematics legs;
  CalcLegKinematics(m.geometry, P, &legs);
  Vector6d G = Vector6d::Zero();
  G[kZ] = m.inertia.mass * m.inertia.gravity;
  return CalcPoseJacobian(legs).transpose().partialPivLu().solve(G);
}

TEST(PlantTest, ForceLimitsClampAndRejectNonFinite) {
  const PlantModel m = Model();
  Vector6d cmd;
  cmd << 100.0, -7000.0, 6000.0, std::nan(""), INFINITY, -4999.0;
  unsigned mask = 0;
  const Vector6d out = ApplyLegForceLimits(m, cmd, &mask);
  EXPECT_EQ(out, (Vector6d() << 100.0, -5000.0, 5000.0, 0.0, 0.0, -4999.0).finished());
  EXPECT_EQ(mask, 0b011110u);
}

TEST(PlantTest, HoldingForcesGiveStaticEquilibrium) {
  std::mt19937 rng(40);
  const PlantModel m = Model();
  for (int n = 0; n < 50; ++n) {
    PlantState x;
    x.pose = testing::RandomPoseInStroke(rng, m.geometry, 0.2, 0.1, 0.3);
    const Vector6d a = CalcPoseAcceleration(m, x, HoldingForces(m, x.pose), ExternalWrench{});
    EXPECT_LT(a.norm(), 1e-10);
  }
}

TEST(PlantTest, FreeFallAndExternalWrench) {
  const PlantModel m = Model();
  PlantState x;
  x.pose = m.geometry.neutral_pose;
  Vector6d a = CalcPoseAcceleration(m, x, Vector6d::Zero(), ExternalWrench{});
  EXPECT_NEAR(a[kZ], -9.81, 1e-12);
  EXPECT_LT(a.head<2>().norm() + a.tail<3>().norm(), 1e-12);
  // An upward force m·g and a yaw torque at level attitude: z̈ = 0, ψ̈ = τ/Izz.
  ExternalWrench w;
  w.force_B = {0.0, 0.0, m.inertia.mass * m.inertia.gravity};
  w.torque_B = {0.0, 0.0, 12.0};
  a = CalcPoseAcceleration(m, x, Vector6d::Zero(), w);
  EXPECT_NEAR(a[kZ], 0.0, 1e-12);
  EXPECT_NEAR(a[kYaw], 12.0 / m.inertia.inertia_P.z(), 1e-12);
}

// Fourth-order convergence: halving dt divides the error by ≈ 16.
TEST(PlantTest, Rk4IsFourthOrder) {
  const PlantModel m = Model();
  PlantState x0;
  x0.pose = m.geometry.neutral_pose;
  x0.pose_dot << 0.1, -0.05, 0.02, 0.3, -0.2, 0.5;
  Vector6d forces = HoldingForces(m, x0.pose);
  forces[0] += 300.0;
  auto run = [&](double dt) {
    PlantState x = x0;
    const int n = static_cast<int>(std::lround(0.2 / dt));
    for (int k = 0; k < n; ++k) x = StepPlantRk4(m, x, forces, ExternalWrench{}, dt);
    return x;
  };
  const PlantState ref = run(0.2 / 1024);
  const double e1 = (run(0.2 / 16).pose - ref.pose).norm();
  const double e2 = (run(0.2 / 32).pose - ref.pose).norm();
  EXPECT_GT(e1 / e2, 12.0);
  EXPECT_LT(e1 / e2, 20.0);
}

// Every leg pushing at its force limit drives the platform up into the end stops, which hold
// it within millimetres of the stroke and bring it to rest there.
TEST(PlantTest, EndStopsHoldTheStroke) {
  const PlantModel m = Model();
  PlantState x;
  x.pose = m.geometry.neutral_pose;
  double longest = 0.0;
  for (int k = 0; k < 3000; ++k) {
    x = StepPlantRk4(m, x, Vector6d::Constant(m.leg_force_limit), ExternalWrench{}, 1e-3);
    longest = std::max(longest, CalcLegLengths(m.geometry, x.pose).maxCoeff());
    ASSERT_TRUE(x.pose.allFinite());
  }
  EXPECT_GT(longest, m.geometry.leg_length_max);
  EXPECT_LT(longest, m.geometry.leg_length_max + 0.03);  // dynamic overshoot on impact
  // At rest: 5 kN per leg against 2 MN/m stops is a few millimetres of penetration.
  EXPECT_LT(CalcLegLengths(m.geometry, x.pose).maxCoeff(), m.geometry.leg_length_max + 0.005);
  EXPECT_LT(x.pose_dot.norm(), 1e-3);  // came to rest on the stops
}

TEST(PlantTest, SensingRecoversPoseAndRate) {
  std::mt19937 rng(41);
  const PlantModel m = Model();
  for (int n = 0; n < 100; ++n) {
    PlantState x;
    x.pose = testing::RandomPoseInStroke(rng, m.geometry);
    x.pose_dot = testing::RandomVector(rng, 1.0);
    const SensedState s = SensePlatform(m.geometry, MeasureLegs(m.geometry, x),
                                        x.pose + testing::RandomVector(rng, 1e-3));
    ASSERT_TRUE(s.valid);
    EXPECT_LT((s.pose - x.pose).cwiseAbs().maxCoeff(), 1e-10);
    EXPECT_LT((s.pose_dot - x.pose_dot).cwiseAbs().maxCoeff(), 1e-9);
  }
}

// The plant's sensing loop on a smooth trajectory with leg readings that sometimes cannot be
// a pose: a bad sample is invalid, keeps the last good pose with zero rate, is counted and
// reported once per loss; the next good sample recovers (re-seeded from the parked pose).
TEST(PlantTest, TheSensingLoopReportsEachLossOnceAndRecovers) {
  const PlantModel m = Model();
  const double dt = 0.001;
  const Vector6d park = m.geometry.neutral_pose;
  PlatformSensing sensing(m.geometry, dt, park, park);
  std::mt19937 rng(44);
  std::uniform_int_distribution<int> pick(0, 9);
  int losses = 0, recoveries = 0, bad = 0;
  Vector6d last_good = park;
  for (int k = 0; k < 3000; ++k) {
    PlantState x;
    x.pose = park;
    x.pose[0] = 0.05 * std::sin(k * dt * 3.0);
    x.pose[3] = 0.04 * std::sin(k * dt * 2.0);
    x.pose_dot[0] = 0.15 * std::cos(k * dt * 3.0);
    x.pose_dot[3] = 0.08 * std::cos(k * dt * 2.0);
    LegMeasurement legs = MeasureLegs(m.geometry, x);
    const bool corrupt = k > 100 && pick(rng) == 0;
    if (corrupt) legs.length[k % 6] = 1e3;  // no pose has such a leg
    const PlatformSensing::Change c = sensing.Sense(legs);
    const SensedState& s = sensing.state();
    if (corrupt) {
      ++bad;
      ASSERT_FALSE(s.valid) << k;
      EXPECT_EQ(s.pose, last_good) << k;
      EXPECT_EQ(s.pose_dot, Vector6d::Zero()) << k;
    } else {
      ASSERT_TRUE(s.valid) << k;
      EXPECT_LT((s.pose - x.pose).cwiseAbs().maxCoeff(), 1e-9) << k;
      last_good = s.pose;
    }
    losses += c == PlatformSensing::Change::kLost;
    recoveries += c == PlatformSensing::Change::kRecovered;
  }
  EXPECT_EQ(sensing.failures(), bad);
  EXPECT_GT(losses, 50);
  EXPECT_LT(losses, bad);  // runs of bad samples are one loss each
  EXPECT_EQ(recoveries, losses);
  EXPECT_GT(sensing.max_iterations(), 0);
}

// Adams-Bashforth 2 integrates a linear pose rate exactly: quadratic motion is predicted to
// rounding.
TEST(PlantTest, ThePredictionIsExactForConstantAcceleration) {
  std::mt19937 rng(43);
  const double dt = 0.001;
  for (int n = 0; n < 100; ++n) {
    const Vector6d p0 = testing::RandomVector(rng, 0.5), v0 = testing::RandomVector(rng, 1.0),
                   a = testing::RandomVector(rng, 10.0);
    const double t = 0.1;
    SensedState previous;
    previous.pose = p0 + v0 * t + 0.5 * a * t * t;
    previous.pose_dot = v0 + a * t;
    const Vector6d before = v0 + a * (t - dt);
    const Vector6d next = p0 + v0 * (t + dt) + 0.5 * a * (t + dt) * (t + dt);
    EXPECT_LT((PredictPose(previous, before, dt) - next).cwiseAbs().maxCoeff(), 1e-15);
  }
}

// A sensing loop that keeps its PoseKinematics (the chord seed) senses what one that does not
// senses, to FK's tolerance, and hands on the IK at its own solution.
TEST(PlantTest, SensingWithTheSeedOfThePreviousSampleAgreesWithoutIt) {
  const PlantModel m = Model();
  PlantState x;
  x.pose = m.geometry.neutral_pose;
  x.pose_dot << 0.3, -0.2, 0.1, 0.4, -0.3, 0.5;
  PoseKinematics seed;
  SensedState with, without;
  with.pose = without.pose = x.pose;
  Vector6d before_with = Vector6d::Zero(), before_without = Vector6d::Zero();
  const Vector6d f = HoldingForces(m, x.pose);
  for (int k = 0; k < 400; ++k) {
    const LegMeasurement legs = MeasureLegs(m.geometry, x);
    const Vector6d g1 = PredictPose(with, before_with, 1e-3);
    const Vector6d g2 = PredictPose(without, before_without, 1e-3);
    before_with = with.pose_dot;
    before_without = without.pose_dot;
    with = SensePlatform(m.geometry, legs, g1, {}, &seed);
    without = SensePlatform(m.geometry, legs, g2);
    ASSERT_TRUE(with.valid && without.valid) << k;
    EXPECT_LT((with.pose - without.pose).cwiseAbs().maxCoeff(), 1e-10) << k;
    EXPECT_LT((with.pose_dot - without.pose_dot).cwiseAbs().maxCoeff(), 1e-8) << k;
    EXPECT_LT((with.pose - x.pose).cwiseAbs().maxCoeff(), 1e-10) << k;
    PoseKinematics fresh;
    CalcPoseKinematics(m.geometry, with.pose, &fresh);
    ASSERT_EQ(seed.legs.length, fresh.legs.length);
    ASSERT_EQ(seed.pivot_ratio, fresh.pivot_ratio);
    x = StepPlantRk4(m, x, f, ExternalWrench{}, 1e-3);
  }
}

TEST(PlantTest, StepDoesNotAllocate) {
  const PlantModel m = Model();
  PlantState x;
  x.pose = m.geometry.neutral_pose;
  const Vector6d f = HoldingForces(m, x.pose);
  Eigen::internal::set_is_malloc_allowed(false);
  x = StepPlantRk4(m, x, f, ExternalWrench{}, 1e-3);
  const SensedState s = SensePlatform(m.geometry, MeasureLegs(m.geometry, x), x.pose);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_TRUE(s.valid);
}

}  // namespace
}  // namespace stewart
