// The classical washout with tilt coordination, and the fidelity measures, with numbers.

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "common/cueing/fidelity.h"
#include "common/cueing/washout.h"
#include "common/geometry/platform_geometry.h"
#include "common/math/rotation.h"

namespace stewart {
namespace {

constexpr double kDt = 0.001;
constexpr double kG = 9.80665;

WashoutParams Params() {
  const PlatformGeometry g = MakeSixThreeGeometry(SixThreeLayout{});
  WashoutParams p;
  p.neutral_pose = g.neutral_pose;
  p.envelope = g.envelope;
  return p;
}

VehicleMotionSample Level() { return VehicleMotionSample{}; }

// Must show: a sustained 2 m/s² surge step gives a pitch tilt converging to asin(2/9.81) (nose
// up: negative platform pitch) with its rate never above the limit, and the position washed
// back to neutral.
TEST(WashoutTest, SurgeStepTiltsToTheSustainedForceAndWashesThePositionOut) {
  WashoutParams p = Params();
  p.translational_gain = Eigen::Vector3d(1.0, 1.0, 1.0);  // the test's force, unscaled
  WashoutState s = MakeWashoutState(p, kDt);
  VehicleMotionSample in = Level();
  in.specific_force.x() = 2.0;  // 2 m/s² forward: the pilot is pushed into the seat
  double previous_pitch = p.neutral_pose[kPitch], max_rate = 0.0, max_x = 0.0;
  PoseReference r;
  for (int k = 0; k < 60000; ++k) {  // 60 s
    r = StepWashout(p, in, &s);
    max_rate = std::max(max_rate, std::abs(r.pose[kPitch] - previous_pitch) / kDt);
    previous_pitch = r.pose[kPitch];
    max_x = std::max(max_x, std::abs(r.pose[kX] - p.neutral_pose[kX]));
    ASSERT_TRUE(p.envelope.Contains(r.pose)) << k;
  }
  EXPECT_NEAR(r.pose[kPitch], -std::asin(2.0 / kG), 1e-6);
  EXPECT_LE(max_rate, p.tilt_rate_max * (1.0 + 1e-9));
  EXPECT_GT(s.tilt_rate_limited, 0);  // the limit was what shaped the tilt
  EXPECT_GT(max_x, 0.05);             // the onset was cued by translation ...
  EXPECT_LT(std::abs(r.pose[kX] - p.neutral_pose[kX]), 1e-4);  // ... then washed out
  EXPECT_LT(std::abs(r.pose_dot[kX]), 1e-4);
  EXPECT_NEAR(r.pose[kRoll], p.neutral_pose[kRoll], 1e-12);
  EXPECT_NEAR(r.pose[kZ], p.neutral_pose[kZ], 1e-12);
}

// Must show: a roll-rate pulse gives a roll that returns to neutral.
TEST(WashoutTest, RollRatePulseReturnsToNeutral) {
  const WashoutParams p = Params();
  WashoutState s = MakeWashoutState(p, kDt);
  VehicleMotionSample in = Level();
  double peak = 0.0;
  PoseReference r;
  for (int k = 0; k < 40000; ++k) {
    in.angular_velocity.x() = k < 1000 ? 0.3 : 0.0;  // 0.3 rad/s right roll for 1 s
    r = StepWashout(p, in, &s);
    peak = std::max(peak, r.pose[kRoll] - p.neutral_pose[kRoll]);
  }
  EXPECT_GT(peak, 0.05);  // rolled right (roll keeps its sign in platform axes)
  EXPECT_LT(std::abs(r.pose[kRoll] - p.neutral_pose[kRoll]), 1e-6);
  EXPECT_LT(std::abs(r.pose_dot[kRoll]), 1e-6);
}

// Must show: straight-and-level flight leaves the platform exactly at neutral, no drift over
// an hour of simulated time at 1 kHz.
TEST(WashoutTest, StraightAndLevelStaysExactlyAtNeutralForAnHour) {
  const WashoutParams p = Params();
  WashoutState s = MakeWashoutState(p, kDt);
  double worst = 0.0;
  for (int k = 0; k < 3600 * 1000; ++k) {
    const PoseReference r = StepWashout(p, Level(), &s);
    worst = std::max({worst, (r.pose - p.neutral_pose).cwiseAbs().maxCoeff(),
                      r.pose_dot.cwiseAbs().maxCoeff(), r.pose_ddot.cwiseAbs().maxCoeff()});
  }
  EXPECT_EQ(worst, 0.0);
}

// Must show: every output inside the envelope on a 10-minute turbulent flight (with steady
// turns, climbs and gusts on top), and derivatives consistent with the pose.
TEST(WashoutTest, TenMinuteTurbulentFlightStaysInsideTheEnvelope) {
  const WashoutParams p = Params();
  WashoutState s = MakeWashoutState(p, kDt);
  std::mt19937 rng(42);
  std::normal_distribution<double> n01(0.0, 1.0);
  Eigen::Vector3d gust_f = Eigen::Vector3d::Zero(), gust_w = Eigen::Vector3d::Zero();
  VehicleMotionSample in = Level();
  PoseReference prev = StepWashout(p, in, &s);
  double fd_error = 0.0;
  Vector6d excursion = Vector6d::Zero();
  for (int k = 1; k < 600 * 1000; ++k) {
    const double t = k * kDt;
    if (k % 20 == 0) {  // a 50 Hz host: first-order coloured noise, held between samples
      for (int i = 0; i < 3; ++i) {
        gust_f[i] += 0.02 * (-gust_f[i]) + 0.6 * n01(rng);
        gust_w[i] += 0.02 * (-gust_w[i]) + 0.05 * n01(rng);
      }
      in.specific_force = Eigen::Vector3d(0.0, 0.0, -kG) + 1.5 * gust_f;
      in.specific_force.x() += 2.5 * std::sin(0.05 * t);                 // power changes
      in.specific_force.z() -= 3.0 * std::max(0.0, std::sin(0.02 * t));  // pull-ups
      in.angular_velocity = gust_w;
      in.angular_velocity.z() += 0.1 * std::sin(0.01 * t);  // turns
    }
    const PoseReference r = StepWashout(p, in, &s);
    ASSERT_TRUE(r.pose.allFinite() && r.pose_dot.allFinite() && r.pose_ddot.allFinite()) << k;
    for (int i = 0; i < 6; ++i) {
      ASSERT_GE(r.pose[i], p.envelope.min[i] + p.envelope_margin - 1e-12) << k;
      ASSERT_LE(r.pose[i], p.envelope.max[i] - p.envelope_margin + 1e-12) << k;
    }
    excursion = excursion.cwiseMax((r.pose - p.neutral_pose).cwiseAbs());
    // Translation: the reported velocity is the pose's derivative (trapezoid, per step).
    for (int i = 0; i < 3; ++i) {
      if (r.pose_dot[i] == 0.0 || prev.pose_dot[i] == 0.0) continue;  // at the envelope
      fd_error = std::max(fd_error, std::abs((r.pose[i] - prev.pose[i]) / kDt -
                                             0.5 * (r.pose_dot[i] + prev.pose_dot[i])));
    }
    prev = r;
  }
  EXPECT_LT(fd_error, 1e-3);  // m/s
  // A flight that really works the platform: decimetres of travel and tenths of a radian.
  EXPECT_GT(excursion.head<3>().maxCoeff(), 0.1) << excursion.transpose();
  EXPECT_GT(excursion.tail<3>().maxCoeff(), 0.1) << excursion.transpose();
}

// The filters are discretised exactly: the same input gives the same response at 1 kHz and at
// 10 kHz (up to the hold of the input), so the gains and break frequencies mean what they say.
TEST(WashoutTest, DiscretisationDoesNotDependOnTheStep) {
  const WashoutParams p = Params();
  auto run = [&](double dt) {
    WashoutState s = MakeWashoutState(p, dt);
    VehicleMotionSample in = Level();
    in.specific_force.y() = 1.0;
    in.angular_velocity.z() = 0.05;
    PoseReference r;
    for (int k = 0; k < static_cast<int>(std::lround(2.0 / dt)); ++k) r = StepWashout(p, in, &s);
    return r;
  };
  const PoseReference a = run(1e-3), b = run(1e-4);
  EXPECT_NEAR(a.pose[kY], b.pose[kY], 1e-9);  // a step input is held exactly either way
  EXPECT_NEAR(a.pose[kYaw], b.pose[kYaw], 1e-9);
  EXPECT_NEAR(a.pose_dot[kY], b.pose_dot[kY], 1e-9);
  EXPECT_NE(a.pose[kY], p.neutral_pose[kY]);
}

TEST(WashoutTest, RejectsBadParameters) {
  WashoutParams p = Params();
  p.hp_break.x() = 0.0;
  EXPECT_THROW(MakeWashoutState(p, kDt), std::invalid_argument);
  EXPECT_THROW(MakeWashoutState(Params(), 0.0), std::invalid_argument);
  // Non-finite input is level flight: nothing moves.
  WashoutState s = MakeWashoutState(Params(), kDt);
  VehicleMotionSample bad = Level();
  bad.specific_force.x() = std::nan("");
  EXPECT_EQ(StepWashout(Params(), bad, &s).pose, Params().neutral_pose);
}

TEST(FidelityTest, FeltMotionOfStillAndTiltedPlatforms) {
  const double dt = 0.01;
  Vector6d level = Vector6d::Zero();
  level[kZ] = 0.55;
  std::vector<Vector6d> still(50, level);
  const auto felt = CalcFeltMotion(still, dt, Eigen::Vector3d(0.1, 0.0, 0.8), kG);
  EXPECT_NEAR((felt[25].specific_force - Eigen::Vector3d(0, 0, -kG)).norm(), 0.0, 1e-9);
  // Nose up by α (negative platform pitch): the pilot feels g·sin α pushing him back, as a
  // 2 m/s² forward acceleration would.
  Vector6d tilted = level;
  tilted[kPitch] = -std::asin(2.0 / kG);
  const auto felt_tilt =
      CalcFeltMotion(std::vector<Vector6d>(50, tilted), dt, Eigen::Vector3d(0.1, 0.0, 0.8), kG);
  EXPECT_NEAR(felt_tilt[25].specific_force.x(), 2.0, 1e-9);
  // A steady roll rate, felt as p.
  std::vector<Vector6d> rolling(50, level);
  for (size_t i = 0; i < rolling.size(); ++i) rolling[i][kRoll] = 0.1 * dt * static_cast<double>(i);
  const auto felt_roll = CalcFeltMotion(rolling, dt, Eigen::Vector3d::Zero(), kG);
  EXPECT_NEAR(felt_roll[25].angular_velocity.x(), 0.1, 1e-9);
}

TEST(FidelityTest, MeasuresErrorCorrelationDelayAndFalseCues) {
  const double dt = 0.01;
  std::vector<VehicleMotionSample> d(1000), f(1000);
  for (size_t i = 0; i < d.size(); ++i) {
    const double t = dt * static_cast<double>(i);
    d[i].specific_force.x() = std::sin(2.0 * t);
    f[i].specific_force.x() = 0.5 * std::sin(2.0 * (t - 0.1));  // scaled by 0.5, 100 ms late
    d[i].angular_velocity.x() = 0.1;
    f[i].angular_velocity.x() = i >= 500 && i < 600 ? -0.1 : 0.1;  // one false roll cue
  }
  const FidelityReport r = CompareCues(d, f, dt, FidelityParams{});
  EXPECT_NEAR(r.specific_force[0].delay, 0.1, 1e-9);
  EXPECT_NEAR(r.specific_force[0].best_correlation, 1.0, 1e-3);
  EXPECT_NEAR(r.specific_force[0].felt_rms, 0.5 / std::sqrt(2.0), 0.01);
  EXPECT_EQ(r.angular_velocity[0].false_cues, 1);
  EXPECT_EQ(r.angular_velocity[0].false_cue_samples, 100);
  EXPECT_EQ(r.specific_force[2].rms_error, 0.0);  // both at 1 g
}

// The definitions the streaming comparison must agree with: Pearson's correlation of
// a[0, n − lag) with b[lag, n) in two passes (mean, then deviations), the lag searched to
// min(n / 2, max_delay / dt).
double TwoPassCorrelation(const std::vector<double>& a, const std::vector<double>& b,
                          std::size_t lag) {
  const std::size_t n = a.size() - lag;
  if (n < 2) return 0.0;
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    ma += a[i];
    mb += b[i + lag];
  }
  ma /= static_cast<double>(n);
  mb /= static_cast<double>(n);
  double sab = 0, saa = 0, sbb = 0, level_a = 0, level_b = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sab += (a[i] - ma) * (b[i + lag] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i + lag] - mb) * (b[i + lag] - mb);
    level_a += a[i] * a[i];
    level_b += b[i + lag] * b[i + lag];
  }
  // A series whose deviations are its mean's rounding does not vary.
  return saa > 1e-20 * level_a && sbb > 1e-20 * level_b ? sab / std::sqrt(saa * sbb) : 0.0;
}

