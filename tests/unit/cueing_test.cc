#include "common/cueing/cueing.h"

#include <cmath>
#include <numbers>
#include <random>
#include <string>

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

// What the follower promises on every step (cueing.h): inside the shrunk envelope, velocity,
// acceleration and jerk within their limits, and the step integrates a constant jerk exactly.
void ExpectStepKeepsThePromises(const DemandFollowerParams& p, const PoseReference& before,
                                const PoseReference& r, const std::string& where) {
  const double dt = p.dt;
  for (int i = 0; i < 6; ++i) {
    ASSERT_GE(r.pose[i], p.envelope.min[i] + p.envelope_margin - 1e-15) << where << " axis " << i;
    ASSERT_LE(r.pose[i], p.envelope.max[i] - p.envelope_margin + 1e-15) << where << " axis " << i;
    ASSERT_LE(std::abs(r.pose_dot[i]), p.max_velocity[i] + 1e-12) << where << " axis " << i;
    ASSERT_LE(std::abs(r.pose_ddot[i]), p.max_acceleration[i] + 1e-12) << where << " axis " << i;
    const double jerk = (r.pose_ddot[i] - before.pose_ddot[i]) / dt;
    ASSERT_LE(std::abs(jerk), p.max_jerk[i] * (1.0 + 1e-9)) << where << " axis " << i;
    // Exact integration of that jerk.
    const double v = before.pose_dot[i] + before.pose_ddot[i] * dt + 0.5 * jerk * dt * dt;
    const double x = before.pose[i] + before.pose_dot[i] * dt +
                     0.5 * before.pose_ddot[i] * dt * dt + jerk * dt * dt * dt / 6.0;
    ASSERT_NEAR(r.pose_dot[i], v, 1e-12) << where << " axis " << i;
    ASSERT_NEAR(r.pose[i], x, 1e-12) << where << " axis " << i;
  }
}

// Jittery steps, including ones far outside the envelope: the output keeps its promises and
// settles on the clamped target.
TEST(DemandFollowerTest, LimitedSmoothAndInsideTheEnvelope) {
  const DemandFollowerParams p = Params();
  DemandFollowerState s;
  s.output.pose << 0, 0, 0.55, 0, 0, 0;
  s.target = s.output.pose;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int step = 0; step < 6; ++step) {
    Vector6d demand;
    demand << u(rng), u(rng), 0.55 + u(rng), u(rng), u(rng), u(rng);
    s.target = ClampDemand(p, demand, s.target);
    for (int k = 0; k < 6000; ++k) {
      const PoseReference before = s.output;
      ExpectStepKeepsThePromises(p, before, StepDemandFollower(p, &s), "step");
      if (HasFatalFailure()) return;
    }
    EXPECT_LT((s.output.pose - s.target).norm(), 1e-4) << "step " << step;
  }
  EXPECT_EQ(s.limit_overrides, 0);
}

// The property test of the safety issue: random demand streams (steps, sines, noise,
// out-of-envelope values, NaN entries) from hosts at 30, 60 and 1000 Hz with jittery arrival;
// the follower keeps every promise on every step, its guard never fires, and the integrated
// velocity gives back the pose.
TEST(DemandFollowerTest, RandomJitteryHostileStreamsNeverBreakTheLimits) {
  DemandFollowerParams p = Params();
  p.max_velocity << 0.5, 0.5, 0.5, 0.8, 0.8, 0.8;
  p.max_acceleration << 4.0, 4.0, 4.0, 6.0, 6.0, 6.0;
  p.max_jerk << 40.0, 40.0, 40.0, 60.0, 60.0, 60.0;
  std::mt19937 rng(20261215);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  long long braking = 0;
  for (double host_hz : {30.0, 60.0, 1000.0}) {
    for (int kind = 0; kind < 4; ++kind) {  // steps, sines, noise, NaN-laced steps
      DemandFollowerState s;
      s.output.pose << 0, 0, 0.55, 0, 0, 0;
      s.target = s.output.pose;
      Vector6d freq, amp;
      for (int i = 0; i < 6; ++i) {
        freq[i] = 0.2 + 2.8 * std::abs(u(rng));
        amp[i] = 0.8 * std::abs(u(rng));  // often beyond the envelope
      }
      double next_demand = 0.0;
      Vector6d integrated = s.output.pose;
      for (int k = 0; k < 8000; ++k) {
        const double t = k * p.dt;
        if (t >= next_demand) {
          next_demand = t + (1.0 + 0.4 * u(rng)) / host_hz;  // ±40 % jitter
          Vector6d d;
          for (int i = 0; i < 6; ++i) {
            const double centre = i == 2 ? 0.55 : 0.0;
            switch (kind) {
              case 0:
                d[i] = centre + (std::abs(u(rng)) < 0.02 ? 1.5 * u(rng) : s.target[i] - centre);
                break;
              case 1:
                d[i] = centre + amp[i] * std::sin(2.0 * std::numbers::pi * freq[i] * t);
                break;
              case 2:
                d[i] = centre + 0.6 * u(rng);
                break;
              default:
                d[i] = std::abs(u(rng)) < 0.1 ? std::nan("") : centre + 2.0 * u(rng);
            }
          }
          s.target = ClampDemand(p, d, s.target);
        }
        const PoseReference before = s.output;
        const PoseReference& r = StepDemandFollower(p, &s);
        ExpectStepKeepsThePromises(p, before, r,
                                   "host " + std::to_string(host_hz) + " Hz kind " +
                                       std::to_string(kind) + " step " + std::to_string(k));
        if (HasFatalFailure()) return;
        integrated += 0.5 * p.dt * (before.pose_dot + r.pose_dot);
      }
      // Ṗ_d integrates to P_d (the trapezoid errs by at most j·dt³/12 per step).
      EXPECT_LT((integrated - s.output.pose).cwiseAbs().maxCoeff(), 8000 * 60.0 * 1e-9 / 12 + 1e-9);
      EXPECT_EQ(s.limit_overrides, 0) << host_hz << " Hz kind " << kind;
      braking += s.braking_steps;
    }
  }
  RecordProperty("braking_steps", std::to_string(braking));
}

