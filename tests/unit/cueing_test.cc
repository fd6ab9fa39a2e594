#include "common/cueing/cueing.h"

#include <random>

#include <gtest/gtest.h>

namespace stewart {
namespace {

DemandFollowerParams Params() {
  DemandFollowerParams p;
  p.envelope = MakeDefaultEnvelope(0.55);
  p.max_velocity = Vector6d::Constant(0.5);
  p.max_acceleration = Vector6d::Constant(4.0);
  return p;
}

TEST(SmoothstepTest, EndsAndDerivatives) {
  EXPECT_EQ(CalcSmoothstep(0.0).value, 0.0);
  EXPECT_EQ(CalcSmoothstep(1.0).value, 1.0);
  EXPECT_NEAR(CalcSmoothstep(0.5).value, 0.5, 1e-15);
  const double h = 1e-6;
  for (double u : {0.1, 0.3, 0.7, 0.9}) {
    EXPECT_NEAR(CalcSmoothstep(u).d1,
                (CalcSmoothstep(u + h).value - CalcSmoothstep(u - h).value) / (2 * h), 1e-8);
    EXPECT_NEAR(CalcSmoothstep(u).d2,
                (CalcSmoothstep(u + h).d1 - CalcSmoothstep(u - h).d1) / (2 * h), 1e-6);
  }
}

// The blend's derivatives are the time derivatives of its pose (finite differences), with both
// ends moving.
TEST(BlendTest, DerivativesAreConsistent) {
  auto moving = [](double t, double a) {
    PoseReference r;
    for (int i = 0; i < 6; ++i) {
      r.pose[i] = a * std::sin(t + i);
      r.pose_dot[i] = a * std::cos(t + i);
      r.pose_ddot[i] = -a * std::sin(t + i);
    }
    return r;
  };
  auto blend = [&](double t) {
    return BlendReferences(moving(t, 0.1), moving(t, 0.3), t, 1.0, 2.0);
  };
  const double h = 1e-5;
  for (double t : {1.3, 2.0, 2.7}) {
    const Vector6d v_fd = (blend(t + h).pose - blend(t - h).pose) / (2 * h);
    const Vector6d a_fd = (blend(t + h).pose_dot - blend(t - h).pose_dot) / (2 * h);
    EXPECT_LT((blend(t).pose_dot - v_fd).norm(), 1e-7);
    EXPECT_LT((blend(t).pose_ddot - a_fd).norm(), 1e-5);
  }
  EXPECT_LT((blend(0.5).pose - moving(0.5, 0.1).pose).norm(), 1e-15);  // before: from
  EXPECT_LT((blend(3.5).pose - moving(3.5, 0.3).pose).norm(), 1e-15);  // after: to
}

TEST(DemandFollowerTest, ClampsTheDemandIntoTheShrunkEnvelope) {
  const DemandFollowerParams p = Params();
  Vector6d d;
  d << 0.9, -0.9, 2.0, 0.0, 1.0, std::nan("");
  const Vector6d prev = Vector6d::Constant(0.01);
  const Vector6d c = ClampDemand(p, d, prev);
  EXPECT_EQ(c[0], 0.4 - p.envelope_margin);
  EXPECT_EQ(c[1], -0.4 + p.envelope_margin);
  EXPECT_EQ(c[2], 0.80 - p.envelope_margin);
  EXPECT_EQ(c[4], 0.45 - p.envelope_margin);
  EXPECT_EQ(c[5], 0.01);  // non-finite keeps the previous target
}

// Jittery steps, including ones far outside the envelope: the output stays inside, respects
// the velocity and acceleration limits, its derivatives integrate to its pose, and it settles
// on the clamped target without overshoot.
TEST(DemandFollowerTest, LimitedSmoothAndInsideTheEnvelope) {
  const DemandFollowerParams p = Params();
  DemandFollowerState s;
  s.output.pose << 0, 0, 0.55, 0, 0, 0;
  s.target = s.output.pose;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double dt = 0.001;
  for (int step = 0; step < 6; ++step) {
    Vector6d demand;
    demand << u(rng), u(rng), 0.55 + u(rng), u(rng), u(rng), u(rng);
    s.target = ClampDemand(p, demand, s.target);
    for (int k = 0; k < 6000; ++k) {
      const Vector6d before = s.output.pose, v_before = s.output.pose_dot;
      const PoseReference& r = StepDemandFollower(p, dt, &s);
      for (int i = 0; i < 6; ++i) {
        ASSERT_GE(r.pose[i], p.envelope.min[i] + p.envelope_margin - 1e-15);
        ASSERT_LE(r.pose[i], p.envelope.max[i] - p.envelope_margin + 1e-15);
        ASSERT_LE(std::abs(r.pose_dot[i]), p.max_velocity[i] + 1e-12);
        ASSERT_LE(std::abs(r.pose_ddot[i]), p.max_acceleration[i] + 1e-9);
      }
      // Trapezoidal consistency: Δp = ½(v_k + v_k+1)·dt, Δv = a·dt.
      EXPECT_LT((r.pose - before - 0.5 * dt * (v_before + r.pose_dot)).norm(), 1e-12);
      EXPECT_LT((r.pose_dot - v_before - dt * r.pose_ddot).norm(), 1e-12);
    }
    EXPECT_LT((s.output.pose - s.target).norm(), 1e-4) << "step " << step;
  }
}

}  // namespace
}  // namespace stewart