// Hostile series: offsets far from zero, constant stretches, steps, noise, a delayed copy.
std::vector<double> Series(std::mt19937& rng, std::size_t n, double offset) {
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_int_distribution<int> kind(0, 3);
  std::vector<double> v(n);
  const int k = kind(rng);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * 0.01;
    switch (k) {
      case 0:
        v[i] = offset;
        break;  // constant
      case 1:
        v[i] = offset + (i > n / 3 ? 2.0 : 0.0);
        break;  // a step
      case 2:
        v[i] = offset + std::sin(3.0 * t) + 0.1 * noise(rng);
        break;
      default:
        v[i] = offset + noise(rng);
        break;
    }
  }
  return v;
}

TEST(FidelityTest, StreamedComparisonAgreesWithTheTwoPassDefinition) {
  std::mt19937 rng(20261218);
  std::uniform_int_distribution<std::size_t> length(2, 2500);
  std::uniform_real_distribution<double> offset(-50.0, 50.0), unit(0.0, 1.0);
  for (int trial = 0; trial < 60; ++trial) {
    const std::size_t n = length(rng);
    const double dt = 0.001 + 0.01 * unit(rng);
    FidelityParams p;
    p.max_delay = 0.05 + 0.5 * unit(rng);
    std::vector<VehicleMotionSample> d(n), f(n);
    std::vector<std::vector<double>> dd(6), ff(6);
    const std::size_t shift = static_cast<std::size_t>(unit(rng) * 30);
    for (int k = 0; k < 6; ++k) {
      dd[static_cast<std::size_t>(k)] = Series(rng, n, offset(rng));
      ff[static_cast<std::size_t>(k)] = Series(rng, n, offset(rng));
      if (k % 2 == 0) {  // felt: a late, scaled copy of demanded on some axes
        for (std::size_t i = shift; i < n; ++i) {
          ff[static_cast<std::size_t>(k)][i] = 0.5 * dd[static_cast<std::size_t>(k)][i - shift];
        }
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) {
        d[i].specific_force[k] = dd[static_cast<std::size_t>(k)][i];
        f[i].specific_force[k] = ff[static_cast<std::size_t>(k)][i];
        d[i].angular_velocity[k] = dd[static_cast<std::size_t>(k + 3)][i];
        f[i].angular_velocity[k] = ff[static_cast<std::size_t>(k + 3)][i];
      }
    }
    const FidelityReport r = CompareCues(d, f, dt, p);
    ASSERT_EQ(r.samples, static_cast<long long>(n));
    for (int k = 0; k < 6; ++k) {
      const FidelityAxis& got = k < 3 ? r.specific_force[static_cast<std::size_t>(k)]
                                      : r.angular_velocity[static_cast<std::size_t>(k - 3)];
      std::vector<double> a = dd[static_cast<std::size_t>(k)], b = ff[static_cast<std::size_t>(k)];
      if (k < 3) {  // specific force: as the deviation from 1 g
        const double g = k == 2 ? -p.gravity : 0.0;
        for (double& x : a) x -= g;
        for (double& x : b) x -= g;
      }
      const double threshold = k < 3 ? p.force_threshold : p.rate_threshold;
      double sd = 0, sf = 0, se = 0;
      long long false_samples = 0, false_runs = 0;
      bool in_false = false;
      for (std::size_t i = 0; i < n; ++i) {
        sd += a[i] * a[i];
        sf += b[i] * b[i];
        se += (b[i] - a[i]) * (b[i] - a[i]);
        const bool opposite =
            std::abs(a[i]) > threshold && std::abs(b[i]) > threshold && (a[i] > 0) != (b[i] > 0);
        false_samples += opposite ? 1 : 0;
        false_runs += opposite && !in_false ? 1 : 0;
        in_false = opposite;
      }
      SCOPED_TRACE("trial " + std::to_string(trial) + " axis " + std::to_string(k));
      EXPECT_EQ(got.demanded_rms, std::sqrt(sd / static_cast<double>(n)));
      EXPECT_EQ(got.felt_rms, std::sqrt(sf / static_cast<double>(n)));
      EXPECT_EQ(got.rms_error, std::sqrt(se / static_cast<double>(n)));
      EXPECT_EQ(got.false_cue_samples, false_samples);
      EXPECT_EQ(got.false_cues, false_runs);
      const double c0 = TwoPassCorrelation(a, b, 0);
      EXPECT_NEAR(got.correlation, c0, 1e-9);
      // The best lag: the streamed one's correlation is the best to rounding.
      double best = c0;
      const std::size_t max_lag = std::min(n / 2, static_cast<std::size_t>(p.max_delay / dt));
      for (std::size_t lag = 1; lag <= max_lag; ++lag)
        best = std::max(best, TwoPassCorrelation(a, b, lag));
      EXPECT_NEAR(got.best_correlation, best, 1e-9);
      const auto lag = static_cast<std::size_t>(std::lround(got.delay / dt));
      ASSERT_LE(lag, max_lag);
      EXPECT_NEAR(TwoPassCorrelation(a, b, lag), best, 1e-9);
      EXPECT_LE(std::abs(got.best_correlation), 1.0);
    }
  }
  // A constant series has no correlation, whatever its level.
  std::vector<VehicleMotionSample> still(400), moving(400);
  for (std::size_t i = 0; i < 400; ++i) {
    still[i].angular_velocity.x() = 0.1;
    moving[i].angular_velocity.x() = std::sin(0.1 * static_cast<double>(i));
  }
  const FidelityReport c = CompareCues(still, moving, 0.01, FidelityParams{});
  EXPECT_EQ(c.angular_velocity[0].correlation, 0.0);
  EXPECT_EQ(c.angular_velocity[0].best_correlation, 0.0);
  EXPECT_THROW(CompareCues(still, std::vector<VehicleMotionSample>(3), 0.01, FidelityParams{}),
               std::invalid_argument);
  CueComparer one(0.01, FidelityParams{});
  one.Add(still[0], moving[0]);
  EXPECT_THROW(one.Finish(), std::invalid_argument);
}