// The braking policy stops from anywhere inside the limits, with no overshoot of the velocity
// limit, in about v/a + 2a/j.
TEST(DemandFollowerTest, BrakingPolicyComesToRest) {
  const double a_max = 4.0, j_max = 40.0, dt = 0.001, v_max = 0.5;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 500; ++trial) {
    double v = v_max * u(rng), a = a_max * u(rng);
    // Start only where the velocity limit can still be kept.
    if (std::abs(v + a * std::abs(a) / (2 * j_max)) > v_max) continue;
    int n = 0;
    while (!(std::abs(v) <= j_max * dt * dt && std::abs(a) <= j_max * dt) && n < 2000) {
      const double j = CalcBrakingJerk(v, a, a_max, j_max, dt);
      ASSERT_LE(std::abs(j), j_max);
      v += a * dt + 0.5 * j * dt * dt;
      a += j * dt;
      ASSERT_LE(std::abs(a), a_max + 1e-12);
      ASSERT_LE(std::abs(v), v_max + 1e-9);
      ++n;
    }
    EXPECT_LT(n, 2000) << "v " << v << " a " << a;
  }
}

// The closed-form fast path of the recoverability check never accepts a state the simulated
// braking rejects: random states on random limits (the shipped ones among them), concentrated
// near the edges where the bound is tight, over several step sizes.
TEST(DemandFollowerTest, SurelyRecoverableImpliesSimulatedRecoverable) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.0, 1.0);
  long long fast = 0, checked = 0;
  for (int trial = 0; trial < 200000; ++trial) {
    AxisLimits l{-0.1 - 0.2 * pos(rng), 0.1 + 0.2 * pos(rng),  0.2 + 0.8 * pos(rng),
                 1.0 + 9.0 * pos(rng),  5.0 + 95.0 * pos(rng), 0.0};
    const double dts[] = {0.0005, 0.001, 0.002, 1.0 / 60};  // 1/60: the fast path declines
    l.dt = dts[trial % 4];
    if (trial % 5 == 0) l = AxisLimits{-0.2, 0.2, 0.5, 4.0, 40.0, 0.001};
    // Edge-heavy sampling: cube a uniform draw toward ±1.
    auto edge = [&] {
      const double x = u(rng);
      return trial % 2 ? x : std::copysign(1.0 - std::pow(std::abs(x), 3), x);
    };
    const double mid = 0.5 * (l.lo + l.hi), half = 0.5 * (l.hi - l.lo);
    const AxisState s{mid + half * edge(), l.v_max * edge(), l.a_max * edge()};
    ++checked;
    if (!SurelyRecoverable(s, l)) continue;
    ++fast;
    ASSERT_TRUE(SimulatedRecoverable(s, l))
        << "x " << s.x << " v " << s.v << " a " << s.a << " in [" << l.lo << ", " << l.hi
        << "], v_max " << l.v_max << " a_max " << l.a_max << " j_max " << l.j_max << " dt " << l.dt;
  }
  EXPECT_GT(fast, checked / 20);  // the fast path is taken, not vacuous
}

}  // namespace
}  // namespace stewart