TEST(FidelityTest, FeltMotionStreamIsTheCentralDifferenceDefinition) {
  std::mt19937 rng(7);
  std::normal_distribution<double> step(0.0, 1e-3);
  const double dt = 0.002;
  const Eigen::Vector3d pilot_P(0.3, -0.1, 0.9);
  for (int trial = 0; trial < 10; ++trial) {
    const std::size_t n = 3 + static_cast<std::size_t>(rng() % 400);
    std::vector<Vector6d> poses(n);
    Vector6d pose = Vector6d::Zero();
    pose[kZ] = 0.5;
    for (Vector6d& p : poses) {
      for (int k = 0; k < 6; ++k) pose[k] += step(rng);
      p = pose;
    }
    // The definition: the pilot point's second difference and the angles' central difference
    // around k = clamp(i, 1, n − 2), in the frame of pose i.
    std::vector<Eigen::Vector3d> pilot(n);
    for (std::size_t i = 0; i < n; ++i) {
      pilot[i] = PositionOf(poses[i]) + CalcRotation(AnglesOf(poses[i])) * pilot_P;
    }
    std::vector<VehicleMotionSample> streamed;
    FeltMotionStream stream(dt, pilot_P, kG,
                            [&](const VehicleMotionSample& s) { streamed.push_back(s); });
    for (const Vector6d& p : poses) stream.Add(p);
    stream.Finish();
    const std::vector<VehicleMotionSample> felt = CalcFeltMotion(poses, dt, pilot_P, kG);
    ASSERT_EQ(streamed.size(), n);
    ASSERT_EQ(felt.size(), n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t k = std::clamp<std::size_t>(i, 1, n - 2);
      const Eigen::Vector3d acc = (pilot[k + 1] - 2.0 * pilot[k] + pilot[k - 1]) / (dt * dt);
      const Eigen::Vector3d rpy_dot =
          (AnglesOf(poses[k + 1]) - AnglesOf(poses[k - 1])) / (2.0 * dt);
      const EulerTrig trig = EulerTrig::Of(AnglesOf(poses[i]));
      const Eigen::Vector3d f =
          CalcRotation(trig).transpose() * (acc - Eigen::Vector3d(0.0, 0.0, -kG));
      const Eigen::Vector3d w = CalcEulerRateToBodyOmega(trig) * rpy_dot;
      const Eigen::Vector3d flip(1.0, -1.0, -1.0);
      EXPECT_EQ(streamed[i].specific_force, f.cwiseProduct(flip)) << i;
      EXPECT_EQ(streamed[i].angular_velocity, w.cwiseProduct(flip)) << i;
      EXPECT_EQ(felt[i].specific_force, streamed[i].specific_force);
      EXPECT_EQ(felt[i].angular_velocity, streamed[i].angular_velocity);
    }
  }
  FeltMotionStream short_stream(dt, pilot_P, kG, [](const VehicleMotionSample&) {});
  short_stream.Add(Vector6d::Zero());
  short_stream.Add(Vector6d::Zero());
  EXPECT_THROW(short_stream.Finish(), std::invalid_argument);
}

}  // namespace
}  // namespace stewart
